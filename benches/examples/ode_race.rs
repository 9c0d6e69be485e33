//! The work-precision race: msph's BDF and Radau IIA against diffsol's BDF (and ESDIRK34) on
//! the stiff test set (ROBER, VDPOL, HIRES), the 1D Brusselator (banded), a 2D Brusselator on a
//! scattered cloud and the heat equation on a jittered cube, both crates with the same analytic
//! Jacobians on the same patterns, single-threaded (diffsol's faer context is sequential; msph
//! runs in a one-thread pool unless `--threads` says otherwise).
//!
//! Per problem, solver and `rtol` (`1e-4, 1e-6, 1e-8`): the median wall of `--reps` runs (fewer
//! once a case has taken `--budget` seconds), steps, factorisations, Newton iterations and the
//! mescd against the reference (the test set's, or a Radau IIA run at `--ref-rtol` of the same
//! semi-discrete system). Then the wall ratio msph / diffsol BDF at equal accuracy, read off
//! the work-precision curves by linear interpolation of log(wall) in mescd over the range both
//! curves cover, per problem for the faster of msph's methods and both, and their geometric
//! mean. A markdown table (default), `--json`, and a PNG (`--png`, wall against mescd).
//!
//! `cargo run --release -p msph-bench --example ode_race -- --png docs/figures/ode_race.png`

use clap::Parser;
use msph_bench::race::{run, Run, Solver};
use msph_bench::race_problems::{bruss1d_case, bruss2d_case, heat3d_case, test_set_cases, Case};
use plotters::prelude::*;
use serde_json::{json, Value as Json};

#[derive(Parser)]
#[command(about = "Work-precision race: msph BDF / Radau against diffsol BDF / ESDIRK34")]
struct Args {
    /// Problems: rober, vdpol, hires, bruss1d, bruss2d, heat3d.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "rober,vdpol,hires,bruss1d,bruss2d,heat3d"
    )]
    problems: Vec<String>,
    /// Solvers: msph-bdf, msph-radau, diffsol-bdf, diffsol-esdirk34.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "msph-bdf,msph-radau,diffsol-bdf,diffsol-esdirk34"
    )]
    solvers: Vec<String>,
    /// Relative tolerances.
    #[arg(long, value_delimiter = ',', default_values_t = vec![1e-4, 1e-6, 1e-8])]
    rtols: Vec<f64>,
    /// Runs per case (the wall is their median).
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// Stop repeating a case once its runs took this many seconds.
    #[arg(long, default_value_t = 6.0)]
    budget: f64,
    /// Interior points of the 1D Brusselator (2n unknowns).
    #[arg(long, default_value_t = 500)]
    n1d: usize,
    /// Interior particles of the 2D Brusselator (2m unknowns).
    #[arg(long, default_value_t = 5000)]
    m2d: usize,
    /// Particles per axis of the 3D heat cube (at most 30 with the sparse LU).
    #[arg(long, default_value_t = 20)]
    k3d: usize,
    /// rtol (= atol) of the Radau IIA reference of the PDE problems.
    #[arg(long, default_value_t = 1e-12)]
    ref_rtol: f64,
    /// Threads of msph's pool (diffsol's faer context is sequential).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// The time the curves and ratios use: `cpu` (the process's CPU seconds, robust when other
    /// processes share the cores) or `wall`.
    #[arg(long, default_value = "cpu")]
    time: String,
    /// Print one JSON object instead of the markdown tables.
    #[arg(long)]
    json: bool,
    /// Write the work-precision figure here.
    #[arg(long)]
    png: Option<std::path::PathBuf>,
}

/// One row: a problem, solver and tolerance.
struct Row {
    problem: String,
    solver: Solver,
    rtol: f64,
    runs: usize,
    result: Result<(Run, f64), String>,
}

fn cases(args: &Args) -> Result<Vec<Case>, Box<dyn std::error::Error>> {
    let mut out = Vec::new();
    let ts = test_set_cases();
    for p in &args.problems {
        match p.as_str() {
            "rober" | "vdpol" | "hires" => {
                let c = ts
                    .iter()
                    .position(|c| c.name.eq_ignore_ascii_case(p))
                    .expect("in the set");
                out.push(test_set_cases().swap_remove(c));
            }
            "bruss1d" => out.push(bruss1d_case(args.n1d)),
            "bruss2d" => out.push(bruss2d_case(args.m2d)?),
            "heat3d" => out.push(heat3d_case(args.k3d)?),
            other => return Err(format!("unknown problem {other}").into()),
        }
    }
    Ok(out)
}

/// The reference at the end time: the test set's, or msph Radau at `ref_rtol`.
fn reference(case: &Case, ref_rtol: f64) -> Result<Vec<f64>, String> {
    if let Some(p) = case.stiff {
        return Ok(p.reference());
    }
    // atol = rtol for the PDE cases.
    run(case, Solver::MsphRadau, ref_rtol).map(|r| r.y)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let k = v.len();
    if k % 2 == 1 {
        v[k / 2]
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2])
    }
}

fn measure(case: &Case, solver: Solver, rtol: f64, refy: &[f64], args: &Args) -> Row {
    let mut walls = Vec::new();
    let mut cpus = Vec::new();
    let mut last = None;
    let mut spent = 0.0;
    // `reps` runs, up to five times as many for cases of a few milliseconds (their median is
    // then less at the mercy of the machine's other load).
    for k in 0..5 * args.reps.max(1) {
        if k >= args.reps.max(1) && spent > 0.2 {
            break;
        }
        match run(case, solver, rtol) {
            Ok(r) => {
                spent += r.wall;
                walls.push(r.wall);
                cpus.push(r.cpu);
                last = Some(r);
            }
            Err(e) => {
                return Row {
                    problem: case.name.clone(),
                    solver,
                    rtol,
                    runs: 0,
                    result: Err(e),
                };
            }
        }
        if spent > args.budget {
            break;
        }
    }
    let mut r = last.expect("at least one run");
    let runs = walls.len();
    r.wall = median(walls);
    r.cpu = median(cpus);

    let m = case.mescd(&r.y, refy, rtol);
    Row {
        problem: case.name.clone(),
        solver,
        rtol,
        runs,
        result: Ok((r, m)),
    }
}

/// Whether the curves use CPU seconds (`--time cpu`) rather than wall seconds.
static USE_CPU: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// The time of a run the curves use.
fn metric(r: &Run) -> f64 {
    if *USE_CPU.get().unwrap_or(&true) {
        r.cpu
    } else {
        r.wall
    }
}

/// `log10(wall)` at mescd `m` on the curve `pts` (mescd, wall) sorted by mescd, by linear
/// interpolation; `None` outside the curve.
fn log_wall_at(pts: &[(f64, f64)], m: f64) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        let ((m0, w0), (m1, w1)) = (w[0], w[1]);
        (m >= m0 && m <= m1 && m1 > m0).then(|| {
            let s = (m - m0) / (m1 - m0);
            (1.0 - s) * w0.log10() + s * w1.log10()
        })
    })
}

/// The curve of `solver` on `problem`: (mescd, wall) sorted by mescd, monotone in mescd.
fn curve(rows: &[Row], problem: &str, solver: Solver) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.problem == problem && r.solver == solver)
        .filter_map(|r| r.result.as_ref().ok().map(|(run, m)| (*m, metric(run))))
        .filter(|p| p.0.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    pts
}

/// The geometric mean over the common mescd range of wall(a) / wall(b), sampled at the
/// curves' own points inside it (and the range's ends); `None` without overlap.
fn ratio_at_equal_accuracy(a: &[(f64, f64)], b: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let (lo, hi) = (a.first()?.0.max(b.first()?.0), a.last()?.0.min(b.last()?.0));
    if lo > hi {
        return None;
    }
    let mut ms: Vec<f64> = a
        .iter()
        .chain(b)
        .map(|p| p.0)
        .filter(|&m| m >= lo && m <= hi)
        .collect();
    ms.push(lo);
    ms.push(hi);
    let logs: Vec<f64> = ms
        .iter()
        .filter_map(|&m| {
            Some(
                log_wall_at(a, m).or_else(|| (a.len() == 1).then(|| a[0].1.log10()))?
                    - log_wall_at(b, m).or_else(|| (b.len() == 1).then(|| b[0].1.log10()))?,
            )
        })
        .collect();
    if logs.is_empty() {
        return None;
    }
    Some((
        10f64.powf(logs.iter().sum::<f64>() / logs.len() as f64),
        lo,
        hi,
    ))
}

fn row_json(r: &Row) -> Json {
    let mut j =
        json!({"problem": r.problem, "solver": r.solver.name(), "rtol": r.rtol, "runs": r.runs});
    match &r.result {
        Ok((run, m)) => {
            j["wall_seconds"] = json!(run.wall);
            j["cpu_seconds"] = json!(run.cpu);
            j["mescd"] = json!(m);
            j["steps"] = json!(run.steps);
            j["rejected_steps"] = json!(run.rejected);
            j["factorizations"] = json!(run.factorizations);
            j["newton_iters"] = json!(run.newton_iters);
            j["rhs_calls"] = json!(run.rhs_calls);
            j["jac_evals"] = json!(run.jac_evals);
            j["rhs_seconds"] = json!(run.rhs_s);
            j["jacobian_seconds"] = json!(run.jac_s);
            if let Some((f, s)) = run.factor_solve_s {
                j["factor_seconds"] = json!(f);
                j["solve_seconds"] = json!(s);
            }
        }
        Err(e) => j["failure"] = json!(e),
    }
    j
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    match args.time.as_str() {
        "cpu" | "wall" => USE_CPU.set(args.time == "cpu").expect("set once"),
        other => return Err(format!("--time {other}: cpu or wall").into()),
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build_global()?;
    let solvers: Vec<Solver> = args
        .solvers
        .iter()
        .map(|s| Solver::by_name(s).ok_or_else(|| format!("unknown solver {s}")))
        .collect::<Result<_, _>>()?;
    let cases = cases(&args)?;
    let mut rows = Vec::new();
    let mut problems = Vec::new();
    for case in &cases {
        let t = std::time::Instant::now();
        let refy = reference(case, args.ref_rtol)?;
        eprintln!(
            "{}: {} unknowns, reference in {:.2} s",
            case.name,
            case.n,
            t.elapsed().as_secs_f64()
        );
        problems.push(json!({"problem": case.name, "unknowns": case.n, "t_end": case.t_end,
            "reference": if case.stiff.is_some() { "test set" } else { "msph Radau IIA" },
            "reference_rtol": if case.stiff.is_some() { Json::Null } else { json!(args.ref_rtol) }}));
        for &solver in &solvers {
            for &rtol in &args.rtols {
                let row = measure(case, solver, rtol, &refy, &args);
                match &row.result {
                    Ok((r, m)) => eprintln!(
                        "  {:<17} {rtol:.0e}: wall {:.4} s, CPU {:.4} s, mescd {m:.2}, {} steps",
                        solver.name(),
                        r.wall,
                        r.cpu,
                        r.steps
                    ),
                    Err(e) => eprintln!("  {:<17} {rtol:.0e}: failed: {e}", solver.name()),
                }
                rows.push(row);
            }
        }
    }
    let summary = compare(&cases, &rows);
    if let Some(p) = &args.png {
        plot(p, &cases, &rows, &solvers)?;
    }
    if args.json {
        let out = json!({"threads": args.threads, "reps": args.reps, "problems": problems,
            "rows": rows.iter().map(row_json).collect::<Vec<_>>(), "equal_accuracy": summary});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_tables(&rows, &summary);
    }
    Ok(())
}

/// Per problem: msph BDF and Radau over diffsol BDF at equal accuracy, the faster of the two,
/// and the geometric mean of the faster over the problems.
fn compare(cases: &[Case], rows: &[Row]) -> Json {
    let mut per = Vec::new();
    let mut logs = Vec::new();
    for c in cases {
        let d = curve(rows, &c.name, Solver::DiffsolBdf);
        let rb = ratio_at_equal_accuracy(&curve(rows, &c.name, Solver::MsphBdf), &d);
        let rr = ratio_at_equal_accuracy(&curve(rows, &c.name, Solver::MsphRadau), &d);
        let best = [rb, rr]
            .into_iter()
            .flatten()
            .map(|r| r.0)
            .fold(f64::INFINITY, f64::min);
        if best.is_finite() {
            logs.push(best.ln());
        }
        let f = |r: Option<(f64, f64, f64)>| {
            r.map_or(
                Json::Null,
                |(q, lo, hi)| json!({"ratio": q, "mescd_from": lo, "mescd_to": hi}),
            )
        };
        per.push(
            json!({"problem": c.name, "msph_bdf": f(rb), "msph_radau": f(rr),
            "best": if best.is_finite() { json!(best) } else { Json::Null }}),
        );
    }
    let gm = (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp());
    json!({"per_problem": per, "geometric_mean_best": gm})
}

fn print_tables(rows: &[Row], summary: &Json) {
    println!("| problem | solver | rtol | wall (s) | CPU (s) | runs | mescd | steps | rejected | factorisations | Newton | rhs | Jacobians |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        match &r.result {
            Ok((run, m)) => println!(
                "| {} | {} | {:.0e} | {:.4} | {:.4} | {} | {:.2} | {} | {} | {} | {} | {} | {} |",
                r.problem,
                r.solver.name(),
                r.rtol,
                run.wall,
                run.cpu,
                r.runs,
                m,
                run.steps,
                run.rejected,
                run.factorizations,
                run.newton_iters,
                run.rhs_calls,
                run.jac_evals
            ),
            Err(e) => println!(
                "| {} | {} | {:.0e} | failed: {} ||||||||||",
                r.problem,
                r.solver.name(),
                r.rtol,
                e
            ),
        }
    }
    println!();
    println!("| problem | msph BDF / diffsol BDF | msph Radau / diffsol BDF | faster msph / diffsol BDF |");
    println!("|---|---|---|---|");
    let cell = |v: &Json| {
        if v.is_null() {
            "no common mescd range".to_string()
        } else {
            format!(
                "{:.2} (mescd {:.1}-{:.1})",
                v["ratio"].as_f64().unwrap_or(f64::NAN),
                v["mescd_from"].as_f64().unwrap_or(f64::NAN),
                v["mescd_to"].as_f64().unwrap_or(f64::NAN)
            )
        }
    };
    for p in summary["per_problem"].as_array().into_iter().flatten() {
        println!(
            "| {} | {} | {} | {} |",
            p["problem"].as_str().unwrap_or(""),
            cell(&p["msph_bdf"]),
            cell(&p["msph_radau"]),
            p["best"].as_f64().map_or("-".into(), |v| format!("{v:.2}"))
        );
    }
    if let Some(g) = summary["geometric_mean_best"].as_f64() {
        println!("\nGeometric mean of the faster msph method's time over diffsol BDF's at equal accuracy: {g:.2}");
    }
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(0, 90, 181),
    RGBColor(0, 150, 60),
    RGBColor(220, 50, 32),
    RGBColor(230, 150, 0),
];

fn plot(
    path: &std::path::Path,
    cases: &[Case],
    rows: &[Row],
    solvers: &[Solver],
) -> Result<(), Box<dyn std::error::Error>> {
    figures::register_font()?;
    let cols = 3;
    let nrows = cases.len().div_ceil(cols);
    let root = BitMapBackend::new(path, (1500, 430 * nrows as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((nrows, cols));
    for (case, area) in cases.iter().zip(&areas) {
        let curves: Vec<(Solver, Vec<(f64, f64)>)> = solvers
            .iter()
            .map(|&s| (s, curve(rows, &case.name, s)))
            .collect();
        let all: Vec<(f64, f64)> = curves.iter().flat_map(|c| c.1.clone()).collect();
        if all.is_empty() {
            continue;
        }
        let (mlo, mhi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (wlo, whi) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{} ({} unknowns)", case.name, case.n),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(mlo - 0.3..mhi + 0.3, (wlo * 0.7..whi * 1.4).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("mescd (digits)")
            .y_desc(if *USE_CPU.get().unwrap_or(&true) {
                "CPU time (s)"
            } else {
                "wall (s)"
            })
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 13))
            .draw()?;
        for (k, (s, pts)) in curves.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                .label(s.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    root.present()?;
    Ok(())
}
