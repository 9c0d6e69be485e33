//! The speed/accuracy study of the adiabatic shear band (Batra and Zhang 2004, Sec. 3): a grid
//! of MSPH and finite element (FE) runs of the one model of `shear_band`, each measured
//! by `t_ASB`, the error `eta_0` of Eq. 3.24 against the FE solution on the `p = 5` mesh, the
//! unloading wave speed, the wall time and the integrator's work; the sensitivity of `t_ASB` to
//! the rounding of the printed material parameters; and, with `--sweep-a`, the fit of Eq. 3.28.
//!
//! ```text
//! cargo run --release --example shear_band_study              # the whole grid, markdown
//! cargo run --release --example shear_band_study -- --json    # one JSON object per row
//! cargo run --release --example shear_band_study -- --only fe --sweep-a
//! cargo run --release --example shear_band_study -- --quick   # a small grid for CI
//! ```
//!
//! ## The grid (one factor at a time around the paper's 442-particle run)
//! - FE, Eq. 3.23 meshes `p = 3, 4, 5` at `rtol = atol = 1e-7`, and `p = 5` at `1e-4 ... 1e-9`;
//!   the reference is FE `p = 5` at `rtol = atol = 1e-9`; `p = 3, 4` at `1e-9`; FE with its
//!   nodes at the 442-particle layout and its refinements to 1000 and 2000 (where FE and MSPH
//!   converge together);
//! - MSPH, gaussian kernel, `h = 1.5 Delta`, `rtol = atol = 1e-7`: the layouts of Eq. 3.25
//!   (198, 267, 354, 442 particles) and the 442 layout refined to 1000 and 2000 particles with
//!   its grading kept smooth ([`shear_band::layout::refined`]);
//! - MSPH 442: the kernels exponential and quartic; `h = 1.0` and `2.0 Delta`; `rtol = atol =
//!   1e-4 ... 1e-9`; the three kernels with the exactly skew-adjoint elastic pair
//!   (`ElasticPair::Adjoint`), since the default pair is not stable with the exponential
//!   kernel (`tests/shear_band_spectrum.rs`).
//!
//! Every run goes to `T = 61 us` with the largest BDF order of its method (MSPH 2, FE 3;
//! `--max-order` overrides both: MSPH at order 5 is not robust, the 354-particle run at order 5
//! crawls from the start and crosses an onset threshold spuriously at 10 us) and is
//! sampled at the times of [`shear_band::study::eta_times_us`]; `eta0` is over
//! `0 <= t <= 61 us`, `eta0_60` over `0 <= t <= 60 us` (before the band). The wave speed is the
//! speed of the front's leading edge (`RunSummary::wave_speed`: the arrival of the stress rate
//! `-10 mu` at the particles it reaches by 61 us, from `y = 0.1`). The PNGs
//! `eta0_vs_wall.png` and `eta0_60_vs_wall.png` in `--out` show `eta0` and `eta0_60` against
//! the wall time with the Pareto front; with `--sweep-a`, `t_asb_vs_a.png` shows Fig. 7.
//!
//! `--quick` runs FE `p = 3, 4, 5` and MSPH 198 only (reference FE `p = 5` at `1e-9`), no
//! sensitivities.

use clap::{Parser, ValueEnum};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use shear_band::layout::{paper_layout, refined};
use shear_band::measure::Snapshot;
use shear_band::model::ElasticPair;
use shear_band::run::{run, RunConfig, RunSummary};
use shear_band::study::{eta0, eta_times_us, fit_alpha, Parameter, ETA_FINE_FROM_US, ETA_T_END_US};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Only {
    Fe,
    Msph,
}

#[derive(Parser, Debug)]
#[command(about = "Speed/accuracy study of the adiabatic shear band (MSPH against FE)")]
struct Cli {
    /// Print one JSON object per row instead of markdown tables.
    #[arg(long)]
    json: bool,
    /// Run only the FE or only the MSPH rows (the FE reference is always run).
    #[arg(long, value_enum)]
    only: Option<Only>,
    /// A small grid for CI.
    #[arg(long)]
    quick: bool,
    /// Sweep the thermal softening a (FE p = 5) and fit Eq. 3.28.
    #[arg(long)]
    sweep_a: bool,
    /// Skip the parameter sensitivities of t_ASB.
    #[arg(long)]
    no_sensitivities: bool,
    /// Largest BDF order of every run [default: each method's, MSPH 2 (`RunConfig::paper`),
    /// FE 3 (`RunConfig::fe`)].
    #[arg(long)]
    max_order: Option<usize>,
    /// Output directory (the PNG plot, and `rows.jsonl`, the grid rows as JSON lines).
    #[arg(long, default_value = "out/shear_band_study")]
    out: PathBuf,
    /// Run nothing: draw the plot in `--out` from the `rows.jsonl` files of earlier runs
    /// (e.g. of `--only fe` and `--only msph`).
    #[arg(long, num_args = 1..)]
    plot_from: Vec<PathBuf>,
}

/// One row of the grid.
#[derive(Serialize, Deserialize, Debug, Clone)]
struct Row {
    kind: String,
    method: String,
    particles: Option<usize>,
    p: Option<f64>,
    kernel: Option<String>,
    h_factor: Option<f64>,
    /// The MSPH elastic pair (`ElasticPair` in lower case; `None` for FE).
    elastic_pair: Option<String>,
    rtol: f64,
    t_asb_us: Option<f64>,
    eta0: Option<f64>,
    eta0_t_us: Option<f64>,
    eta0_y: Option<f64>,
    eta0_60: Option<f64>,
    wall_s: f64,
    wave_speed: Option<f64>,
    steps: usize,
    rhs_calls: usize,
    failure: Option<String>,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

/// What a grid entry runs.
enum Spec {
    Fe {
        p: f64,
        rtol: f64,
    },
    /// The finite elements with their nodes at an MSPH layout.
    FeOn {
        layout: Layout,
        rtol: f64,
    },
    Msph {
        layout: Layout,
        kernel: &'static str,
        h: f64,
        rtol: f64,
        pair: ElasticPair,
    },
}

#[derive(Clone, Copy)]
enum Layout {
    Paper(usize),
    Refined442(usize),
}

impl Layout {
    fn points(self) -> Vec<f64> {
        let r = match self {
            Self::Paper(n) => paper_layout(n),
            Self::Refined442(n) => paper_layout(442).and_then(|y| refined(&y, n)),
        };
        r.unwrap_or_else(|e| fail(e))
    }
}

fn sampled(mut c: RunConfig, rtol: f64, max_order: Option<usize>) -> RunConfig {
    c.rtol = rtol;
    c.atol = rtol;
    c.t_end_us = ETA_T_END_US;
    c.snapshot_times_us = eta_times_us();
    c.max_order = max_order.unwrap_or(c.max_order);
    c
}

fn config(spec: &Spec, max_order: Option<usize>) -> RunConfig {
    match *spec {
        Spec::Fe { p, rtol } => sampled(
            RunConfig::fe(p).unwrap_or_else(|e| fail(e)),
            rtol,
            max_order,
        ),
        Spec::FeOn { layout, rtol } => {
            let mut c = RunConfig::fe(5.0).unwrap_or_else(|e| fail(e));
            c.layout = layout.points();
            sampled(c, rtol, max_order)
        }
        Spec::Msph {
            layout,
            kernel,
            h,
            rtol,
            pair,
        } => {
            let mut c = RunConfig::paper(442).unwrap_or_else(|e| fail(e));
            c.layout = layout.points();
            let d = c.discretisation_mut().expect("RunConfig::paper is MSPH");
            d.elastic_pair = pair;
            d.kernel = kernel.into();
            d.h_factor = h;
            sampled(c, rtol, max_order)
        }
    }
}

fn run_quiet(c: &RunConfig) -> RunSummary {
    run(c, &mut |_| {}).unwrap_or_else(|e| fail(e))
}

fn row(spec: &Spec, c: &RunConfig, s: &RunSummary, reference: &[Snapshot]) -> Row {
    let upto = |t_max: f64| {
        let t_max = t_max.min(s.t_reached_us);
        eta0(&s.snapshots, reference, t_max).ok()
    };
    let e = upto(ETA_T_END_US);
    let (p, particles, kernel, h_factor, elastic_pair) = match spec {
        Spec::Fe { p, .. } => (Some(*p), None, None, None, None),
        Spec::FeOn { .. } => (None, Some(c.layout.len()), None, None, None),
        Spec::Msph {
            kernel, h, pair, ..
        } => (
            None,
            Some(c.layout.len()),
            Some(kernel.to_string()),
            Some(*h),
            Some(pair_name(*pair).to_string()),
        ),
    };
    Row {
        kind: "grid".into(),
        method: c.method.name().into(),
        particles,
        p,
        kernel,
        h_factor,
        elastic_pair,
        rtol: c.rtol,
        t_asb_us: s.t_asb_us,
        eta0: e.map(|e| e.eta0),
        eta0_t_us: e.map(|e| e.t_us),
        eta0_y: e.map(|e| e.y),
        eta0_60: upto(ETA_FINE_FROM_US).map(|e| e.eta0),
        wall_s: s.wall_s,
        wave_speed: s.wave_speed.as_ref().map(|w| w.speed),
        steps: s.work.steps,
        rhs_calls: s.work.rhs_calls,
        failure: s.failure.clone(),
    }
}

fn grid(cli: &Cli) -> Vec<Spec> {
    let mut g = Vec::new();
    let rtols = [1e-4, 1e-5, 1e-6, 1e-8, 1e-9];
    if cli.only != Some(Only::Msph) {
        for p in [3.0, 4.0, 5.0] {
            g.push(Spec::Fe { p, rtol: 1e-7 });
        }
        if !cli.quick {
            for rtol in rtols {
                g.push(Spec::Fe { p: 5.0, rtol });
            }
            // The meshes compared at the reference's tolerance: eta_0 of p = 3, 4 at 1e-7 is
            // mostly the tolerance's (p = 5 at 1e-8 is as far from the reference).
            for p in [3.0, 4.0] {
                g.push(Spec::Fe { p, rtol: 1e-9 });
            }
            // Nodes at the 442 layout and its refinements: where FE and MSPH converge to
            // together, and how far the p = 5 mesh is from it.
            for n in [442, 1000, 2000] {
                let layout = if n == 442 {
                    Layout::Paper(442)
                } else {
                    Layout::Refined442(n)
                };
                g.push(Spec::FeOn { layout, rtol: 1e-7 });
            }
        }
    }
    if cli.only != Some(Only::Fe) {
        let msph = |layout, kernel, h, rtol| Spec::Msph {
            layout,
            kernel,
            h,
            rtol,
            pair: ElasticPair::AdjointConsistent,
        };
        if cli.quick {
            g.push(msph(Layout::Paper(198), "gaussian", 1.5, 1e-7));
        } else {
            for n in [198, 267, 354, 442] {
                g.push(msph(Layout::Paper(n), "gaussian", 1.5, 1e-7));
            }
            for kernel in ["exponential", "quartic"] {
                g.push(msph(Layout::Paper(442), kernel, 1.5, 1e-7));
            }
            for h in [1.0, 2.0] {
                g.push(msph(Layout::Paper(442), "gaussian", h, 1e-7));
            }
            for rtol in rtols {
                g.push(msph(Layout::Paper(442), "gaussian", 1.5, rtol));
            }
            // The costliest last.
            // The exactly skew-adjoint pair, stable with every kernel (the default pair is not
            // with the exponential kernel: tests/shear_band_spectrum.rs).
            for kernel in ["gaussian", "exponential", "quartic"] {
                g.push(Spec::Msph {
                    layout: Layout::Paper(442),
                    kernel,
                    h: 1.5,
                    rtol: 1e-7,
                    pair: ElasticPair::Adjoint,
                });
            }
            for n in [1000, 2000] {
                g.push(msph(Layout::Refined442(n), "gaussian", 1.5, 1e-7));
            }
        }
    }
    g
}

fn pair_name(p: ElasticPair) -> &'static str {
    match p {
        ElasticPair::Msph => "msph",
        ElasticPair::Adjoint => "adjoint",
        ElasticPair::AdjointConsistent => "adjoint-consistent",
    }
}

fn opt(x: Option<f64>, p: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.p$}"))
}

fn sci(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3e}"))
}

fn print_grid(rows: &[Row]) {
    println!("| method | particles / p | kernel | h/Delta | elastic pair | rtol | t_ASB (us) | eta_0 (0-61 us) | at t (us), y | eta_0 (0-60 us) | wave speed | wall (s) | steps | rhs calls | failure |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let size = match (r.particles, r.p) {
            (Some(n), _) if r.method == "fe" => format!("{n} nodes"),
            (Some(n), _) => n.to_string(),
            (_, Some(p)) => format!("p = {p}"),
            _ => "-".into(),
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.0e} | {} | {} | {}, {} | {} | {} | {:.2} | {} | {} | {} |",
            r.method,
            size,
            r.kernel.as_deref().unwrap_or("-"),
            opt(r.h_factor, 1),
            r.elastic_pair.as_deref().unwrap_or("-"),
            r.rtol,
            opt(r.t_asb_us, 4),
            sci(r.eta0),
            opt(r.eta0_t_us, 2),
            opt(r.eta0_y, 5),
            sci(r.eta0_60),
            opt(r.wave_speed, 0),
            r.wall_s,
            r.steps,
            r.rhs_calls,
            r.failure.as_deref().unwrap_or("")
        );
    }
}

/// The FE p = 5 run at `rtol` for t_ASB only: no snapshots, stopped 0.1 us after t_ASB.
/// A run for `t_ASB` alone: FE `p = 5`, or with `msph` the paper's 442 particles.
fn t_asb_config(rtol: f64, max_order: Option<usize>, t_end_us: f64, msph: bool) -> RunConfig {
    let mut c = if msph {
        RunConfig::paper(442)
    } else {
        RunConfig::fe(5.0)
    }
    .unwrap_or_else(|e| fail(e));
    c.rtol = rtol;
    c.atol = rtol;
    c.max_order = max_order.unwrap_or(c.max_order);
    c.t_end_us = t_end_us;
    c.snapshot_times_us = vec![];
    c.history_interval_us = 0.5;
    c.fine_history_from_us = t_end_us;
    c.fine_history_interval_us = 0.5;
    c.stop_after_asb_us = Some(0.1);
    c
}

fn sensitivities(cli: &Cli) {
    let base_cfg = t_asb_config(1e-7, cli.max_order, 100.0, false);
    let base = run_quiet(&base_cfg).t_asb_us;
    if !cli.json {
        println!("\n## Sensitivity of t_ASB to the printed digits (FE p = 5, rtol 1e-7)\n");
        println!("base t_ASB = {} us\n", opt(base, 4));
        println!("| parameter | printed | +-delta | t_ASB(-delta) | t_ASB(+delta) | half spread (us) | dt_ASB/dparam (us) |");
        println!("|---|---|---|---|---|---|---|");
    }
    for p in Parameter::ALL {
        let d = p.half_unit();
        let value = p.value(&base_cfg.material);
        let t = |delta: f64| {
            let mut c = base_cfg.clone();
            c.material = p.perturbed(&c.material, delta);
            run_quiet(&c).t_asb_us
        };
        let (lo, hi) = (t(-d), t(d));
        let slope = lo.zip(hi).map(|(l, h)| (h - l) / (2.0 * d));
        let spread = lo.zip(hi).map(|(l, h)| 0.5 * (h - l).abs());
        if cli.json {
            println!(
                "{}",
                serde_json::json!({"kind": "sensitivity", "method": "fe", "p": 5.0, "parameter": p.name(),
                    "value": value, "delta": d, "t_asb_base_us": base, "t_asb_minus_us": lo,
                    "t_asb_plus_us": hi, "dt_dparam_us": slope})
            );
        } else {
            println!(
                "| {} | {} | {} | {} | {} | {} | {} |",
                p.name(),
                value,
                d,
                opt(lo, 4),
                opt(hi, 4),
                opt(spread, 4),
                opt(slope, 1)
            );
        }
    }
}

/// The sweep's thermal softening coefficients: the paper's a = 0.1 ... 0.25 (Sec. 3.6), its
/// 0.4973, and values between and beyond.
const SWEEP_A: [f64; 11] = [
    0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.4973, 0.55, 0.6,
];
/// How far the sweep looks for a band, us (Eq. 3.28 puts a = 0.1 at about 990 us).
const SWEEP_T_END_US: f64 = 3200.0;

fn sweep_a(cli: &Cli) {
    if !cli.json {
        println!(
            "\n## Sweep of the thermal softening a (rtol 1e-7; FE p = 5 and MSPH 442 particles; searched to {SWEEP_T_END_US} us)\n"
        );
        println!(
            "| a | FE t_ASB (us) | MSPH t_ASB (us) | Eq. 3.28 (us) | FE wall (s) | MSPH wall (s) |"
        );
        println!("|---|---|---|---|---|---|");
    }
    let paper = |a: f64| 10f64.powf(3.4 * (-1.27 * a).exp());
    let mut points = [Vec::new(), Vec::new()];
    for a in SWEEP_A {
        let mut t = [None, None];
        let mut wall = [0.0, 0.0];
        for (k, msph) in [false, true].into_iter().enumerate() {
            let mut c = t_asb_config(1e-7, cli.max_order, SWEEP_T_END_US, msph);
            c.material = Parameter::A.perturbed(&c.material, a - c.material.softening.a());
            let s = run_quiet(&c);
            t[k] = s.t_asb_us;
            wall[k] = s.wall_s;
            if let Some(ta) = s.t_asb_us {
                points[k].push((a, ta));
            }
            if cli.json {
                println!(
                    "{}",
                    serde_json::json!({"kind": "sweep_a", "method": c.method.name(),
                        "p": (!msph).then_some(5.0), "particles": msph.then_some(442),
                        "a": a, "t_asb_us": s.t_asb_us, "searched_to_us": SWEEP_T_END_US,
                        "wall_s": s.wall_s, "steps": s.work.steps, "failure": s.failure})
                );
            }
        }
        if !cli.json {
            println!(
                "| {a} | {} | {} | {:.1} | {:.2} | {:.2} |",
                opt(t[0], 3),
                opt(t[1], 3),
                paper(a),
                wall[0],
                wall[1]
            );
        }
    }
    for (k, name) in ["fe", "msph"].into_iter().enumerate() {
        match fit_alpha(&points[k]) {
            Some(f) if cli.json => println!(
                "{}",
                serde_json::json!({"kind": "fit", "method": name, "c1": f.c1, "c2": f.c2,
                    "rms_log10": f.rms, "paper_c1": 3.4, "paper_c2": -1.27,
                    "points": points[k].len()})
            ),
            Some(f) => println!(
                "\n{name}: fit of Eq. 3.28 over {} points: alpha = {:.4} exp({:.4} a) (paper: 3.4 exp(-1.27 a)); rms residual in log10 t = {:.2e}",
                points[k].len(),
                f.c1,
                f.c2,
                f.rms
            ),
            None => println!("\n{name}: fit of Eq. 3.28: too few points with a band"),
        }
    }
    let path = cli.out.join("t_asb_vs_a.png");
    let written = std::fs::create_dir_all(&cli.out)
        .map_err(|e| e.into())
        .and_then(|()| plot_sweep(&path, &points));
    if let Err(e) = written {
        eprintln!("warning: {} not written: {e}", path.display());
    }
}

/// Fig. 7 of the paper: `t_ASB` against `a` on a log axis, FE and MSPH points, the fit of
/// Eq. 3.28 to each and the paper's.
fn plot_sweep(
    path: &Path,
    points: &[Vec<(f64, f64)>; 2],
) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let all: Vec<(f64, f64)> = points.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(());
    }
    let (a0, a1) = (0.05, 0.65);
    let t_min = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let t_max = all.iter().map(|p| p.1).fold(0.0, f64::max);
    let (t_lo, t_hi) = (t_min / 1.5, t_max * 1.5);
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "t_ASB against the thermal softening a (Fig. 7, Eq. 3.28)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(a0..a1, (t_lo..t_hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("a")
        .y_desc("t_ASB (us)")
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    let curve = move |c1: f64, c2: f64| {
        (0..=120)
            .map(move |k| {
                let a = a0 + (a1 - a0) * k as f64 / 120.0;
                (a, 10f64.powf(c1 * (c2 * a).exp()))
            })
            .filter(move |p| p.1 >= t_lo && p.1 <= t_hi)
    };
    chart
        .draw_series(LineSeries::new(curve(3.4, -1.27), BLACK.stroke_width(2)))?
        .label("paper: 10^(3.4 exp(-1.27 a))")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    // FE as open circles around the MSPH dots: the two agree to 0.12 us.
    for (k, (name, color, size, fill)) in [("FE p = 5", BLUE, 8, false), ("MSPH 442", RED, 4, true)]
        .into_iter()
        .enumerate()
    {
        let pts = &points[k];
        let style = if fill {
            color.filled()
        } else {
            color.stroke_width(2)
        };
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, size, style)))?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 8, y), size.min(5), style));
        if let Some(f) = fit_alpha(pts) {
            chart
                .draw_series(LineSeries::new(curve(f.c1, f.c2), color.stroke_width(1)))?
                .label(format!("{name} fit: 10^({:.3} exp({:.3} a))", f.c1, f.c2))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Registers the committed DejaVu Sans as "sans-serif" (no system fonts needed). A font that
/// parses cannot fail to register; a failure only costs the labels.
fn register_font() {
    let _ = figures::register_font();
}

/// The legend of the study's plots, at `position`.
fn legend<'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, CT>,
    position: SeriesLabelPosition,
) -> Result<(), Box<dyn std::error::Error>> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

/// A tick label on a log axis: three significant digits at most.
fn tick(v: f64) -> String {
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            if e == "0" {
                m.to_string()
            } else {
                format!("{m}e{e}")
            }
        }
        None => s,
    }
}

/// Both plots: `eta0_vs_wall.png` (0-61 us) and `eta0_60_vs_wall.png` (0-60 us).
fn plots(dir: &Path, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    plot(
        &dir.join("eta0_vs_wall.png"),
        rows,
        "eta_0 (Eq. 3.24, 0-61 us) against wall time",
        &|r| r.eta0,
    )?;
    plot(
        &dir.join("eta0_60_vs_wall.png"),
        rows,
        "eta_0 over 0-60 us (before the band) against wall time",
        &|r| r.eta0_60,
    )
}

fn plot(
    path: &Path,
    rows: &[Row],
    title: &str,
    value: &dyn Fn(&Row) -> Option<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let pts: Vec<(f64, f64, &Row)> = rows
        .iter()
        .filter_map(|r| value(r).filter(|&e| e > 0.0).map(|e| (r.wall_s, e, r)))
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, _) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 2.0..y1 * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("eta_0")
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    type Group<'a> = (&'a str, RGBColor, &'a dyn Fn(&Row) -> bool);
    let adjoint = |r: &Row| r.elastic_pair.as_deref() == Some("adjoint");
    let groups: [Group; 6] = [
        ("FE", BLUE, &|r| r.method == "fe"),
        ("MSPH gaussian h=1.5", RED, &|r| {
            r.method == "msph"
                && !adjoint(r)
                && r.kernel.as_deref() == Some("gaussian")
                && r.h_factor == Some(1.5)
        }),
        ("MSPH exponential", GREEN, &|r| {
            !adjoint(r) && r.kernel.as_deref() == Some("exponential")
        }),
        ("MSPH quartic", MAGENTA, &|r| {
            !adjoint(r) && r.kernel.as_deref() == Some("quartic")
        }),
        ("MSPH h=1.0, 2.0", BLACK, &|r| {
            r.method == "msph" && r.h_factor != Some(1.5)
        }),
        ("MSPH adjoint pair (3 kernels)", CYAN, &adjoint),
    ];
    for (label, color, pick) in groups {
        let sel: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| pick(p.2))
            .map(|p| (p.0, p.1))
            .collect();
        if sel.is_empty() {
            continue;
        }
        chart
            .draw_series(sel.iter().map(|&p| Circle::new(p, 5, color.filled())))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
    }
    // The Pareto front: the rows no other row beats in both wall time and eta_0.
    let mut front: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    front.retain(|p| {
        let keep = p.1 < best;
        best = best.min(p.1);
        keep
    });
    chart
        .draw_series(LineSeries::new(front, BLACK.stroke_width(1)))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}

fn plot_from(cli: &Cli) {
    let mut rows = Vec::new();
    for path in &cli.plot_from {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let r: Row = serde_json::from_str(line)
                .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
            rows.push(r);
        }
    }
    std::fs::create_dir_all(&cli.out).unwrap_or_else(|e| fail(e));
    plots(&cli.out, &rows).unwrap_or_else(|e| fail(e));
}

fn main() {
    let cli = Cli::parse();
    if !cli.plot_from.is_empty() {
        plot_from(&cli);
        return;
    }
    std::fs::create_dir_all(&cli.out).unwrap_or_else(|e| fail(e));
    let rows_path = cli.out.join("rows.jsonl");
    let mut rows_file = std::fs::File::create(&rows_path)
        .unwrap_or_else(|e| fail(format!("{}: {e}", rows_path.display())));
    let start = std::time::Instant::now();
    let reference_spec = Spec::Fe { p: 5.0, rtol: 1e-9 };
    let reference_cfg = config(&reference_spec, cli.max_order);
    let reference = run_quiet(&reference_cfg);
    if let Some(f) = &reference.failure {
        fail(format!("the FE reference failed: {f}"));
    }
    let mut rows = vec![row(
        &reference_spec,
        &reference_cfg,
        &reference,
        &reference.snapshots,
    )];
    let mut emit = |r: &Row| {
        let line = serde_json::to_string(r).expect("a row serialises");
        if let Err(e) = writeln!(rows_file, "{line}") {
            eprintln!("warning: {}: {e}", rows_path.display());
        }
        if cli.json {
            println!("{line}");
        } else {
            eprintln!(
                "{} {} {}: t_ASB {} eta0 {} wall {:.1} s",
                r.method,
                r.particles
                    .map_or(format!("p={}", r.p.unwrap_or(0.0)), |n| n.to_string()),
                r.kernel.as_deref().unwrap_or(""),
                opt(r.t_asb_us, 4),
                sci(r.eta0),
                r.wall_s
            );
        }
    };
    emit(&rows[0]);
    for spec in grid(&cli) {
        let c = config(&spec, cli.max_order);
        let s = run_quiet(&c);
        let r = row(&spec, &c, &s, &reference.snapshots);
        emit(&r);
        rows.push(r);
    }
    if !cli.json {
        println!(
            "# Shear band study: eta_0 against FE p = 5 at rtol = atol = 1e-9 (first row), max BDF order {}\n",
            cli.max_order
                .map_or("MSPH 2, FE 3".to_string(), |k| k.to_string())
        );
        print_grid(&rows);
    }
    if !cli.quick && !cli.no_sensitivities {
        sensitivities(&cli);
    }
    if cli.sweep_a {
        sweep_a(&cli);
    }
    if let Err(e) = plots(&cli.out, &rows) {
        eprintln!("warning: plot not written: {e}");
    }
    let total = start.elapsed().as_secs_f64();
    if cli.json {
        println!("{}", serde_json::json!({"kind": "total", "wall_s": total}));
    } else {
        println!("\nwhole study: {total:.1} s wall");
    }
}
