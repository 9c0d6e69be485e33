//! The Poisson problem `-Lap u = f` in the unit square or cube (`--dim 2|3`) with the
//! manufactured, non-separable solution `u = exp(q.x) sin(k.x + phi)`
//! (`msph::validation::TestFunction`) and Dirichlet boundary particles (`u = exact` on the
//! faces, eliminated from the unknowns by `msph::boundary::Dirichlet`), discretised with the
//! order-2 MSPH Laplacian on lattice clouds (uniform, jittered, graded; `--sizes` particles
//! per axis) or scattered ones with points on the faces (random, Halton, clustered;
//! `--particles` interior points, `msph::boundary::BoundaryCloud`), and solved by sparse LU
//! (`msph::solve::SparseLu`) up to the size where its fill-in makes it too slow or too large,
//! and by preconditioned BiCGSTAB / GMRES (`msph::krylov`). Each row reports the audit of the
//! Laplacian's interior block `L_II` (`msph::audit`: spectral abscissa and radius), and the
//! Krylov solve's iterations and whether it converged (a typed stop, `Diverged` or
//! `Stagnated`, is reported in the row, not raised).
//!
//! ```text
//! cargo run --release --example poisson_cube                          # table, uniform cloud
//! cargo run --release --example poisson_cube -- --json
//! cargo run --release --example poisson_cube -- --clouds uniform,jittered,graded --sizes 11,16,21,31
//! cargo run --release --example poisson_cube -- --dim 2 --clouds random,halton --particles 1000,10000
//! cargo run --release --example poisson_cube -- --sizes 100 --lu-max 0   # 10^6 particles, Krylov
//! cargo run --release --example poisson_cube -- --vtk-dir out            # ParaView files
//! ```
//!
//! Kernel and support: the quartic spline (`--kernel`, default `quartic`) with `h = 1.3 d_6` on
//! the lattice clouds (`--h-factor`); the scattered clouds take the smoothing lengths of
//! `Cloud::from_positions` and the builder's default support rule. With the wider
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
use common::clouds::{audit_json, clouds_by_names, CloudSpec};
use common::Norms;
use msph::boundary::Dirichlet;
use msph::krylov::{
    bicgstab, gmres, Identity, Ilu0, Jacobi, KrylovError, KrylovOptions, Preconditioner,
};
use msph::prelude::{kernel_by_name, Derivative, OperatorBuilder};
use msph::solve::SparseLu;
use msph::sparse::CsrMatrix;
use msph::validation::{fitted_order, TestFunction};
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
#[command(
    about = "2D / 3D Poisson problem with a manufactured solution: MSPH + sparse LU / Krylov"
)]
struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Dimension: 2 or 3.
    #[arg(long, default_value_t = 3)]
    dim: usize,
    /// Particles per axis of the lattice clouds (n^D particles each).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![11, 16, 21, 26, 31, 41, 51, 64])]
    sizes: Vec<usize>,
    /// Interior points of the scattered clouds (random, halton, clustered), plus the face
    /// points at spacing 1 / (ceil(n^(1/D)) + 1).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![1000, 4000, 16000])]
    particles: Vec<usize>,
    /// Kernel: quartic, gaussian, cubic or exponential.
    #[arg(long, default_value = "quartic")]
    kernel: String,
    /// Smoothing-length factor c of h = c d_{2D} (the distance to the 2D-th nearest particle)
    /// on the lattice clouds.
    #[arg(long, default_value_t = 1.3)]
    h_factor: f64,
    /// Clouds: uniform, jittered, graded, random, halton, clustered.
    #[arg(long, alias = "kinds", value_delimiter = ',', num_args = 1.., default_values_t = vec!["uniform".to_string()])]
    clouds: Vec<String>,
    /// Audit (spectral abscissa and radius of L_II) up to this many unknowns; above, the
    /// numbers are null (dense up to 1500, Arnoldi above).
    #[arg(long, default_value_t = 20_000)]
    audit_max: usize,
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
    /// Write `poisson_cube_<cloud>_<n>.vtk` (u, exact, error) here for clouds up to 10^5 particles.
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
    cloud: CloudSpec,
    n: usize,
}

fn run<const D: usize>(
    case: &Case,
    args: &Args,
    last_lu: &mut Option<(usize, f64)>,
) -> Result<Json, Box<dyn std::error::Error>> {
    let t_all = Instant::now();
    let bc = case.cloud.build::<D>(case.n, args.h_factor)?;
    let kernel = kernel_by_name(&args.kernel).ok_or("unknown kernel")?;
    let base = mem_start();
    let t = Instant::now();
    let ops = OperatorBuilder::new(&bc.cloud, &kernel)
        .request(Derivative::Laplacian)
        .build()?;
    let build_s = t.elapsed().as_secs_f64();
    let build_peak = mem_peak(&base);
    let build_kept = IN_USE.load(Relaxed).saturating_sub(base.heap) as f64;
    let lap = ops.matrix(Derivative::Laplacian)?;
    drop(ops);
    let f = TestFunction;
    let x = bc.positions();
    let exact: Vec<f64> = x.iter().map(|p| f.value(p)).collect();
    let minus_lap: Vec<f64> = x.iter().map(|p| -f.laplacian(p)).collect();
    let t = Instant::now();
    // A u_I = f_I - c, with A = -L_II and c = -L_IB g.
    let sys = Dirichlet::on_boundary(&lap, &bc.flags)?;
    let nnz_full = lap.pattern().nnz();
    drop(lap);
    let audit = audit_json(sys.matrix(), args.audit_max);
    let sys = sys.scaled(-1.0);
    let rhs = sys.rhs(&minus_lap, &exact)?;
    let assemble_s = t.elapsed().as_secs_f64();
    let m = sys.unknowns().len();
    let a = sys.matrix();
    let mut row = json!({
        "cloud": case.cloud.name(), "dim": D, "size": case.n,
        "per_axis": (!case.cloud.scattered()).then_some(case.n), "particles": bc.len(),
        "spacing": bc.spacing, "unknowns": m, "nnz_operator": nnz_full,
        "nnz_system": a.pattern().nnz(),
        "operator_build_seconds": build_s, "assemble_seconds": assemble_s,
        "operator_build_peak_bytes": mem_json(build_peak), "operator_bytes": build_kept,
        "iterations": null, "converged": null,
    });
    for (k, v) in audit.as_object().into_iter().flatten() {
        row[k] = v.clone();
    }
    let mut u_out = None;
    let predicted_lu = last_lu.map(|(m0, t0)| t0 * (m as f64 / m0 as f64).powi(2));
    let lu_ok = bc.len() <= args.lu_max && predicted_lu.is_none_or(|p| p <= args.lu_budget);
    if lu_ok {
        let (lu_row, x, seconds) = solve_lu(a, &rhs)?;
        let u = sys.scatter(&x, &exact)?;
        *last_lu = Some((m, seconds));
        row["lu"] = lu_row;
        row["lu"]["error"] = errors(&u, &exact, bc.cloud.volumes()).json();
        u_out = Some(u);
    } else {
        row["lu"] = json!({
            "skipped": if bc.len() > args.lu_max { "particles above --lu-max" } else { "predicted time above --lu-budget" },
            "predicted_seconds": predicted_lu,
        });
    }
    if bc.len() >= args.krylov_min {
        let (mut k_row, x) = solve_krylov(a, &rhs, args)?;
        let u = sys.scatter(&x, &exact)?;
        k_row["error"] = errors(&u, &exact, bc.cloud.volumes()).json();
        k_row["max_difference_from_lu"] = json!(u_out.as_ref().map(|ul: &Vec<f64>| {
            ul.iter()
                .zip(&u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        }));
        row["iterations"] = k_row["iterations"].clone();
        row["converged"] = k_row["converged"].clone();
        row["krylov"] = k_row;
        u_out = Some(u);
    }
    if let (Some(dir), Some(u)) = (&args.vtk_dir, &u_out)
        && bc.len() <= 100_000
    {
        row["vtk"] = json!(write_vtk(dir, case, bc.positions(), u, &exact)?);
    }
    row["wall_seconds"] = json!(t_all.elapsed().as_secs_f64());
    Ok(row)
}

/// The sparse LU solve of `a x = rhs` (`msph::solve::SparseLu`): its JSON row (times, peak
/// memory, the factors' probe error), the solution and the factor-plus-solve seconds.
fn solve_lu(
    a: &CsrMatrix,
    rhs: &[f64],
) -> Result<(Json, Vec<f64>, f64), Box<dyn std::error::Error>> {
    let base = mem_start();
    let t = Instant::now();
    let lu = SparseLu::factor(a)?;
    let factor_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let x = lu.solve(rhs)?;
    let solve_s = t.elapsed().as_secs_f64();
    let peak = mem_peak(&base);
    let row = json!({
        "factor_seconds": factor_s, "solve_seconds": solve_s, "peak_memory_bytes": mem_json(peak),
        "probe_error": lu.probe_error(),
    });
    Ok((row, x, factor_s + solve_s))
}

/// The preconditioned Krylov solve of `a x = rhs` chosen by `--method` and `--precond`: its
/// JSON row (times, iterations, residual, peak memory, whether it converged and, if not, the
/// typed stop) and the iterate reached.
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
    let result = match args.method.as_str() {
        "bicgstab" => bicgstab(a, rhs, &mut x, prec.as_ref(), &opts),
        "gmres" => gmres(a, rhs, &mut x, prec.as_ref(), &opts),
        other => return Err(format!("unknown method {other}").into()),
    };
    let solve_s = t.elapsed().as_secs_f64();
    let peak = mem_peak(&base);
    let mut row = json!({
        "method": args.method, "preconditioner": args.precond, "rtol": args.rtol,
        "setup_seconds": setup_s, "solve_seconds": solve_s, "peak_memory_bytes": mem_json(peak),
    });
    match result {
        Ok(stats) => {
            row["converged"] = json!(true);
            row["iterations"] = json!(stats.iterations);
            row["matvecs"] = json!(stats.matvecs);
            row["restarts"] = json!(stats.restarts);
            row["relative_residual"] = json!(stats.residual_norm / stats.rhs_norm);
        }
        Err(e) => {
            let iterations = match e {
                KrylovError::NotConverged { iterations, .. } => Some(iterations),
                KrylovError::Diverged { iteration, .. }
                | KrylovError::Stagnated { iteration, .. }
                | KrylovError::Breakdown { iteration, .. } => Some(iteration),
                _ => None,
            };
            row["converged"] = json!(false);
            row["iterations"] = json!(iterations);
            row["stop"] = json!(e.to_string());
        }
    }
    Ok((row, x))
}

/// Writes the solution, the exact field and the error as a VTK file in `dir`; returns its path.
fn write_vtk<const D: usize>(
    dir: &std::path::Path,
    case: &Case,
    positions: &[[f64; D]],
    u: &[f64],
    exact: &[f64],
) -> Result<String, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let err: Vec<f64> = u.iter().zip(exact).map(|(a, b)| a - b).collect();
    let name = case.cloud.name();
    let path = dir.join(format!("poisson_cube_{name}_{}d_{}.vtk", D, case.n));
    msph::vtk::write_points_file(
        &path,
        &format!("MSPH Poisson problem, {name} cloud, {D}D, size {}", case.n),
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
    common::check_sizes("--particles", &args.particles, 8, 1)?;
    if args.dim != 2 && args.dim != 3 {
        return Err(format!("--dim {}: 2 or 3", args.dim).into());
    }
    let clouds = clouds_by_names(&args.clouds)?;
    let t0 = Instant::now();
    let mut out = Vec::new();
    for &cloud in &clouds {
        let mut rows = Vec::new();
        let mut last_lu = None;
        if !args.json {
            println!(
                "\n{} cloud, {}D, {}, {} kernel, order 2; Krylov: {} + {}, rtol {:e}",
                cloud.name(),
                args.dim,
                if cloud.scattered() {
                    "h of Cloud::from_positions".to_string()
                } else {
                    format!("h = {} d_{}", args.h_factor, 2 * args.dim)
                },
                args.kernel,
                args.method,
                args.precond,
                args.rtol
            );
            println!("{:>6} {:>9} {:>8} | {:>7} {:>10} | {:>8} {:>8} {:>9} {:>9} {:>9} | {:>8} {:>6} {:>8} {:>9} {:>9} {:>9}",
                "n", "particles", "nnz/row", "build s", "abscissa", "LU fac s", "solve s", "RSS MB", "max err", "L2 err",
                "setup s", "iters", "solve s", "RSS MB", "max err", "L2 err");
        }
        let sizes = if cloud.scattered() {
            &args.particles
        } else {
            &args.sizes
        };
        for &n in sizes {
            let case = Case { cloud, n };
            let r = if args.dim == 2 {
                run::<2>(&case, &args, &mut last_lu)?
            } else {
                run::<3>(&case, &args, &mut last_lu)?
            };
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
                let iters = match (kr.get("iterations"), kr["converged"].as_bool()) {
                    (Some(v), Some(false)) => format!("{v}!"),
                    (Some(v), _) => v.to_string(),
                    _ => "-".to_string(),
                };
                println!(
                    "{:>6} {:>9} {:>8.1} | {:>7.2} {:>10} | {:>8} {:>8} {:>9} {:>9} {:>9} | {:>8} {:>6} {:>8} {:>9} {:>9} {:>9}",
                    n, r["particles"].as_u64().unwrap_or(0), g(&r, "nnz_system").unwrap_or(0.0) / g(&r, "unknowns").unwrap_or(1.0),
                    g(&r, "operator_build_seconds").unwrap_or(0.0),
                    ee(g(&r, "spectral_abscissa")),
                    num(g(lu, "factor_seconds"), 2), num(g(lu, "solve_seconds"), 3), rss(&lu["peak_memory_bytes"]),
                    ee(lu["error"].get("max").and_then(Json::as_f64)), ee(lu["error"].get("l2").and_then(Json::as_f64)),
                    num(g(kr, "setup_seconds"), 2), iters,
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
        // The solution error is O(h^2) on lattices; on scattered clouds the Laplacian's
        // truncation error is O(h) and so, at worst, is the solution's.
        let predicted = if cloud.scattered() { 1.0 } else { 2.0 };
        if !args.json {
            println!("  solution error order (least squares over sizes): max {omax:.2}, L2 {ol2:.2} (predicted {predicted})");
            if let Some(stop) = rows.iter().find_map(|r| r["krylov"]["stop"].as_str()) {
                println!("  (iterations marked ! did not converge; first stop: {stop})");
            }
        }
        out.push(json!({"cloud": cloud.name(), "rows": rows, "order_max": omax, "order_l2": ol2, "predicted_order": predicted}));
    }
    let wall = t0.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"problem": "poisson_cube", "solution": "exp(q.x) sin(k.x + phi)",
            "dim": args.dim, "kernel": args.kernel, "order": 2, "h_factor": args.h_factor,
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
