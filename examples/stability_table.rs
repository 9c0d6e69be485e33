//! The stability of the default Laplacian on scattered clouds: for each cloud, the Dirichlet
//! Laplacian's interior block (the boundary points eliminated) with the stability pass off
//! (`Stability::Report`, the moment system's weights) and on (`Stability::Positive`, the 2D and
//! 3D default): its spectral abscissa against the continuous `-D pi^2`, the Laplacian's RMS and
//! max error on the validation's test function over the interior particles, the rows refitted,
//! the rows left not positive, and the build's wall time.
//!
//! ```text
//! cargo run --release --example stability_table -- --dims 2,3 --sizes 1e3,4e3
//! ```
//!
//! Clouds: `msph::boundary::BoundaryCloud::unit_box` (random, Halton, clustered: `n` interior
//! points of `msph::validation::Scatter` at least `FACE_MARGIN` boundary spacings from the faces,
//! and boundary points on the faces at spacing about `n^(-1/D)`), or a lattice / jittered
//! lattice of the unit box's interior with boundary points on its faces; volumes and smoothing
//! lengths by `Cloud::from_positions`. The abscissa is
//! from the dense eigenvalue solve (`msph::audit::eigenvalues`) up to `--dense-max` unknowns,
//! by shift-invert Arnoldi with its error bound up to `--sparse-max`, and `-` above it.

use clap::Parser;
use msph::audit::{eigenvalues, rightmost_eigenvalues, RightmostOptions};
use msph::boundary::BoundaryCloud;
use msph::operators::Stability;
use msph::prelude::*;
use msph::sparse::{CsrMatrix, SparsityPattern};
use msph::validation::{Scatter, TestFunction};
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "Stability of the Dirichlet Laplacian on scattered clouds (markdown table)")]
struct Args {
    /// Interior particle counts (1e3 notation allowed).
    #[arg(long, default_value = "1e3", value_delimiter = ',')]
    sizes: Vec<String>,
    /// Dimensions.
    #[arg(long, default_value = "2", value_delimiter = ',')]
    dims: Vec<usize>,
    /// The Taylor order of the builds.
    #[arg(long, default_value_t = 2)]
    order: usize,
    /// Clouds: random, halton, clustered, lattice, jittered.
    #[arg(
        long,
        default_value = "random,halton,clustered,lattice,jittered",
        value_delimiter = ','
    )]
    clouds: Vec<String>,
    /// Stability policies compared: report (the moment system's weights), positive (the
    /// default), strict.
    #[arg(long, default_value = "report,positive", value_delimiter = ',')]
    policies: Vec<String>,
    /// Kernel name.
    #[arg(long, default_value = "gaussian")]
    kernel: String,
    /// Interior points closer to the box's boundary than this many boundary spacings are
    /// dropped; negative (the default): the scattered clouds are
    /// `msph::boundary::BoundaryCloud::unit_box` (a margin of `FACE_MARGIN` spacings), the
    /// lattices keep every point.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    clearance: f64,
    /// Builds timed (the least wall and CPU times are printed), on one thread.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// The largest interior block whose spectrum is computed (dense, O(n^3)).
    #[arg(long, default_value_t = 4000)]
    dense_max: usize,
    /// The largest interior block whose rightmost eigenvalues are computed by shift-invert
    /// Arnoldi (`msph::audit::rightmost_eigenvalues`) when the dense solve is not.
    #[arg(long, default_value_t = 0)]
    sparse_max: usize,
}

/// Interior points and boundary points of the unit box.
fn cloud_points<const D: usize>(
    kind: &str,
    n: usize,
    clearance: f64,
) -> (Vec<[f64; D]>, Vec<bool>) {
    let s = (n as f64).powf(1.0 / D as f64);
    let m = s.round().max(2.0) as usize;
    let interior: Vec<[f64; D]> = match kind {
        "random" => Scatter::Random { seed: 1 }.points(n),
        "halton" => Scatter::Halton.points(n),
        "clustered" => Scatter::Clustered { seed: 1 }.points(n),
        "lattice" | "jittered" => {
            let dx = 1.0 / (m + 1) as f64;
            let jitter = Scatter::Random { seed: 3 }.points::<D>(m.pow(D as u32));
            (0..m.pow(D as u32))
                .map(|k| {
                    std::array::from_fn(|a| {
                        let i = (k / m.pow(a as u32)) % m;
                        let off = if kind == "jittered" {
                            0.4 * (jitter[k][a] - 0.5)
                        } else {
                            0.0
                        };
                        (i as f64 + 1.0 + off) * dx
                    })
                })
                .collect()
        }
        other => panic!("unknown cloud {other}"),
    };
    // Boundary points on every face, a lattice of spacing 1 / nb.
    let nb = m + 1;
    let c = clearance / nb as f64;
    let mut pts: Vec<[f64; D]> = interior
        .into_iter()
        .filter(|p| p.iter().all(|&x| x >= c && x <= 1.0 - c))
        .collect();
    let mut held = vec![false; pts.len()];
    let face: Vec<[f64; D]> = (0..(nb + 1).pow(D as u32))
        .map(|k| {
            std::array::from_fn(|a| ((k / (nb + 1).pow(a as u32)) % (nb + 1)) as f64 / nb as f64)
        })
        .filter(|p: &[f64; D]| p.iter().any(|&x| x == 0.0 || x == 1.0))
        .collect();
    held.extend(std::iter::repeat_n(true, face.len()));
    pts.extend(face);
    // Interior points closer to a boundary point than 1e-3 of the spacing would be near
    // duplicates: none of the generators here places any (they draw from [0, 1)).
    (pts, held)
}

/// The pool of one thread the builds run on (one pool for the whole run: its thread's CPU time
/// stays counted in [`cpu_seconds`]).
fn one_thread() -> &'static rayon::ThreadPool {
    static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a pool of one thread")
    })
}

/// The CPU time of this process's threads so far, in seconds (Linux: the sum of
/// `/proc/self/task/*/schedstat`; `NaN` elsewhere): a build's cost on a shared machine, where
/// its wall time also counts the other processes' time slices.
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    let mut ns = 0u64;
    for t in tasks.flatten() {
        let stat = std::fs::read_to_string(t.path().join("schedstat")).unwrap_or_default();
        ns += stat
            .split_whitespace()
            .next()
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
    }
    ns as f64 * 1e-9
}

/// The interior block of `l` (rows and columns of the particles not held).
fn interior_block(l: &CsrMatrix, held: &[bool]) -> CsrMatrix {
    let mut index = vec![usize::MAX; held.len()];
    let mut k = 0;
    for (i, &h) in held.iter().enumerate() {
        if !h {
            index[i] = k;
            k += 1;
        }
    }
    let (mut ptr, mut col, mut val) = (vec![0], Vec::new(), Vec::new());
    for i in (0..held.len()).filter(|&i| !held[i]) {
        let (c, w) = l.row(i);
        for (&j, &v) in c.iter().zip(w) {
            if !held[j] {
                col.push(index[j]);
                val.push(v);
            }
        }
        ptr.push(col.len());
    }
    let p = SparsityPattern::new(k, k, ptr, col).expect("sorted rows");
    CsrMatrix::new(Arc::new(p), val)
}

fn row<const D: usize>(
    args: &Args,
    kind: &str,
    n: usize,
    policy: Stability,
) -> Result<String, MsphError> {
    let kernel = kernel_by_name(&args.kernel).expect("known kernel");
    let (cloud, held) = match kind {
        "random" | "halton" | "clustered" if args.clearance < 0.0 => {
            let scatter = match kind {
                "random" => Scatter::Random { seed: 1 },
                "halton" => Scatter::Halton,
                _ => Scatter::Clustered { seed: 1 },
            };
            let bc = BoundaryCloud::<D>::unit_box(scatter, n)?;
            let held = bc.flags.boundary_mask();
            (bc.cloud, held)
        }
        _ => {
            let (pts, held) = cloud_points::<D>(kind, n, args.clearance.max(0.0));
            (Cloud::from_positions(pts)?, held)
        }
    };
    let mut wall = f64::INFINITY;
    let mut cpu = f64::INFINITY;
    let mut built = None;
    for _ in 0..args.repeat.max(1) {
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        let ops = one_thread().install(|| {
            OperatorBuilder::new(&cloud, kernel.as_ref())
                .order(args.order)
                .stability(policy)
                .request(Derivative::Laplacian)
                .build()
        })?;
        wall = wall.min(t0.elapsed().as_secs_f64());
        cpu = cpu.min(cpu_seconds() - c0);
        built = Some(ops);
    }
    let ops = built.expect("built once at least");
    let l = ops.matrix(Derivative::Laplacian)?;
    let f = TestFunction;
    let u: Vec<f64> = cloud.positions().iter().map(|x| f.value(x)).collect();
    let lu = l.mul_vec(&u);
    let (mut se, mut emax, mut ni) = (0.0, 0.0f64, 0usize);
    for (i, x) in cloud.positions().iter().enumerate() {
        if !held[i] {
            let e = (lu[i] - f.laplacian(x)).abs();
            se += e * e;
            emax = emax.max(e);
            ni += 1;
        }
    }
    let rms = (se / ni as f64).sqrt();
    let s = ops.summary();
    let interior_not_positive = ops
        .reports()
        .iter()
        .zip(&held)
        .filter(|(r, h)| !**h && r.gershgorin > 1e-12)
        .count();
    let continuous = -(D as f64) * std::f64::consts::PI.powi(2);
    let abscissa = if ni <= args.dense_max {
        let ev = eigenvalues(&interior_block(&l, &held))?;
        let a = ev.iter().map(|e| e.0).fold(f64::NEG_INFINITY, f64::max);
        format!("{a:.4e} ({:+.1} %)", 100.0 * (a / continuous - 1.0))
    } else if ni <= args.sparse_max {
        let r = rightmost_eigenvalues(&interior_block(&l, &held), &RightmostOptions::default())?;
        let a = r.spectral_abscissa;
        format!(
            "{a:.4e} ({:+.1} %, bound {:.0e}{})",
            100.0 * (a / continuous - 1.0),
            r.abscissa_bound,
            if r.converged { "" } else { ", not converged" }
        )
    } else {
        "-".into()
    };
    Ok(format!(
        "| {D}D {kind} | {ni} | {policy:?} | {abscissa} | {rms:.3e} | {emax:.3e} | {:.1} | {} | {interior_not_positive} | {wall:.3} | {cpu:.3} |",
        emax / rms,
        s.positive,
    ))
}

fn main() {
    let args = Args::parse();
    println!("| cloud | interior | stability | spectral abscissa (vs -D pi^2) | Laplacian RMS | max | max/RMS | refitted | interior not positive | build wall (s) | build CPU (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for &d in &args.dims {
        for size in &args.sizes {
            let n = size.parse::<f64>().expect("a size") as usize;
            for kind in &args.clouds {
                for policy in &args.policies {
                    let policy = match policy.as_str() {
                        "report" => Stability::Report,
                        "positive" => Stability::Positive,
                        "strict" => Stability::Strict,
                        other => panic!("unknown policy {other}"),
                    };
                    let r = match d {
                        2 => row::<2>(&args, kind, n, policy),
                        3 => row::<3>(&args, kind, n, policy),
                        _ => panic!("2 or 3 dimensions"),
                    };
                    match r {
                        Ok(line) => println!("{line}"),
                        Err(e) => println!("| {d}D {kind} | {n} | {policy:?} | error: {e} |"),
                    }
                }
            }
        }
    }
}
