//! The operators' weights stored in `f32` against `f64`: weight memory, mat-vec time and the
//! gradient's and Laplacian's errors each gives, on the random validation clouds of the cloud
//! table (`operator_throughput --clouds random`: the unit box, volumes `1/n`, `h` by the
//! k-nearest rule with factors 1.3 in 2D and 1.0 in 3D, the builder's defaults). Prints two
//! markdown tables, or with `--json` one JSON object per cloud.
//!
//! ```text
//! cargo run --release --example weights_precision -- --sizes 1e5,1e6 --dims 2,3
//! cargo run --release --example weights_precision -- --sizes 1e5 --dims 3 --json
//! ```
//!
//! The weights are solved in `f64` and rounded once to `f32` (`Operators::to_scalar`). Three
//! mat-vecs of the Laplacian are timed on one thread, the fastest and the median of `--reps`
//! rounds (the variants interleaved in each round, so that the load of other work on a shared
//! machine falls on all of them alike):
//! `f64` weights on `f64` vectors; `f32` weights on `f64` vectors, the sum in `f64`
//! (`CsrMatrix::mul_vec_into`); `f32` weights on `f32` vectors, the sum in `f32`
//! (`CsrMatrix::mul_vec_into_scalar`). `apply` is `Operators::apply_into` of every output
//! (the gradient and the Laplacian, `f64` vectors) on the build's rayon pool. Each time is of
//! one product: the fastest and the median wall time, and the mean CPU time (of the thread
//! for the serial products, of all threads for `apply`), which leaves out the time spent
//! waiting for a core on a loaded machine. Memory: the weights of all outputs
//! (`Operators::weight_bytes`) and the pattern they share (8-byte column indices and row
//! pointers), which the storage scalar does not change.
//!
//! Errors against the exact derivatives of `f = sin 2x cos 3y exp(z / 2)` (RMS over all
//! particles, and max), for each of the three products. The rounding floor of a row is
//! `eps_f32 sum_j |w_ij f_j|` (`eps_f32 = 2^-23`): the rounded weights move the row's product by
//! at most half of it, whatever the order of the operator, so no truncation error below it can
//! be seen; `shift` is the measured `|W32 f - W64 f|` (`f64` sums). `const` is the largest
//! `|sum_j w_ij|` of the Laplacian, the product on a constant field (zero in exact arithmetic).

mod common;
use clap::Parser;
use common::field;
use msph::prelude::*;
use msph::sparse::Scalar;
use msph::validation::Scatter;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "f32 against f64 operator weights: memory, mat-vec time, error")]
struct Args {
    /// Particle counts, comma-separated (1e5 notation allowed).
    #[arg(long, default_value = "1e5,1e6", value_delimiter = ',')]
    sizes: Vec<String>,
    /// Dimensions, comma-separated (2, 3).
    #[arg(long, default_value = "2,3", value_delimiter = ',')]
    dims: Vec<usize>,
    /// The Taylor order of the build.
    #[arg(long, default_value_t = 2)]
    order: usize,
    /// Runs of each timed product (the fastest and the median are reported).
    #[arg(long, default_value_t = 11)]
    reps: usize,
    /// Threads of the build and of `apply`.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// One JSON object per cloud instead of the tables.
    #[arg(long)]
    json: bool,
}

/// A timed product's fastest and median wall time and mean CPU time (s): on a shared machine
/// the fastest run is the one least disturbed by other work, and the CPU time leaves out the
/// waits for a core.
#[derive(serde::Serialize, Clone, Copy)]
struct Timing {
    min: f64,
    median: f64,
    cpu: f64,
}

/// The error norms of one product: the Laplacian's RMS and max, the gradient's RMS.
#[derive(serde::Serialize, Clone, Copy)]
struct Errors {
    laplacian_rms: f64,
    laplacian_max: f64,
    gradient_rms: f64,
}

#[derive(serde::Serialize)]
struct Row {
    dim: usize,
    particles: usize,
    order: usize,
    /// Stored entries per output (one pattern shared by all outputs).
    nnz: usize,
    outputs: usize,
    weight_bytes_f64: usize,
    weight_bytes_f32: usize,
    pattern_bytes: usize,
    build_s: f64,
    /// Serial Laplacian mat-vecs.
    matvec_f64: Timing,
    matvec_f32_weights_f64_sum: Timing,
    matvec_f32: Timing,
    /// `Operators::apply_into` of all outputs on the build's pool.
    apply_f64: Timing,
    apply_f32: Timing,
    error_f64: Errors,
    error_f32_weights_f64_sum: Errors,
    error_f32: Errors,
    /// `eps_f32 sum_j |w_ij f_j|` over the rows: RMS and max, Laplacian and gradient.
    laplacian_floor_rms: f64,
    laplacian_floor_max: f64,
    gradient_floor_rms: f64,
    /// `|W32 f - W64 f|` (f64 sums): RMS, max, and the max of its ratio to the row's floor.
    laplacian_shift_rms: f64,
    laplacian_shift_max: f64,
    laplacian_shift_over_floor_max: f64,
    gradient_shift_rms: f64,
    /// max_i |sum_j w_ij| of the Laplacian (its product on a constant field).
    laplacian_const_f64: f64,
    laplacian_const_f32: f64,
}

/// The cloud table's random cloud: the same seed, volumes and smoothing lengths.
fn random_cloud<const D: usize>(n: usize) -> Cloud<D> {
    let seed = 0x5EED ^ (n as u64) ^ ((D as u64) << 40);
    let p = Scatter::Random { seed }.points::<D>(n);
    let factor = if D == 2 { 1.3 } else { 1.0 };
    let h = smoothing_lengths_knn(&p, factor).expect("distinct points");
    Cloud::new(p, vec![1.0 / n as f64; n], h).expect("valid cloud")
}

/// CPU time (user + system, clock ticks of 10 ms) of the calling thread (`/proc/thread-self`)
/// or of the whole process (`/proc/self`, all threads), in seconds.
fn cpu_seconds(thread: bool) -> f64 {
    let path = if thread {
        "/proc/thread-self/stat"
    } else {
        "/proc/self/stat"
    };
    let parse = || -> Option<f64> {
        let s = std::fs::read_to_string(path).ok()?;
        // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
        let f: Vec<&str> = s[s.rfind(')')? + 2..].split_whitespace().collect();
        Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
    };
    parse().unwrap_or(f64::NAN)
}

/// Each job's time per product over `reps` rounds, the jobs interleaved within a round (so
/// that a change of the machine's load falls on all of them): the fastest and the median wall
/// time, and the mean CPU time (of this thread for serial jobs, of the process for jobs on a
/// pool: time spent waiting for a core is not counted). A round runs each job `m` times in a
/// row, `m` chosen so that a run of the first job takes at least 0.2 s (the ticks' resolution).
fn interleaved_times(reps: usize, thread: bool, jobs: &mut [&mut dyn FnMut()]) -> Vec<Timing> {
    let t0 = Instant::now();
    jobs[0]();
    let m = (0.2 / t0.elapsed().as_secs_f64()).ceil().clamp(1.0, 100.0) as usize;
    let mut wall = vec![Vec::with_capacity(reps); jobs.len()];
    let mut cpu = vec![0.0; jobs.len()];
    for _ in 0..reps.max(1) {
        for ((job, w), c) in jobs.iter_mut().zip(&mut wall).zip(&mut cpu) {
            let (t0, c0) = (Instant::now(), cpu_seconds(thread));
            for _ in 0..m {
                job();
            }
            w.push(t0.elapsed().as_secs_f64() / m as f64);
            *c += cpu_seconds(thread) - c0;
        }
    }
    let runs = (reps.max(1) * m) as f64;
    wall.into_iter()
        .zip(cpu)
        .map(|(mut v, c)| {
            v.sort_by(f64::total_cmp);
            Timing {
                min: v[0],
                median: v[v.len() / 2],
                cpu: c / runs,
            }
        })
        .collect()
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, k) = v.fold((0.0, 0usize), |(s, k), x| (s + x * x, k + 1));
    (s / k.max(1) as f64).sqrt()
}

/// The errors of the products `est(d)` (one vector per output) against the exact derivatives.
fn errors<const D: usize>(
    exact: &[(f64, [f64; 3], f64)],
    est: impl Fn(Derivative) -> Vec<f64>,
) -> Errors {
    let lap = est(Derivative::Laplacian);
    let dl = lap.iter().zip(exact).map(|(e, x)| (e - x.2).abs());
    let grads: Vec<Vec<f64>> = (0..D).map(|a| est(Derivative::D(a))).collect();
    let dg = (0..D).flat_map(|a| {
        grads[a]
            .iter()
            .zip(exact)
            .map(move |(e, x)| e - x.1[a])
            .collect::<Vec<_>>()
    });
    Errors {
        laplacian_rms: rms(dl.clone()),
        laplacian_max: dl.fold(0.0, f64::max),
        gradient_rms: rms(dg),
    }
}

/// Per row of `a`: the floor `eps_f32 sum_j |a_ij f_j|` and the shift `|(b - a) f|_i`.
fn floor_and_shift(a: &CsrMatrix, b: &CsrMatrix<f32>, f: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (ya, yb) = (a.mul_vec(f), b.mul_vec(f));
    let floor = (0..a.nrows())
        .map(|i| {
            let (c, w) = a.row(i);
            let s: f64 = c.iter().zip(w).map(|(&j, &wj)| (wj * f[j]).abs()).sum();
            f64::from(f32::EPSILON) * s
        })
        .collect();
    let shift = ya.iter().zip(&yb).map(|(p, q)| (p - q).abs()).collect();
    (floor, shift)
}

fn row_sum_max<T: Scalar>(a: &CsrMatrix<T>) -> f64 {
    (0..a.nrows())
        .map(|i| a.row(i).1.iter().map(|w| w.into_f64()).sum::<f64>().abs())
        .fold(0.0, f64::max)
}

fn measure<const D: usize>(n: usize, args: &Args) -> Row {
    let cloud = random_cloud::<D>(n);
    let t0 = Instant::now();
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .order(args.order)
        .gradient()
        .request(Derivative::Laplacian)
        .threads(args.threads)
        .build()
        .expect("build");
    let build_s = t0.elapsed().as_secs_f64();
    let ops32: Operators<D, f32> = ops.to_scalar().expect("weights within f32's range");
    let exact: Vec<_> = cloud.positions().iter().map(field).collect();
    let f: Vec<f64> = exact.iter().map(|e| e.0).collect();
    let f32v: Vec<f32> = f.iter().map(|&v| v as f32).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .expect("pool");
    let outputs: Vec<Derivative> = ops.derivatives().collect();
    let mut out = vec![0.0; n];
    let mut out32 = vec![0.0; n];
    let apply = pool.install(|| {
        interleaved_times(
            args.reps,
            false,
            &mut [
                &mut || {
                    for &d in &outputs {
                        ops.apply_into(d, &f, &mut out).expect("built");
                    }
                },
                &mut || {
                    for &d in &outputs {
                        ops32.apply_into(d, &f, &mut out32).expect("built");
                    }
                },
            ],
        )
    });
    let (nnz, pattern_bytes) = (ops.pattern().nnz(), 8 * (ops.pattern().nnz() + n + 1));
    let (weight_bytes_f64, weight_bytes_f32) = (ops.weight_bytes(), ops32.weight_bytes());
    // The matrices moved out of the operators (no copy of the weights).
    let m64 = ops.into_matrices().expect("no mirror planes");
    let m32 = ops32.into_matrices().expect("no mirror planes");
    let get64 = |d| &m64.iter().find(|(k, _)| *k == d).expect("built").1;
    let get32 = |d| &m32.iter().find(|(k, _)| *k == d).expect("built").1;
    let (l64, l32) = (get64(Derivative::Laplacian), get32(Derivative::Laplacian));
    let (mut y, mut yw, mut y32) = (vec![0.0; n], vec![0.0; n], vec![0.0f32; n]);
    let matvec = interleaved_times(
        args.reps,
        true,
        &mut [
            &mut || l64.mul_vec_into(&f, &mut y),
            &mut || l32.mul_vec_into(&f, &mut yw),
            &mut || l32.mul_vec_into_scalar(&f32v, &mut y32),
        ],
    );

    let error_f64 = errors::<D>(&exact, |d| get64(d).mul_vec(&f));
    let error_f32_weights_f64_sum = errors::<D>(&exact, |d| get32(d).mul_vec(&f));
    let error_f32 = errors::<D>(&exact, |d| {
        let mut z = vec![0.0f32; n];
        get32(d).mul_vec_into_scalar(&f32v, &mut z);
        z.into_iter().map(f64::from).collect()
    });
    let (lf, ls) = floor_and_shift(l64, l32, &f);
    let (mut gf, mut gs) = (Vec::new(), Vec::new());
    for a in 0..D {
        let (fl, sh) = floor_and_shift(get64(Derivative::D(a)), get32(Derivative::D(a)), &f);
        gf.extend(fl);
        gs.extend(sh);
    }
    Row {
        dim: D,
        particles: n,
        order: args.order,
        nnz,
        outputs: outputs.len(),
        weight_bytes_f64,
        weight_bytes_f32,
        pattern_bytes,
        build_s,
        matvec_f64: matvec[0],
        matvec_f32_weights_f64_sum: matvec[1],
        matvec_f32: matvec[2],
        apply_f64: apply[0],
        apply_f32: apply[1],
        error_f64,
        error_f32_weights_f64_sum,
        error_f32,
        laplacian_floor_rms: rms(lf.iter().copied()),
        laplacian_floor_max: lf.iter().copied().fold(0.0, f64::max),
        gradient_floor_rms: rms(gf.iter().copied()),
        laplacian_shift_rms: rms(ls.iter().copied()),
        laplacian_shift_max: ls.iter().copied().fold(0.0, f64::max),
        laplacian_shift_over_floor_max: ls
            .iter()
            .zip(&lf)
            .map(|(s, fl)| if *fl > 0.0 { s / fl } else { 0.0 })
            .fold(0.0, f64::max),
        gradient_shift_rms: rms(gs.iter().copied()),
        laplacian_const_f64: row_sum_max(l64),
        laplacian_const_f32: row_sum_max(l32),
    }
}

fn print_tables(rows: &[Row]) {
    println!("Times of one product in ms: fastest / median wall time, and mean CPU time.");
    println!();
    println!("| D | n | nnz/output | weights f64 MB | weights f32 MB | pattern MB | mat-vec f64 | f32 w, f64 sum | f32 | apply f64 | apply f32 |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mb = |b: usize| b as f64 / 1e6;
    let ms = |t: Timing| {
        format!(
            "{:.1} / {:.1}, {:.1}",
            1e3 * t.min,
            1e3 * t.median,
            1e3 * t.cpu
        )
    };
    for r in rows {
        println!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {} | {} | {} | {} | {} |",
            r.dim,
            r.particles,
            r.nnz,
            mb(r.weight_bytes_f64),
            mb(r.weight_bytes_f32),
            mb(r.pattern_bytes),
            ms(r.matvec_f64),
            ms(r.matvec_f32_weights_f64_sum),
            ms(r.matvec_f32),
            ms(r.apply_f64),
            ms(r.apply_f32),
        );
    }
    println!();
    println!("| D | n | Laplacian RMS f64 | f32 w, f64 sum | f32 | Laplacian max f64 | f32 w, f64 sum | f32 | floor RMS | floor max | shift RMS | shift max | shift/floor max | const f64 | const f32 | gradient RMS f64 | f32 w, f64 sum | f32 | gradient floor RMS | gradient shift RMS |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let (a, b, c) = (r.error_f64, r.error_f32_weights_f64_sum, r.error_f32);
        println!(
            "| {} | {} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.3} | {:.1e} | {:.1e} | {:.4e} | {:.4e} | {:.4e} | {:.2e} | {:.2e} |",
            r.dim,
            r.particles,
            a.laplacian_rms,
            b.laplacian_rms,
            c.laplacian_rms,
            a.laplacian_max,
            b.laplacian_max,
            c.laplacian_max,
            r.laplacian_floor_rms,
            r.laplacian_floor_max,
            r.laplacian_shift_rms,
            r.laplacian_shift_max,
            r.laplacian_shift_over_floor_max,
            r.laplacian_const_f64,
            r.laplacian_const_f32,
            a.gradient_rms,
            b.gradient_rms,
            c.gradient_rms,
            r.gradient_floor_rms,
            r.gradient_shift_rms,
        );
    }
}

fn parse_size(s: &str) -> usize {
    s.parse::<f64>()
        .unwrap_or_else(|_| panic!("--sizes: {s} is not a number"))
        .round() as usize
}

fn main() {
    let args = Args::parse();
    let mut rows = Vec::new();
    for &dim in &args.dims {
        for s in &args.sizes {
            let n = parse_size(s);
            let row = match dim {
                2 => measure::<2>(n, &args),
                3 => measure::<3>(n, &args),
                d => panic!("--dims: 2 or 3, not {d}"),
            };
            if args.json {
                println!("{}", serde_json::to_string(&row).expect("serialisable"));
            }
            rows.push(row);
        }
    }
    if !args.json {
        print_tables(&rows);
    }
}
