//! The Poisson problem `-Lap u = f` in the unit cube with the manufactured, non-separable
//! solution `u = exp(q.x) sin(k.x + phi)` (`msph::validation::TestFunction`) and Dirichlet boundary
//! particles (`u = exact` on the faces, eliminated from the unknowns), discretised with the
//! order-2 MSPH Laplacian and solved by sparse LU (faer) up to the size where its fill-in makes
//! it too slow or too large, and by preconditioned BiCGSTAB / GMRES (`msph::krylov`) beyond.
//!
//! ```text
//! cargo run --release --example poisson_cube                          # table, uniform cloud
//! cargo run --release --example poisson_cube -- --json
//! cargo run --release --example poisson_cube -- --kinds uniform,jittered,graded --sizes 11,16,21,31
//! cargo run --release --example poisson_cube -- --sizes 100 --lu-max 0   # 10^6 particles, Krylov
//! cargo run --release --example poisson_cube -- --vtk-dir out            # ParaView files
//! ```
//!
//! Kernel and support: the quartic spline with `h = 1.3 d_6` by default. With the wider
//! Gaussian-polynomial kernel at `h = 1.6 d_6` (the operator study's choice) the Dirichlet system
//! is well posed on the uniform lattice but nearly singular on jittered and graded clouds (errors
//! of order one and above): the diagonal of a row shrinks against its ~150 off-diagonal weights
//! (ratio of the diagonal to the off-diagonal 1-norm below 0.1), and some rows no longer pin
//! the high-frequency modes. Narrower supports keep the ratio above ~0.15 and the solve sound.
//!
//! Memory is the peak growth of heap bytes during each solve (factor and solve for the LU;
//! preconditioner set-up and iteration for the Krylov method), counted by a wrapper around the
//! system allocator; the operator build and the assembled system are not included.

mod common;

use clap::Parser;
use common::dirichlet::restrict;
use common::Norms;
use msph::krylov::{bicgstab, gmres, Identity, Ilu0, Jacobi, KrylovOptions, Preconditioner};
use msph::prelude::{kernel_by_name, Derivative, OperatorBuilder};
use msph::sparse::CsrMatrix;
use msph::validation::{fitted_order, unit_box, CloudKind, TestFunction};
use serde_json::{json, Value as Json};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// The system allocator, counting the bytes in use and their peak, so that the memory of a
/// solve is measured exactly (heap bytes, not resident pages).
struct Counting;
static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on (likewise below).
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = IN_USE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        IN_USE.fetch_sub(l.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = IN_USE.fetch_add(new - l.size(), Relaxed) + new - l.size();
                PEAK.fetch_max(now, Relaxed);
            } else {
                IN_USE.fetch_sub(l.size() - new, Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// The process's resident set (`VmRSS`) or its high-water mark (`VmHWM`) in bytes, on Linux.
fn proc_status_bytes(key: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// A memory measurement: heap bytes requested from the allocator and, on Linux, resident
/// bytes. The two differ: sparse LU reserves workspace that it never touches, so its requested
/// peak can be gigabytes above what is ever resident.
struct MemBase {
    heap: usize,
    resident: Option<f64>,
}

/// Starts a memory measurement: resets the heap peak to the bytes in use and, where the kernel
/// allows it (`/proc/self/clear_refs`), the resident high-water mark to the resident set.
fn mem_start() -> MemBase {
    let heap = IN_USE.load(Relaxed);
    PEAK.store(heap, Relaxed);
    let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    MemBase {
        heap,
        resident: if reset {
            proc_status_bytes("VmRSS:")
        } else {
            None
        },
    }
}

/// The peak growth since [`mem_start`]: `(heap bytes requested, resident bytes)`.
fn mem_peak(base: &MemBase) -> (f64, Option<f64>) {
    let heap = PEAK.load(Relaxed).saturating_sub(base.heap) as f64;
    let resident = base
        .resident
        .zip(proc_status_bytes("VmHWM:"))
        .map(|(b, hwm)| (hwm - b).max(0.0));
    (heap, resident)
}

#[derive(Parser)]
#[command(about = "3D Poisson problem with a manufactured solution: MSPH + sparse LU / Krylov")]
struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Particles per axis (n^3 particles each).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![11, 16, 21, 26, 31, 41, 51, 64])]
    sizes: Vec<usize>,
    /// Kernel: quartic, gaussian, cubic or exponential.
    #[arg(long, default_value = "quartic")]
    kernel: String,
    /// Smoothing-length factor c of h = c d_6 (the distance to the 6th nearest particle).
    #[arg(long, default_value_t = 1.3)]
    h_factor: f64,
    /// Cloud kinds: uniform, jittered, graded.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec!["uniform".to_string()])]
    kinds: Vec<String>,
    /// Largest number of particles for the sparse LU (0: never). The default stops at 41^3: the
    /// LU's peak memory grows as unknowns^1.8 (8.6 GB at 41^3), so 51^3 would need ~27 GB.
    #[arg(long, default_value_t = 70_000)]
    lu_max: usize,
    /// Skip the LU when the last one, scaled by (unknowns ratio)^2, predicts more seconds.
    #[arg(long, default_value_t = 600.0)]
    lu_budget: f64,
    /// Smallest number of particles for the Krylov solve.
    #[arg(long, default_value_t = 0)]
    krylov_min: usize,
    /// Krylov method: bicgstab or gmres.
    #[arg(long, default_value = "bicgstab")]
    method: String,
    /// Preconditioner: jacobi, none or ilu0. ILU(0) cuts the iterations about 3x on the default
    /// (quartic, h = 1.3 d_6) system, but its triangular solves are serial, so on two cores
    /// Jacobi is as fast; on the wider Gaussian-polynomial support ILU(0) is unstable (694
    /// iterations against 41 without it at 11^3).
    #[arg(long, default_value = "jacobi")]
    precond: String,
    /// Relative residual tolerance of the Krylov solve.
    #[arg(long, default_value_t = 1e-9)]
    rtol: f64,
    /// GMRES restart length.
    #[arg(long, default_value_t = 50)]
    restart: usize,
    /// Write `poisson_cube_<kind>_<n>.vtk` (u, exact, error) here for clouds up to 10^5 particles.
    #[arg(long)]
    vtk_dir: Option<std::path::PathBuf>,
}

fn errors(u: &[f64], exact: &[f64], vol: &[f64]) -> Norms {
    let e: Vec<f64> = u.iter().zip(exact).map(|(a, b)| a - b).collect();
    Norms::of(&e, vol, &vec![true; e.len()])
}

fn mem_json(peak: (f64, Option<f64>)) -> Json {
    json!({"heap_requested": peak.0, "resident": peak.1})
}

struct Case {
    kind: CloudKind,
    n: usize,
}

fn run(
    case: &Case,
    args: &Args,
    last_lu: &mut Option<(usize, f64)>,
) -> Result<Json, Box<dyn std::error::Error>> {
    let t_all = Instant::now();
    let bc = unit_box::<3>(case.n, case.kind)?;
    let cloud = bc.cloud(args.h_factor)?;
    let kernel = kernel_by_name(&args.kernel).ok_or("unknown kernel")?;
    let base = mem_start();
    let t = Instant::now();
    let ops = OperatorBuilder::new(&cloud, &kernel)
        .request(Derivative::Laplacian)
        .build()?;
    let build_s = t.elapsed().as_secs_f64();
    let build_peak = mem_peak(&base);
    let build_kept = IN_USE.load(Relaxed).saturating_sub(base.heap) as f64;
    let lap = ops.matrix(Derivative::Laplacian)?;
    drop(ops);
    let f = TestFunction;
    let exact: Vec<f64> = bc.positions.iter().map(|x| f.value(x)).collect();
    let t = Instant::now();
    // A u_I = f_I - c, with A = -L_II and c = -L_IB g.
    let sys = restrict(&lap, &bc.on_boundary, &exact, -1.0);
    let nnz_full = lap.pattern().nnz();
    drop(lap);
    let rhs: Vec<f64> = sys
        .unknowns
        .iter()
        .zip(&sys.coupling)
        .map(|(&i, c)| -f.laplacian(&bc.positions[i]) - c)
        .collect();
    let assemble_s = t.elapsed().as_secs_f64();
    let m = sys.unknowns.len();
    let scatter = |x: &[f64]| {
        let mut u = exact.clone();
        for (k, &i) in sys.unknowns.iter().enumerate() {
            u[i] = x[k];
        }
        u
    };
    let mut row = json!({
        "cloud": case.kind.name(), "per_axis": case.n, "particles": bc.len(), "spacing": bc.spacing,
        "unknowns": m, "nnz_operator": nnz_full, "nnz_system": sys.matrix.pattern().nnz(),
        "operator_build_seconds": build_s, "assemble_seconds": assemble_s,
        "operator_build_peak_bytes": mem_json(build_peak), "operator_bytes": build_kept,
    });
    let mut u_out = None;
    let predicted_lu = last_lu.map(|(m0, t0)| t0 * (m as f64 / m0 as f64).powi(2));
    let lu_ok = bc.len() <= args.lu_max && predicted_lu.is_none_or(|p| p <= args.lu_budget);
    if lu_ok {
        let (lu_row, x, seconds) = solve_lu(&sys.matrix, &rhs)?;
        let u = scatter(&x);
        *last_lu = Some((m, seconds));
        row["lu"] = lu_row;
        row["lu"]["error"] = errors(&u, &exact, &bc.volumes).json();
        u_out = Some(u);
    } else {
        row["lu"] = json!({
            "skipped": if bc.len() > args.lu_max { "particles above --lu-max" } else { "predicted time above --lu-budget" },
            "predicted_seconds": predicted_lu,
        });
    }
    if bc.len() >= args.krylov_min {
        let (mut k_row, x) = solve_krylov(&sys.matrix, &rhs, args)?;
        let u = scatter(&x);
        k_row["error"] = errors(&u, &exact, &bc.volumes).json();
        k_row["max_difference_from_lu"] = json!(u_out.as_ref().map(|ul: &Vec<f64>| {
            ul.iter()
                .zip(&u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        }));
        row["krylov"] = k_row;
        u_out = Some(u);
    }
    if let (Some(dir), Some(u)) = (&args.vtk_dir, &u_out)
        && bc.len() <= 100_000
    {
        row["vtk"] = json!(write_vtk(dir, case, &bc.positions, u, &exact)?);
    }
    row["wall_seconds"] = json!(t_all.elapsed().as_secs_f64());
    Ok(row)
}

/// The sparse LU solve of `a x = rhs`: its JSON row (times, peak memory), the solution and the
/// factor-plus-solve seconds.
fn solve_lu(
    a: &CsrMatrix,
    rhs: &[f64],
) -> Result<(Json, Vec<f64>, f64), Box<dyn std::error::Error>> {
    let base = mem_start();
    let t = Instant::now();
    let a = a.to_faer();
    let lu = a.sp_lu().map_err(|e| format!("sparse LU: {e:?}"))?;
    let factor_s = t.elapsed().as_secs_f64();
    let mut x = rhs.to_vec();
    let t = Instant::now();
    {
        use faer::linalg::solvers::Solve;
        lu.solve_in_place(faer::ColMut::from_slice_mut(&mut x));
    }
    let solve_s = t.elapsed().as_secs_f64();
    let peak = mem_peak(&base);
    let row = json!({
        "factor_seconds": factor_s, "solve_seconds": solve_s, "peak_memory_bytes": mem_json(peak),
    });
    Ok((row, x, factor_s + solve_s))
}

/// The preconditioned Krylov solve of `a x = rhs` chosen by `--method` and `--precond`: its
/// JSON row (times, iterations, residual, peak memory) and the solution.
fn solve_krylov(
    a: &CsrMatrix,
    rhs: &[f64],
    args: &Args,
) -> Result<(Json, Vec<f64>), Box<dyn std::error::Error>> {
    let base = mem_start();
    let t = Instant::now();
    let prec: Box<dyn Preconditioner> = match args.precond.as_str() {
        "ilu0" => Box::new(Ilu0::new(a)?),
        "jacobi" => Box::new(Jacobi::new(a)?),
        "none" => Box::new(Identity),
        p => return Err(format!("unknown preconditioner {p}").into()),
    };
    let setup_s = t.elapsed().as_secs_f64();
    let opts = KrylovOptions::default()
        .rtol(args.rtol)
        .restart(args.restart)
        .max_iter(20_000);
    let mut x = vec![0.0; rhs.len()];
    let t = Instant::now();
    let stats = match args.method.as_str() {
        "bicgstab" => bicgstab(a, rhs, &mut x, prec.as_ref(), &opts)?,
        "gmres" => gmres(a, rhs, &mut x, prec.as_ref(), &opts)?,
        other => return Err(format!("unknown method {other}").into()),
    };
    let solve_s = t.elapsed().as_secs_f64();
    let peak = mem_peak(&base);
    let row = json!({
        "method": args.method, "preconditioner": args.precond, "rtol": args.rtol,
        "setup_seconds": setup_s, "solve_seconds": solve_s, "iterations": stats.iterations,
        "matvecs": stats.matvecs, "restarts": stats.restarts,
        "relative_residual": stats.residual_norm / stats.rhs_norm,
        "peak_memory_bytes": mem_json(peak),
    });
    Ok((row, x))
}

/// Writes the solution, the exact field and the error as a VTK file in `dir`; returns its path.
fn write_vtk(
    dir: &std::path::Path,
    case: &Case,
    positions: &[[f64; 3]],
    u: &[f64],
    exact: &[f64],
) -> Result<String, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let err: Vec<f64> = u.iter().zip(exact).map(|(a, b)| a - b).collect();
    let path = dir.join(format!("poisson_cube_{}_{}.vtk", case.kind.name(), case.n));
    msph::vtk::write_points_file(
        &path,
        &format!(
            "MSPH Poisson cube, {} cloud, {}^3 particles",
            case.kind.name(),
            case.n
        ),
        positions,
        &[("u", u), ("exact", exact), ("error", &err)],
    )?;
    Ok(path.display().to_string())
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    common::check_sizes("--sizes", &args.sizes, 5, 1)?;
    let t0 = Instant::now();
    let mut out = Vec::new();
    for kname in &args.kinds {
        let kind = common::kind_by_name(kname)?;
        let mut rows = Vec::new();
        let mut last_lu = None;
        if !args.json {
            println!(
                "\n{} cloud, h = {} d_6, {} kernel, order 2; Krylov: {} + {}, rtol {:e}",
                kind.name(),
                args.h_factor,
                args.kernel,
                args.method,
                args.precond,
                args.rtol
            );
            println!("{:>5} {:>9} {:>8} | {:>7} | {:>8} {:>8} {:>9} {:>9} {:>9} | {:>8} {:>6} {:>8} {:>9} {:>9} {:>9}",
                "n", "particles", "nnz/row", "build s", "LU fac s", "solve s", "RSS MB", "max err", "L2 err",
                "setup s", "iters", "solve s", "RSS MB", "max err", "L2 err");
        }
        for &n in &args.sizes {
            let r = run(&Case { kind, n }, &args, &mut last_lu)?;
            if !args.json {
                let g = |v: &Json, k: &str| v.get(k).and_then(Json::as_f64);
                // Resident growth where the kernel reports it, else the requested heap bytes
                // (marked with a `*`: an upper bound, since untouched workspace is counted).
                let rss = |v: &Json| match (v["resident"].as_f64(), v["heap_requested"].as_f64()) {
                    (Some(b), _) => format!("{:.0}", b / 1e6),
                    (None, Some(b)) => format!("{:.0}*", b / 1e6),
                    _ => "-".to_string(),
                };
                let num =
                    |v: Option<f64>, p: usize| v.map_or("-".to_string(), |x| format!("{x:.p$}"));
                let ee = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2e}"));
                let lu = &r["lu"];
                let kr = &r["krylov"];
                println!(
                    "{:>5} {:>9} {:>8.1} | {:>7.2} | {:>8} {:>8} {:>9} {:>9} {:>9} | {:>8} {:>6} {:>8} {:>9} {:>9} {:>9}",
                    n, r["particles"].as_u64().unwrap_or(0), g(&r, "nnz_system").unwrap_or(0.0) / g(&r, "unknowns").unwrap_or(1.0),
                    g(&r, "operator_build_seconds").unwrap_or(0.0),
                    num(g(lu, "factor_seconds"), 2), num(g(lu, "solve_seconds"), 3), rss(&lu["peak_memory_bytes"]),
                    ee(lu["error"].get("max").and_then(Json::as_f64)), ee(lu["error"].get("l2").and_then(Json::as_f64)),
                    num(g(kr, "setup_seconds"), 2), kr.get("iterations").map_or("-".to_string(), |v| v.to_string()),
                    num(g(kr, "solve_seconds"), 2), rss(&kr["peak_memory_bytes"]),
                    ee(kr["error"].get("max").and_then(Json::as_f64)), ee(kr["error"].get("l2").and_then(Json::as_f64)),
                );
            }
            rows.push(r);
        }
        // Measured orders of the solution error (from the LU where available, else Krylov).
        let pick = |r: &Json, norm: &str| -> f64 {
            r["lu"]["error"][norm]
                .as_f64()
                .or_else(|| r["krylov"]["error"][norm].as_f64())
                .unwrap_or(f64::NAN)
        };
        let h: Vec<f64> = rows
            .iter()
            .map(|r| r["spacing"].as_f64().unwrap_or(f64::NAN))
            .collect();
        let emax: Vec<f64> = rows.iter().map(|r| pick(r, "max")).collect();
        let el2: Vec<f64> = rows.iter().map(|r| pick(r, "l2")).collect();
        let (omax, ol2) = (fitted_order(&h, &emax), fitted_order(&h, &el2));
        if !args.json {
            println!("  solution error order (least squares over sizes): max {omax:.2}, L2 {ol2:.2} (predicted 2)");
        }
        out.push(json!({"cloud": kind.name(), "rows": rows, "order_max": omax, "order_l2": ol2, "predicted_order": 2.0}));
    }
    let wall = t0.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"problem": "poisson_cube", "solution": "exp(q.x) sin(k.x + phi)",
            "kernel": args.kernel, "order": 2, "h_factor": args.h_factor,
            "threads": rayon::current_num_threads(), "results": out, "wall_seconds": wall})
        );
    } else {
        println!(
            "\nwall time {wall:.1} s on {} threads",
            rayon::current_num_threads()
        );
    }
    Ok(())
}
