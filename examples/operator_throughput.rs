//! Operator-build throughput beside accuracy: neighbour search, build (at each Taylor order of
//! `--orders`, default 2) of the gradient
//! and the Laplacian with the default support (rule, adaptive enlargement), their application,
//! and the errors of the gradient and Laplacian of `f = sin 2x cos 3y exp(z / 2)`, on sample
//! clouds in 1D, 2D and 3D under rayon pools of the given thread counts. Prints a markdown table,
//! or with `--json` one JSON object per row.
//!
//! ```text
//! cargo run --release --example operator_throughput -- --sizes 1e3,1e4,1e5,1e6 --dims 1,2,3
//! cargo run --release --example operator_throughput -- --dims 2,3 --clouds random,halton,clustered,lattice,jittered --json
//! ```
//!
//! The clouds (unit box): `random` (uniform, a fixed seed) and `halton` with volumes `1/n`;
//! `clustered` (density varying 10:1, `msph::validation::Scatter::Clustered`) with the
//! k-nearest-neighbour volumes of `volumes_knn`; `lattice` and `jittered` (0.4 spacings) with
//! their cell volumes, `round(n^(1/D))` points per axis. Smoothing lengths by the paper's rule in
//! 1D (`smoothing_lengths_1d`) and the k-nearest rule in 2D and 3D (`smoothing_lengths_knn`),
//! with the h factors given (the README's 1.5, 1.3, 1.0); the builder's default support rule
//! then raises h where a particle has too few neighbours, and the adaptive step (here in 1D too)
//! enlarges the stencils that still fail. The table counts the enlarged stencils, and those
//! solved by least squares: with the default moment system in 2D and 3D
//! (`MomentSystem::TruncationFit`) the stencils whose support a wall truncates (first or third
//! moment above its threshold, and in 2D the layer inside the walls) get a least-squares fit one
//! order higher; `--system boundary-fit` gives the first-moment test alone, `--system kernel`
//! the paper's Eq. 2.5 everywhere. `--worst N` prints the particles of largest Laplacian error
//! with their stencil reports.
//!
//! Errors: RMS and max over all particles, and the Laplacian's RMS over the interior (farther
//! than `R h_i` from the boundary, `R = 2` the kernel support) and over the boundary layer.
//!
//! The build's CPU time (user + system, all threads, 10 ms resolution) is printed next to its
//! wall time: on a machine shared with other work the wall time of a two-thread build is
//! inflated, its CPU time much less so.
//!
//! Peak memory is the growth of the resident-set high-water mark (`VmHWM` of
//! `/proc/self/status`, reset before each build through `/proc/self/clear_refs`) over the
//! resident set before the build: the cloud itself is not counted, the neighbour lists, the
//! weights and all temporaries are.

mod common;
use clap::Parser;
use common::field;
use msph::operators::MomentSystem;
use msph::prelude::*;
use msph::validation::{unit_box, CloudKind, Scatter};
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
    /// Taylor orders, comma-separated (one row per order, JSON key `order`).
    #[arg(long, default_value = "2", value_delimiter = ',')]
    orders: Vec<usize>,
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
    /// Clouds, comma-separated: random, halton, clustered, lattice, jittered.
    #[arg(long, default_value = "random", value_delimiter = ',')]
    clouds: Vec<String>,
    /// One JSON object per row instead of the table.
    #[arg(long)]
    json: bool,
    /// The moment system: `default` (the builder's), `kernel` (Eq. 2.5 everywhere),
    /// `least-squares` (everywhere), `boundary-fit` (a fit one order higher where the first moment
    /// exceeds `--first-moment`), or `truncation-fit` (also where the third moment exceeds
    /// `--third-moment`, and around the particles whose first moment exceeds `--layer`).
    #[arg(long, default_value = "default")]
    system: String,
    /// The stability pass of the Laplacian rows: `default` (the builder's: positive refit in
    /// 2D and 3D), `report` (the moment system's weights), `positive`.
    #[arg(long, default_value = "default")]
    stability: String,
    /// The first-moment threshold of `--system boundary-fit` and `truncation-fit`.
    #[arg(long, default_value_t = MomentSystem::TRUNCATED)]
    first_moment: f64,
    /// The builder's quality limit (default: the builder's, 10).
    #[arg(long)]
    quality_limit: Option<f64>,
    /// The third-moment threshold of `--system truncation-fit`.
    #[arg(long, default_value_t = MomentSystem::THIRD_MOMENT)]
    third_moment: f64,
    /// The boundary layer's first-moment threshold of `--system truncation-fit` (`inf`: no layer).
    #[arg(long, default_value_t = f64::INFINITY)]
    layer: f64,
    /// Also print, per row, the particles of the `N` largest Laplacian errors with their
    /// stencil reports (one JSON object each, key `worst`).
    #[arg(long, default_value_t = 0)]
    worst: usize,
}

impl Args {
    fn system(&self, dim: usize) -> MomentSystem {
        match self.system.as_str() {
            "default" => MomentSystem::default_for(dim),
            "kernel" => MomentSystem::Kernel,
            "least-squares" => MomentSystem::LeastSquares,
            "boundary-fit" => MomentSystem::BoundaryFit {
                first_moment: self.first_moment,
            },
            "truncation-fit" => MomentSystem::TruncationFit {
                first_moment: self.first_moment,
                third_moment: self.third_moment,
                layer: self.layer,
            },
            s => {
                panic!(
                    "unknown moment system {s}: default, kernel, least-squares, boundary-fit or truncation-fit"
                )
            }
        }
    }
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

#[derive(serde::Serialize)]
struct Row {
    dim: usize,
    order: usize,
    cloud: String,
    #[serde(rename = "particles")]
    n: usize,
    threads: usize,
    neighbours: f64,
    enlarged: usize,
    least_squares: usize,
    fallbacks: usize,
    poor: usize,
    #[serde(rename = "search_s")]
    search: f64,
    #[serde(rename = "build_s")]
    build: f64,
    #[serde(rename = "build_cpu_s")]
    build_cpu: f64,
    #[serde(rename = "apply_s")]
    apply: f64,
    weight_bytes: usize,
    peak_bytes: Option<u64>,
    gradient_rms: f64,
    gradient_max: f64,
    laplacian_rms: f64,
    laplacian_max: f64,
    laplacian_interior_rms: f64,
    laplacian_boundary_rms: f64,
    laplacian_boundary_max: f64,
    /// Where the Laplacian's largest error is: the particle's distance to the boundary over h.
    laplacian_argmax_wall_h: f64,
}

/// The cloud of the given name with `n` particles (about `n` for lattices).
fn make_cloud<const D: usize>(name: &str, n: usize, factor: f64) -> Cloud<D> {
    let seed = 0x5EED ^ (n as u64) ^ ((D as u64) << 40);
    let (p, v): (Vec<[f64; D]>, Vec<f64>) = match name {
        "random" | "halton" | "clustered" => {
            let kind = match name {
                "random" => Scatter::Random { seed },
                "halton" => Scatter::Halton,
                _ => Scatter::Clustered { seed },
            };
            let p = kind.points::<D>(n);
            let v = if name == "clustered" {
                volumes_knn(&p, msph::cloud::VOLUME_NEIGHBOURS[D - 1]).expect("distinct points")
            } else {
                vec![1.0 / n as f64; n]
            };
            (p, v)
        }
        "lattice" | "jittered" => {
            let m = ((n as f64).powf(1.0 / D as f64).round() as usize).max(2);
            let kind = if name == "lattice" {
                CloudKind::Uniform
            } else {
                CloudKind::Jittered {
                    amplitude: 0.4,
                    seed,
                }
            };
            let b = unit_box::<D>(m, kind).expect("box");
            (b.positions, b.volumes)
        }
        _ => panic!("unknown cloud {name}: random, halton, clustered, lattice or jittered"),
    };
    let h = if D == 1 {
        let x: Vec<f64> = p.iter().map(|q| q[0]).collect();
        smoothing_lengths_1d(&x, factor).expect("distinct points")
    } else {
        smoothing_lengths_knn(&p, factor).expect("distinct points")
    };
    Cloud::new(p, v, h).expect("valid cloud")
}

/// The best-of-`reps` times of one cloud's support search, operator build (wall and CPU),
/// peak memory of the build and apply, with the operators of the last repetition.
struct Timed<const D: usize> {
    search: f64,
    build: f64,
    build_cpu: f64,
    apply: f64,
    peak: Option<u64>,
    ops: Operators<D>,
}

fn timed_builds<const D: usize>(
    cloud: &Cloud<D>,
    kernel: &dyn Kernel,
    reqs: &[Derivative],
    f: &[f64],
    order: usize,
    args: &Args,
) -> Result<Timed<D>, MsphError> {
    let (mut search, mut build, mut build_cpu, mut apply) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut peak = None;
    let mut last = None;
    for _ in 0..args.reps {
        let t0 = Instant::now();
        let sup =
            Support::new(cloud, kernel.support(), &SupportOptions::default()).expect("support");
        search = search.min(t0.elapsed().as_secs_f64());
        drop(sup);

        let before = status_kib("VmRSS:");
        reset_peak();
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        // The adaptive step in 1D too (the default there is off): the end particles of a random
        // line may hold two points for three unknowns.
        let mut b = OperatorBuilder::new(cloud, kernel)
            .order(order)
            .requests(reqs.iter().copied())
            .adaptive(Some(Adaptive::default()))
            .moment_system(args.system(D));
        match args.stability.as_str() {
            "default" => {}
            "report" => b = b.stability(msph::operators::Stability::Report),
            "positive" => b = b.stability(msph::operators::Stability::Positive),
            other => panic!("--stability: default, report or positive, not {other}"),
        }
        if let Some(q) = args.quality_limit {
            b = b.quality_limit(q);
        }
        let ops = b.build()?;
        build = build.min(t0.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
            build_cpu = build_cpu.min(b - a);
        }
        let after = status_kib("VmHWM:");
        if let (Some(b), Some(a)) = (before, after) {
            peak = Some(a.saturating_sub(b) * 1024);
        }
        let mut out = vec![0.0; cloud.len()];
        let t0 = Instant::now();
        for &d in reqs {
            ops.apply_into(d, f, &mut out).expect("requested");
        }
        apply = apply.min(t0.elapsed().as_secs_f64());
        last = Some(ops);
    }
    Ok(Timed {
        search,
        build,
        build_cpu,
        apply,
        peak,
        ops: last.expect("at least one repetition"),
    })
}

/// The gradient's and the Laplacian's errors against the exact field: RMS and max, the
/// Laplacian's also in the interior (at least one support radius from the walls) and in the
/// boundary layer, and where its maximum sits (distance to the wall over h).
struct Errors {
    gradient_rms: f64,
    gradient_max: f64,
    laplacian_rms: f64,
    laplacian_max: f64,
    interior_rms: f64,
    boundary_rms: f64,
    boundary_max: f64,
    argmax_wall_h: f64,
}

fn errors<const D: usize>(
    cloud: &Cloud<D>,
    ops: &Operators<D>,
    exact: &[(f64, [f64; 3], f64)],
    f: &[f64],
    kernel: &dyn Kernel,
    worst: usize,
) -> Errors {
    let n = cloud.len();
    let mut g = (0.0, 0.0f64);
    for a in 0..D {
        let est = ops.matrix(Derivative::D(a)).expect("built").mul_vec(f);
        for (e, x) in est.iter().zip(exact) {
            let d = (e - x.1[a]).abs();
            g = (g.0 + d * d, g.1.max(d));
        }
    }
    let lap = ops.matrix(Derivative::Laplacian).expect("built").mul_vec(f);
    if worst > 0 {
        print_worst(cloud, ops, exact, &lap, worst);
    }
    let (mut l, mut li, mut lb) = ((0.0, 0.0f64), (0.0, 0usize), (0.0, 0usize));
    let (mut lb_max, mut argmax_wall) = (0.0f64, f64::NAN);
    for (i, (e, x)) in lap.iter().zip(exact).enumerate() {
        let d = (e - x.2).abs();
        let p = &cloud.positions()[i];
        let wall = p
            .iter()
            .map(|&v| v.min(1.0 - v))
            .fold(f64::INFINITY, f64::min);
        if d > l.1 {
            argmax_wall = wall / ops.reports()[i].h;
        }
        l = (l.0 + d * d, l.1.max(d));
        if wall >= kernel.support() * ops.reports()[i].h {
            li = (li.0 + d * d, li.1 + 1);
        } else {
            lb = (lb.0 + d * d, lb.1 + 1);
            lb_max = lb_max.max(d);
        }
    }
    Errors {
        gradient_rms: (g.0 / (D * n) as f64).sqrt(),
        gradient_max: g.1,
        laplacian_rms: (l.0 / n as f64).sqrt(),
        laplacian_max: l.1,
        interior_rms: (li.0 / li.1.max(1) as f64).sqrt(),
        boundary_rms: (lb.0 / lb.1.max(1) as f64).sqrt(),
        boundary_max: lb_max,
        argmax_wall_h: argmax_wall,
    }
}

/// The `count` particles of largest Laplacian error, one JSON object each: the error, the
/// distance to the wall over h, and the stencil's report.
fn print_worst<const D: usize>(
    cloud: &Cloud<D>,
    ops: &Operators<D>,
    exact: &[(f64, [f64; 3], f64)],
    lap: &[f64],
    count: usize,
) {
    let mut idx: Vec<usize> = (0..lap.len()).collect();
    let err = |i: usize| (lap[i] - exact[i].2).abs();
    idx.sort_by(|&a, &b| err(b).total_cmp(&err(a)));
    for &i in idx.iter().take(count) {
        let r = &ops.reports()[i];
        let wall = cloud.positions()[i]
            .iter()
            .map(|&v| v.min(1.0 - v))
            .fold(f64::INFINITY, f64::min);
        let o = serde_json::json!({
            "worst": i,
            "error": err(i),
            "wall_h": wall / r.h,
            "neighbours": r.neighbours,
            "quality": r.quality,
            "condition": r.condition,
            "growth": r.growth,
            "first_moment": r.first_moment,
            "third_moment": r.third_moment,
            "positive": r.positive,
            "gershgorin": r.gershgorin,
            "least_squares": r.least_squares,
        });
        println!("{o}");
    }
}

fn run<const D: usize>(
    name: &str,
    n: usize,
    factor: f64,
    kernel: &dyn Kernel,
    args: &Args,
    rows: &mut Vec<Row>,
) {
    let cloud = make_cloud::<D>(name, n, factor);
    let n = cloud.len();
    let exact: Vec<(f64, [f64; 3], f64)> = cloud.positions().iter().map(field).collect();
    let f: Vec<f64> = exact.iter().map(|e| e.0).collect();
    let reqs: Vec<Derivative> = (0..D)
        .map(Derivative::D)
        .chain([Derivative::Laplacian])
        .collect();
    for (&t, &order) in args
        .threads
        .iter()
        .flat_map(|t| args.orders.iter().map(move |o| (t, o)))
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let tm = match timed_builds(&cloud, kernel, &reqs, &f, order, args) {
                Ok(tm) => tm,
                Err(e) => {
                    eprintln!("{D}D {name} n = {n} order {order}: the build failed: {e}");
                    return;
                }
            };
            let e = errors(&cloud, &tm.ops, &exact, &f, kernel, args.worst);
            let s = tm.ops.summary();
            let nnz = tm.ops.pattern().nnz();
            rows.push(Row {
                dim: D,
                order,
                cloud: name.to_string(),
                n,
                threads: t,
                neighbours: nnz as f64 / n as f64,
                enlarged: s.enlarged,
                least_squares: s.least_squares,
                fallbacks: s.fell_back,
                poor: s.poor,
                search: tm.search,
                build: tm.build,
                build_cpu: tm.build_cpu,
                apply: tm.apply,
                weight_bytes: nnz * 8 * reqs.len(),
                peak_bytes: tm.peak,
                gradient_rms: e.gradient_rms,
                gradient_max: e.gradient_max,
                laplacian_rms: e.laplacian_rms,
                laplacian_max: e.laplacian_max,
                laplacian_interior_rms: e.interior_rms,
                laplacian_boundary_rms: e.boundary_rms,
                laplacian_boundary_max: e.boundary_max,
                laplacian_argmax_wall_h: e.argmax_wall_h,
            });
            if args.json {
                println!(
                    "{}",
                    serde_json::to_string(rows.last().expect("pushed")).expect("json")
                );
            }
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
        for cloud in &args.clouds {
            for &n in &sizes {
                match d {
                    1 => run::<1>(cloud, n, factor, &*kernel, &args, &mut rows),
                    2 => run::<2>(cloud, n, factor, &*kernel, &args, &mut rows),
                    3 => run::<3>(cloud, n, factor, &*kernel, &args, &mut rows),
                    _ => panic!("dimension {d} is not 1, 2 or 3"),
                }
            }
        }
    }
    if args.json {
        return;
    }
    println!(
        "kernel {}, orders {:?}, outputs: gradient (D components) + Laplacian; h factors {:?}; default support; moment system {}",
        args.kernel, args.orders, args.factors, args.system
    );
    println!();
    println!("| D | order | cloud | particles | threads | neighbours/particle | enlarged | least squares | fallbacks | search s | build s | build CPU s | build ns/particle | apply s | peak MB | gradient RMS / max | Laplacian RMS / max | max/RMS | Laplacian interior / boundary RMS |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {} | {:.1} | {} | {} | {} | {:.3} | {:.3} | {:.2} | {:.0} | {:.4} | {} | {:.2e} / {:.2e} | {:.2e} / {:.2e} | {:.1} | {:.2e} / {:.2e} |",
            r.dim,
            r.order,
            r.cloud,
            r.n,
            r.threads,
            r.neighbours,
            r.enlarged,
            r.least_squares,
            r.fallbacks,
            r.search,
            r.build,
            r.build_cpu,
            r.build * 1e9 / r.n as f64,
            r.apply,
            r.peak_bytes
                .map_or("n/a".to_string(), |b| format!("{:.0}", b as f64 / 1e6)),
            r.gradient_rms,
            r.gradient_max,
            r.laplacian_rms,
            r.laplacian_max,
            r.laplacian_max / r.laplacian_rms,
            r.laplacian_interior_rms,
            r.laplacian_boundary_rms,
        );
    }
}
