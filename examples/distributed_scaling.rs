//! Costs of the distributed pipeline on the Poisson cube of `poisson_cube.rs` (quartic spline,
//! `h = 1.3 d_6`, Dirichlet particles on the faces): partition, halo, operator build, mat-vec
//! with halo exchange, and a BiCGSTAB solve, each the slowest rank's time; halo sizes and bytes
//! per mat-vec against the partition's surface. Run under MPI, one row per run:
//!
//! ```text
//! cargo build --release --features mpi --example distributed_scaling
//! for p in 1 2 4; do
//!   RAYON_NUM_THREADS=1 mpirun --oversubscribe -np $p \
//!     target/release/examples/distributed_scaling --per-axis 46          # strong scaling
//!   RAYON_NUM_THREADS=1 mpirun --oversubscribe -np $p \
//!     target/release/examples/distributed_scaling --per-axis 46 --weak   # weak scaling
//! done
//! ```
//!
//! Every rank generates the whole cloud and its smoothing lengths (not timed), then starts from
//! its block of indices, as a code reading its piece of a file would.
//!
//! Columns: `halo` the halo particles received (all ranks), `used` the halo columns the
//! Laplacian's rows use (what each mat-vec exchanges), `layer` the owned particles with a column
//! on another rank (the partition's surface, one support deep), `B/mv` the bytes moved per
//! mat-vec (all ranks), `nbr` the most ranks one rank exchanges with, `boxes` the most boxes
//! describing one rank's region in the halo search, `rows nnz` the stored
//! entries of the owned rows, `local nnz` those of the local build (the halo's truncated rows
//! included), and the slowest rank's seconds for each stage; then the CPU seconds of the build,
//! a mat-vec and the solve summed over ranks (the work, whatever the machine's load).

use clap::Parser;
use mpi::traits::*;
use msph::distributed::{
    bicgstab, BlockPreconditioner, DistMatrix, DistributedCloud, DistributedOperatorBuilder,
    DistributedOperators, GlobalRows, Halo,
};
use msph::krylov::KrylovOptions;
use msph::prelude::{Derivative, QuarticSpline};
use msph::validation::{unit_box, BoxCloud, CloudKind, TestFunction};
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Distributed MSPH Poisson cube: partition, halo, build, mat-vec, BiCGSTAB")]
struct Args {
    /// Particles per axis on one rank (the cube has n^3 particles).
    #[arg(long, default_value_t = 46)]
    per_axis: usize,
    /// Weak scaling: n^3 particles per rank (n p^(1/3) per axis) instead of n^3 in all.
    #[arg(long)]
    weak: bool,
    /// Cloud: uniform or jittered.
    #[arg(long, default_value = "jittered")]
    kind: String,
    /// Mat-vecs timed.
    #[arg(long, default_value_t = 20)]
    matvecs: usize,
    /// BiCGSTAB solves timed (0: none).
    #[arg(long, default_value_t = 1)]
    solves: usize,
    /// Preconditioner: none, jacobi or ilu0 (per rank).
    #[arg(long, default_value = "jacobi")]
    precond: String,
    /// Relative residual tolerance of the solve.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// Print the header line.
    #[arg(long)]
    header: bool,
}

/// This process's CPU seconds (user and system, all threads) from `/proc/self/stat`, in clock
/// ticks of 10 ms: on a machine shared with other work, wall times measure the load, CPU times
/// the work (MPI's busy waiting included).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime and stime are 12 and 13.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

/// The slowest rank's value.
fn slowest<C: Communicator>(w: &C, t: f64) -> f64 {
    let mut m = 0.0;
    w.all_reduce_into(&t, &mut m, mpi::collective::SystemOperation::max());
    m
}

fn sum_f64<C: Communicator>(w: &C, x: f64) -> f64 {
    let mut s = 0.0;
    w.all_reduce_into(&x, &mut s, mpi::collective::SystemOperation::sum());
    s
}

fn total<C: Communicator>(w: &C, x: u64) -> u64 {
    let mut s = 0;
    w.all_reduce_into(&x, &mut s, mpi::collective::SystemOperation::sum());
    s
}

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The test cloud: `--per-axis` particles an axis, times the cube root of the ranks with
/// `--weak`.
fn test_cloud(args: &Args, ranks: usize) -> Res<BoxCloud<3>> {
    let n = if args.weak {
        (args.per_axis as f64 * (ranks as f64).cbrt()).round() as usize
    } else {
        args.per_axis
    };
    let kind = match args.kind.as_str() {
        "uniform" => CloudKind::Uniform,
        "jittered" => CloudKind::Jittered {
            amplitude: 0.4,
            seed: 5,
        },
        k => return Err(format!("unknown cloud kind {k}: uniform or jittered").into()),
    };
    Ok(unit_box::<3>(n, kind)?)
}

/// The slowest rank's wall time and the CPU time summed over the ranks of one mat-vec, over
/// `--matvecs` mat-vecs of the Laplacian applied to the exact solution.
fn time_matvecs<C: Communicator>(w: &C, args: &Args, lap: &DistMatrix, x: &[f64]) -> (f64, f64) {
    let mut y = vec![0.0; lap.len()];
    let mut work = Vec::new();
    lap.apply_with(w, x, &mut y, &mut work);
    w.barrier();
    let (t, c) = (Instant::now(), cpu_seconds());
    for _ in 0..args.matvecs {
        lap.apply_with(w, x, &mut y, &mut work);
    }
    let per = args.matvecs.max(1) as f64;
    (
        slowest(w, t.elapsed().as_secs_f64()) / per,
        sum_f64(w, cpu_seconds() - c) / per,
    )
}

/// The Dirichlet solve's measurements (the last of `--solves`).
#[derive(Default)]
struct Solve {
    wall_s: f64,
    cpu_s: f64,
    iterations: usize,
    max_error: f64,
}

/// The Dirichlet system of the Poisson problem on the cube (boundary particles eliminated),
/// solved `--solves` times by BiCGSTAB.
fn time_solves<C: Communicator>(
    w: &C,
    args: &Args,
    bc: &BoxCloud<3>,
    ops: &DistributedOperators<3>,
    rows: &GlobalRows,
    exact: &[f64],
) -> Res<Solve> {
    let f = TestFunction;
    let (a_rows, coupling) = rows.restrict(|j| bc.on_boundary[j], |j| exact[j], -1.0);
    let a = DistMatrix::new(w, a_rows, |j| ops.owner_of(j))?;
    let b: Vec<f64> = a
        .rows()
        .iter()
        .zip(&coupling)
        .map(|(&i, c)| -f.laplacian(&bc.positions[i]) - c)
        .collect();
    let m = BlockPreconditioner::by_name(w, &args.precond, &a)?;
    let opts = KrylovOptions::default().rtol(args.rtol).max_iter(20_000);
    let mut out = Solve::default();
    for _ in 0..args.solves {
        let mut xs = vec![0.0; a.len()];
        w.barrier();
        let (t, c) = (Instant::now(), cpu_seconds());
        let s = bicgstab(w, &a, &b, &mut xs, &m, &opts)?;
        out.wall_s = slowest(w, t.elapsed().as_secs_f64());
        out.cpu_s = sum_f64(w, cpu_seconds() - c);
        out.iterations = s.iterations;
        let e = a
            .rows()
            .iter()
            .zip(&xs)
            .fold(0.0f64, |d, (&i, v)| d.max((v - exact[i]).abs()));
        out.max_error = slowest(w, e);
    }
    Ok(out)
}

fn main() -> Res<()> {
    let args = Args::parse();
    let universe = mpi::initialize().ok_or("MPI initialises once")?;
    let w = universe.world();
    let p = w.size() as usize;
    let bc = test_cloud(&args, p)?;
    let cloud = bc.cloud(1.3)?;
    let kernel = QuarticSpline;
    w.barrier();
    let t = Instant::now();
    let dc = DistributedCloud::from_replicated(&w, &cloud, Halo::for_kernel(&kernel))?;
    let setup_s = slowest(&w, t.elapsed().as_secs_f64());
    let st = dc.stats().clone();
    let (t, c) = (Instant::now(), cpu_seconds());
    let ops = DistributedOperatorBuilder::new(&dc, &kernel)
        .request(Derivative::Laplacian)
        .build(&w)?;
    let build_s = slowest(&w, t.elapsed().as_secs_f64());
    let build_cpu = sum_f64(&w, cpu_seconds() - c);
    let local_nnz = ops.local().pattern().nnz() as u64;
    let f = TestFunction;
    let exact: Vec<f64> = bc.positions.iter().map(|x| f.value(x)).collect();
    let (rows, _) = ops.rows(Derivative::Laplacian, &[])?;
    let t = Instant::now();
    let lap = DistMatrix::new(&w, rows.clone(), |j| ops.owner_of(j))?;
    let assemble_s = slowest(&w, t.elapsed().as_secs_f64());
    // The partition's surface: owned particles with a column owned elsewhere.
    let layer = (0..rows.len())
        .filter(|&k| {
            rows.row(k)
                .0
                .iter()
                .any(|&j| ops.owner_of(j) != Some(dc.rank()))
        })
        .count() as u64;
    let x: Vec<f64> = lap.rows().iter().map(|&g| exact[g]).collect();
    let (matvec_s, matvec_cpu) = time_matvecs(&w, &args, &lap, &x);
    let solve = time_solves(&w, &args, &bc, &ops, &rows, &exact)?;
    let ex = lap.exchange();
    let used = total(&w, ex.received() as u64);
    let halo = total(&w, st.halo as u64);
    let layer_all = total(&w, layer);
    let rows_nnz = total(&w, lap.nnz() as u64);
    let local_all = total(&w, local_nnz);
    let nbr = slowest(&w, ex.sources().max(ex.destinations()) as f64) as usize;
    let boxes = slowest(&w, st.boxes as f64) as usize;
    if w.rank() == 0 {
        if args.header {
            println!(
                "{:>5} {:>9} {:>6} | {:>8} {:>8} {:>8} {:>10} {:>3} {:>5} | {:>10} {:>10} | {:>7} {:>7} {:>7} {:>9} {:>7} {:>5} {:>8} | {:>9} {:>10} {:>9}",
                "ranks", "particles", "weak", "halo", "used", "layer", "B/mv", "nbr", "boxes", "rows nnz",
                "local nnz", "setup s", "build s", "asm s", "matvec ms", "solve s", "iters", "max err",
                "build cpu", "mv cpu ms", "solve cpu"
            );
        }
        println!(
            "{:>5} {:>9} {:>6} | {:>8} {:>8} {:>8} {:>10} {:>3} {:>5} | {:>10} {:>10} | {:>7.3} {:>7.3} {:>7.3} {:>9.3} {:>7.3} {:>5} {:>8.1e} | {:>9.2} {:>10.2} {:>9.2}",
            p,
            dc.global_len(),
            args.weak,
            halo,
            used,
            layer_all,
            8 * used,
            nbr,
            boxes,
            rows_nnz,
            local_all,
            setup_s,
            build_s,
            assemble_s,
            1e3 * matvec_s,
            solve.wall_s,
            solve.iterations,
            solve.max_error,
            build_cpu,
            1e3 * matvec_cpu,
            solve.cpu_s
        );
    }
    Ok(())
}
