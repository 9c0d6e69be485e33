//! Operator-build throughput: neighbour search, order-2 build of the gradient and the Laplacian,
//! and their application, for random clouds in 1D, 2D and 3D, under rayon pools of the given
//! thread counts. Prints a markdown table.
//!
//! ```text
//! cargo run --release --example operator_throughput -- --sizes 1e3,1e4,1e5,1e6 --dims 1,2,3
//! ```
//!
//! The cloud: `n` points uniformly random in the unit cube (a fixed seed), volumes `1/n`, and
//! smoothing lengths by the paper's rule in 1D (`smoothing_lengths_1d`) and the k-nearest rule in
//! 2D and 3D (`smoothing_lengths_knn`), with the h factors given. Particles whose moment matrix is
//! ill-conditioned fall back to a lower order (`IllConditioned::FallBack`); the table counts them.
//!
//! The build's CPU time (user + system, all threads, 10 ms resolution) is printed next to its
//! wall time: on a machine shared with other work the wall time of a two-thread build is
//! inflated, its CPU time much less so.
//!
//! Peak memory is the growth of the resident-set high-water mark (`VmHWM` of
//! `/proc/self/status`, reset before each build through `/proc/self/clear_refs`) over the
//! resident set before the build: the cloud itself is not counted, the neighbour lists, the
//! weights and all temporaries are.

use clap::Parser;
use msph::neighbours::{find_neighbours, ExtendedCloud};
use msph::prelude::*;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "MSPH operator build throughput (markdown table)")]
struct Args {
    /// Particle counts, comma-separated (1e3 notation allowed).
    #[arg(long, default_value = "1e3,1e4,1e5,1e6", value_delimiter = ',')]
    sizes: Vec<String>,
    /// Dimensions, comma-separated.
    #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
    dims: Vec<usize>,
    /// Rayon thread counts, comma-separated.
    #[arg(long, default_value = "1,2", value_delimiter = ',')]
    threads: Vec<usize>,
    /// h factors for 1D, 2D, 3D.
    #[arg(long, default_value = "1.5,1.3,1.0", value_delimiter = ',')]
    factors: Vec<f64>,
    /// Kernel name.
    #[arg(long, default_value = "gaussian")]
    kernel: String,
    /// Repetitions of each timing (the minimum is reported).
    #[arg(long, default_value_t = 1)]
    reps: usize,
}

fn status_kib(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with(key))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// CPU time (user + system) of the process so far, in seconds, from `/proc/self/stat` (clock
/// ticks of 10 ms).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

struct Row {
    dim: usize,
    n: usize,
    threads: usize,
    neighbours: f64,
    fallbacks: usize,
    search: f64,
    build: f64,
    build_cpu: f64,
    apply: f64,
    weight_bytes: usize,
    peak_bytes: Option<u64>,
}

fn run<const D: usize>(
    n: usize,
    factor: f64,
    kernel: &dyn Kernel,
    args: &Args,
    rows: &mut Vec<Row>,
) {
    let p: Vec<[f64; D]> =
        msph::validation::random_points(n, 0x5EED ^ (n as u64) ^ ((D as u64) << 40));
    let h = if D == 1 {
        let x: Vec<f64> = p.iter().map(|q| q[0]).collect();
        smoothing_lengths_1d(&x, factor).expect("distinct random points")
    } else {
        smoothing_lengths_knn(&p, factor).expect("distinct random points")
    };
    let cloud = Cloud::new(p, vec![1.0 / n as f64; n], h).expect("valid cloud");
    let f: Vec<f64> = cloud
        .positions()
        .iter()
        .map(|x| x.iter().map(|v| (3.0 * v).sin()).sum())
        .collect();
    let mut reqs: Vec<Derivative> = (0..D).map(Derivative::D).collect();
    reqs.push(Derivative::Laplacian);
    for &t in &args.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let mut search = f64::INFINITY;
            let mut build = f64::INFINITY;
            let mut build_cpu = f64::INFINITY;
            let mut apply = f64::INFINITY;
            let mut peak = None;
            let mut stats = (0.0, 0, 0);
            for _ in 0..args.reps {
                let t0 = Instant::now();
                let ext = ExtendedCloud::new(&cloud, &[], 0.0).expect("no planes");
                let pat = find_neighbours(&ext, kernel.support(), PairSmoothing::Gather)
                    .expect("neighbours");
                search = search.min(t0.elapsed().as_secs_f64());
                drop(pat);
                drop(ext);

                let before = status_kib("VmRSS:");
                reset_peak();
                let c0 = cpu_seconds();
                let t0 = Instant::now();
                let ops = OperatorBuilder::new(&cloud, kernel)
                    .requests(reqs.iter().copied())
                    .on_ill_conditioned(IllConditioned::FallBack)
                    .build()
                    .expect("build");
                build = build.min(t0.elapsed().as_secs_f64());
                if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
                    build_cpu = build_cpu.min(b - a);
                }
                let after = status_kib("VmHWM:");
                if let (Some(b), Some(a)) = (before, after) {
                    peak = Some(a.saturating_sub(b) * 1024);
                }
                let mut out = vec![0.0; n];
                let t0 = Instant::now();
                for &d in &reqs {
                    ops.apply_into(d, &f, &mut out).expect("requested");
                }
                apply = apply.min(t0.elapsed().as_secs_f64());
                let nnz = ops.pattern().nnz();
                stats = (
                    nnz as f64 / n as f64,
                    ops.reports().iter().filter(|r| r.order < 2).count(),
                    nnz * (8 * reqs.len()),
                );
            }
            rows.push(Row {
                dim: D,
                n,
                threads: t,
                neighbours: stats.0,
                fallbacks: stats.1,
                search,
                build,
                build_cpu,
                apply,
                weight_bytes: stats.2,
                peak_bytes: peak,
            });
        });
    }
}

fn main() {
    let args = Args::parse();
    let kernel = kernel_by_name(&args.kernel).expect("known kernel name");
    let sizes: Vec<usize> = args
        .sizes
        .iter()
        .map(|s| s.trim().parse::<f64>().expect("a number") as usize)
        .collect();
    let mut rows = Vec::new();
    for &d in &args.dims {
        let factor = args.factors[d - 1];
        for &n in &sizes {
            match d {
                1 => run::<1>(n, factor, &*kernel, &args, &mut rows),
                2 => run::<2>(n, factor, &*kernel, &args, &mut rows),
                3 => run::<3>(n, factor, &*kernel, &args, &mut rows),
                _ => panic!("dimension {d} is not 1, 2 or 3"),
            }
        }
    }
    println!(
        "kernel {}, order 2, outputs: gradient (D components) + Laplacian; h factors {:?}",
        args.kernel, args.factors
    );
    println!();
    println!("| D | particles | threads | neighbours/particle | fallbacks | search s | build s | build CPU s | build ns/particle | build Mparticles/s | apply s | weights+cols MB | peak MB |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let cols = r.neighbours * r.n as f64 * 8.0;
        println!(
            "| {} | {} | {} | {:.1} | {} | {:.3} | {:.3} | {:.2} | {:.0} | {:.2} | {:.4} | {:.0} | {} |",
            r.dim,
            r.n,
            r.threads,
            r.neighbours,
            r.fallbacks,
            r.search,
            r.build,
            r.build_cpu,
            r.build * 1e9 / r.n as f64,
            r.n as f64 / r.build / 1e6,
            r.apply,
            (r.weight_bytes as f64 + cols) / 1e6,
            r.peak_bytes
                .map_or("n/a".to_string(), |b| format!("{:.0}", b as f64 / 1e6)),
        );
    }
}
