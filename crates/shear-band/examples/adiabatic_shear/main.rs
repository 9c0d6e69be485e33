//! The adiabatic shear band of Batra and Zhang (2004), Sec. 3, by MSPH: one run, written as it
//! goes (CSV time history at y = 0, spatial snapshots), PNG figures like the paper's Figs.
//! 2(b-d), 3(a-b) and 6, and a summary beside the paper's values (or one JSON object with
//! `--json`).
//!
//! ```text
//! cargo run --release --example adiabatic_shear -- --particles 442
//! cargo run --release --example adiabatic_shear -- --scene scenes/paper-442.toml --json
//! cargo run --release --example adiabatic_shear -- --t-end 62 --resume
//! ```
//!
//! The run writes a checkpoint into its output folder every `--checkpoint-every` simulated
//! microseconds and every `--checkpoint-every-s` wall-clock seconds, at the end, and on Ctrl-C
//! (which stops the run at the next output time, leaving the CSV files valid);
//! `--resume` continues the run found there to the end time given (the same options
//! otherwise), with the same results as an uninterrupted run.
//!
//! A scene file (TOML) may hold any of the options under their long names with underscores
//! (`particles`, `kernel`, `h_factor`, `rtol`, `atol`, `t_end`, `out`, `softening`, `a`,
//! `pair`, `boundary_volume`, `elastic_pair`, `scheme`, `dissipation`, `layout_file`, `max_order`, `beta`,
//! `checkpoint_every`, `checkpoint_every_s`); flags on the command line override it.

mod plots;

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use msph::neighbours::PairSmoothing;
use serde::Deserialize;
use shear_band::measure::FRONT_GAUGES_Y;
use shear_band::model::{BoundaryVolume, Discretisation, ElasticPair, Scheme};
use shear_band::run::{run_controlled, RunConfig, RunControl, RunSummary, CORE_Y, JUMP_GAUGES_Y};
use shear_band::scheme::odd_even_rms;
use shear_band::{Material, Softening};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser, Debug)]
#[command(about = "Adiabatic shear band by MSPH (Batra and Zhang 2004, Sec. 3)")]
struct Cli {
    /// Particles: 198, 267, 354 or 442 (the layouts of Eq. 3.25) [default: 442].
    #[arg(long)]
    particles: Option<usize>,
    /// Kernel: gaussian (Eq. 2.15), exponential (Eq. 3.26), quartic, cubic [default: gaussian].
    #[arg(long)]
    kernel: Option<String>,
    /// c in h = c Delta [default: 1.5].
    #[arg(long)]
    h_factor: Option<f64>,
    /// Relative tolerance [default: 1e-7, the paper's].
    #[arg(long)]
    rtol: Option<f64>,
    /// Absolute tolerance [default: 1e-7, the paper's].
    #[arg(long)]
    atol: Option<f64>,
    /// Final time, microseconds [default: 61.5].
    #[arg(long)]
    t_end: Option<f64>,
    /// Output directory [default: out/adiabatic_shear].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Thermal softening: affine (Eq. 3.11) or exponential (Sec. 3.6) [default: affine].
    #[arg(long)]
    softening: Option<String>,
    /// Thermal softening coefficient a [default: 0.4973].
    #[arg(long)]
    a: Option<f64>,
    /// Pair smoothing length: gather, scatter or mean [default: mean].
    #[arg(long)]
    pair: Option<String>,
    /// Volumes of the particles at y = 0 and y = 1: mirrored (full cells) or half [default: mirrored].
    #[arg(long)]
    boundary_volume: Option<String>,
    /// Elastic derivative pair: adjoint-consistent (v_y the negative adjoint of s_y, with the
    /// diagonal term for consistency), adjoint (exactly energy-conserving) or msph (both by
    /// MSPH) [default: adjoint-consistent].
    #[arg(long)]
    elastic_pair: Option<String>,
    /// The scheme after the collapse: collocated (the paper's) or dissipative (order-4
    /// hyperviscosity, strength --dissipation) [default: dissipative].
    #[arg(long)]
    scheme: Option<String>,
    /// The dissipative scheme's strength eps_0 [default: shear_band::model::DEFAULT_STRENGTH].
    #[arg(long)]
    dissipation: Option<f64>,
    /// A file of particle positions, one per line, sorted from 0 to 1 (overrides --particles).
    #[arg(long)]
    layout_file: Option<PathBuf>,
    /// Largest BDF order [default: 2].
    #[arg(long)]
    max_order: Option<usize>,
    /// Onset threshold beta defining t_ASB (one of 3, 10, 30, 100, 300) [default: 10].
    #[arg(long)]
    beta: Option<f64>,
    /// Print one JSON object on stdout (no progress bar, no table).
    #[arg(long)]
    json: bool,
    /// Skip the PNG figures.
    #[arg(long)]
    no_plots: bool,
    /// A TOML scene file with any of the options above; flags override it.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Simulated time between checkpoints, microseconds [default: 5].
    #[arg(long)]
    checkpoint_every: Option<f64>,
    /// Wall-clock time between checkpoints, seconds [default: 60].
    #[arg(long)]
    checkpoint_every_s: Option<f64>,
    /// Continue the run whose checkpoint is in the output directory (same options; --t-end
    /// may be later).
    #[arg(long)]
    resume: bool,
    /// Before the run, compute the spectrum of the linearised elastic part (a dense
    /// eigenvalue solve, about 1 s at 442 particles) and warn if it has a growing mode.
    #[arg(long)]
    check_spectrum: bool,
}

#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
struct Scene {
    particles: Option<usize>,
    kernel: Option<String>,
    h_factor: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    softening: Option<String>,
    a: Option<f64>,
    pair: Option<String>,
    boundary_volume: Option<String>,
    elastic_pair: Option<String>,
    scheme: Option<String>,
    dissipation: Option<f64>,
    layout_file: Option<PathBuf>,
    max_order: Option<usize>,
    beta: Option<f64>,
    checkpoint_every: Option<f64>,
    checkpoint_every_s: Option<f64>,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn main() {
    let cli = Cli::parse();
    let scene: Scene = match &cli.scene {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .unwrap_or_else(|e| fail(format!("{}: {e}", p.display())));
            toml::from_str(&text).unwrap_or_else(|e| fail(format!("{}: {e}", p.display())))
        }
        None => Scene::default(),
    };
    let particles = cli.particles.or(scene.particles).unwrap_or(442);
    let mut config = RunConfig::paper(particles).unwrap_or_else(|e| fail(e));
    let d = config
        .discretisation_mut()
        .expect("RunConfig::paper is an MSPH run");
    d.kernel = cli
        .kernel
        .or(scene.kernel)
        .unwrap_or_else(|| d.kernel.clone());
    d.h_factor = cli.h_factor.or(scene.h_factor).unwrap_or(d.h_factor);
    if let Some(p) = cli.pair.or(scene.pair) {
        d.pair = match p.as_str() {
            "gather" => PairSmoothing::Gather,
            "scatter" => PairSmoothing::Scatter,
            "mean" => PairSmoothing::Mean,
            other => fail(format!(
                "unknown pair rule {other:?}; use gather, scatter or mean"
            )),
        };
    }
    let strength = cli.dissipation.or(scene.dissipation);
    if let Some(p) = cli.scheme.or(scene.scheme) {
        d.scheme = match p.as_str() {
            "collocated" => Scheme::Collocated,
            "dissipative" => Scheme::dissipative(),
            other => fail(format!(
                "unknown scheme {other:?}; use collocated or dissipative"
            )),
        };
    }
    if let (Some(e), Scheme::Dissipative { strength, .. }) = (strength, &mut d.scheme) {
        *strength = e;
    }
    if let Some(p) = cli.elastic_pair.or(scene.elastic_pair) {
        d.elastic_pair = match p.as_str() {
            "adjoint" => ElasticPair::Adjoint,
            "adjoint-consistent" => ElasticPair::AdjointConsistent,
            "msph" => ElasticPair::Msph,
            other => fail(format!(
                "unknown elastic pair {other:?}; use adjoint-consistent, adjoint or msph"
            )),
        };
    }
    let a = cli.a.or(scene.a).unwrap_or(Material::paper().softening.a());
    let softening = cli.softening.or(scene.softening).unwrap_or("affine".into());
    config.material.softening = Softening::by_name(&softening, a).unwrap_or_else(|| {
        fail(format!(
            "unknown softening {softening:?}; use affine or exponential"
        ))
    });
    if let Some(b) = cli.boundary_volume.or(scene.boundary_volume) {
        config
            .discretisation_mut()
            .expect("RunConfig::paper is an MSPH run")
            .boundary_volume = match b.as_str() {
            "mirrored" => BoundaryVolume::Mirrored,
            "half" => BoundaryVolume::Half,
            other => fail(format!(
                "unknown boundary volume {other:?}; use mirrored or half"
            )),
        };
    }
    if let Some(path) = cli.layout_file.or(scene.layout_file) {
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
        config.layout = text
            .split_whitespace()
            .map(|w| {
                w.parse::<f64>()
                    .unwrap_or_else(|e| fail(format!("{}: {w:?}: {e}", path.display())))
            })
            .collect();
    }
    config.max_order = cli
        .max_order
        .or(scene.max_order)
        .unwrap_or(config.max_order);
    config.primary_beta = cli.beta.or(scene.beta).unwrap_or(config.primary_beta);
    config.rtol = cli.rtol.or(scene.rtol).unwrap_or(config.rtol);
    config.atol = cli.atol.or(scene.atol).unwrap_or(config.atol);
    config.t_end_us = cli.t_end.or(scene.t_end).unwrap_or(config.t_end_us);
    let out = cli
        .out
        .or(scene.out)
        .unwrap_or_else(|| PathBuf::from("out/adiabatic_shear"));
    config.out_dir = Some(out.clone());

    if cli.check_spectrum {
        let model = config.model().unwrap_or_else(|e| fail(e));
        let e = model.operators().elastic_spectrum(model.material());
        let verdict = if e.is_stable() {
            "stable".to_string()
        } else {
            format!(
                "UNSTABLE: a mode grows by {:.3e} over the run (try --elastic-pair adjoint)",
                e.growth_over(shear_band::units::t_from_us(config.t_end_us))
            )
        };
        eprintln!(
            "elastic spectrum: max Re {:.3e}, spectral radius {:.3e}: {verdict}",
            e.max_re, e.radius
        );
    }
    let bar = ProgressBar::new(1000);
    if cli.json {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    } else {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {msg} [{elapsed_precise}]")
                .expect("a valid template"),
        );
    }
    let mut progress = |p: &shear_band::run::Progress| {
        bar.set_position((1000.0 * p.t_us / p.t_end_us) as u64);
        bar.set_message(format!(
            "t = {:8.3} us  s(y=0) = {:.4}  steps {}",
            p.t_us, p.s0, p.steps
        ));
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        if let Err(e) = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst)) {
            eprintln!("warning: no Ctrl-C handler ({e}); Ctrl-C will not write a checkpoint");
        }
    }
    let control = RunControl {
        checkpoint_every_us: Some(
            cli.checkpoint_every
                .or(scene.checkpoint_every)
                .unwrap_or(5.0),
        ),
        checkpoint_every_s: Some(
            cli.checkpoint_every_s
                .or(scene.checkpoint_every_s)
                .unwrap_or(60.0),
        ),
        resume: cli.resume,
        stop: Some(stop),
    };
    let summary = run_controlled(&config, &control, &mut progress).unwrap_or_else(|e| fail(e));
    bar.finish_and_clear();
    if summary.stopped {
        eprintln!(
            "stopped at {:.4} us: checkpoint in {}; continue with the same options and --resume",
            summary.t_reached_us,
            out.display()
        );
    }
    if !cli.no_plots {
        if let Err(e) = plots::all(&out, &summary) {
            eprintln!("warning: figures not written: {e}");
        }
    }
    if cli.json {
        println!("{}", json(&config, &summary));
    } else {
        table(&config, &summary, &out);
    }
    if summary.failure.is_some() {
        std::process::exit(1);
    }
    if summary.stopped {
        std::process::exit(130);
    }
}

fn json(config: &RunConfig, s: &RunSummary) -> serde_json::Value {
    let w = &s.work;
    let d = msph_discretisation(config);
    let mut v = serde_json::json!({
        "particles": s.particles,
        "kernel": d.kernel,
        "h_factor": d.h_factor,
        "pair": format!("{:?}", d.pair).to_lowercase(),
        "elastic_pair": format!("{:?}", d.elastic_pair).to_lowercase(),
        "softening": config.material.softening.name(),
        "a": config.material.softening.a(),
        "rtol": config.rtol,
        "atol": config.atol,
        "t_end_us": config.t_end_us,
        "t_reached_us": s.t_reached_us,
        "failure": s.failure,
        "t_asb_us": s.t_asb_us,
        "t_asb_by_threshold": s.onsets.iter().map(|o| serde_json::json!({"beta": o.beta, "t_us": o.t_us})).collect::<Vec<_>>(),
        "wave_speed": s.wave_speed.as_ref().map(|w| w.speed),
        "wave_speed_by_threshold": s.wave_speeds.iter().map(|(b, c)| serde_json::json!({"beta": b, "speed": c})).collect::<Vec<_>>(),
        "wave_speed_mid": s.wave_mid.as_ref().map(|w| w.speed),
        "delta_s": s.jumps.as_ref().map(|j| j.delta_s),
        "delta_v": s.jumps.as_ref().map(|j| j.delta_v),
        "delta_v_predicted": s.delta_v_predicted,
        "delta_w_minus": s.jumps.as_ref().map(|j| j.delta_w_minus),
        "delta_w_minus_predicted": s.jumps.as_ref().map(|j| j.delta_w_minus_predicted),
        "band_width_um": s.band_width_peak_um,
        "band_width_rise_um": s.band_width_rise_um,
        "peak_plastic_strain": s.peak_plastic_strain,
        "odd_even_v": finite(s.odd_even_v),
        "peak_temperature_c": s.peak_temperature_c,
        "wall_s": s.wall_s,
        "steps": w.steps,
        "steps_before_asb": w.steps_before_asb,
        "steps_after_asb": w.steps_before_asb.map(|b| w.steps - b),
        "rejected_steps": w.rejected_steps,
        "rhs_calls": w.rhs_calls,
        "jac_evals": w.jac_evals,
        "factorizations": w.factorizations,
        "newton_iters": w.newton_iters,
        "conservation_residual": finite(s.conservation_residual),
        "energy_residual": finite(s.energy.residual()),
        "energy_exchanged": s.energy.exchanged,
        "stopped": s.stopped,
        "resumed_from_us": s.resumed_from_us,
    });
    v["scheme"] = d.scheme.name().into();
    for (key, t_us) in [("61_0", 61.0), ("61_5", 61.5)] {
        let snap = s.snapshots.iter().find(|x| (x.t_us() - t_us).abs() < 1e-6);
        v[format!("odd_even_rms_{key}")] = snap.map(|x| odd_even_rms(x, CORE_Y)).into();
        v[format!("gamma_p0_{key}")] = snap.map(|x| x.gamma_p[0]).into();
    }
    v
}

/// JSON has no NaN: `null` for a non-finite value.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The demo runs MSPH only ([`RunConfig::paper`]).
fn msph_discretisation(config: &RunConfig) -> &Discretisation {
    config
        .method
        .discretisation()
        .expect("RunConfig::paper is an MSPH run")
}

fn table(config: &RunConfig, s: &RunSummary, out: &std::path::Path) {
    let d = msph_discretisation(config);
    let paper_t = match s.particles {
        198 => 60.88,
        267 => 60.68,
        354 => 60.60,
        _ => 60.56,
    };
    let paper_c = match s.particles {
        198 => 2535.0,
        267 => 2502.0,
        354 => 2476.0,
        _ => 2473.0,
    };
    let f = |x: Option<f64>, p: usize| x.map_or("-".to_string(), |v| format!("{v:.p$}"));
    println!(
        "MSPH adiabatic shear band: {} particles, kernel {}, h = {} Delta, pair {:?}, {} softening a = {}, rtol {:e}, atol {:e}",
        s.particles,
        d.kernel, d.h_factor, d.pair,
        config.material.softening.name(),
        config.material.softening.a(),
        config.rtol,
        config.atol
    );
    if let Some(e) = &s.failure {
        println!("run stopped at {:.4} us: {e}", s.t_reached_us);
    }
    println!("{:<44} {:>12} {:>12}", "quantity", "this run", "paper");
    let rows: Vec<(String, String, String)> = vec![
        (
            "t_ASB (us)".into(),
            f(s.t_asb_us, 3),
            format!("{paper_t:.2}"),
        ),
        (
            format!(
                "wave speed, leading edge (ds/dt < -{} mu)",
                config.primary_beta
            ),
            f(s.wave_speed.as_ref().map(|w| w.speed), 1),
            format!("{paper_c:.0}"),
        ),
        (
            "wave speed, mid-jump crossing".into(),
            f(s.wave_mid.as_ref().map(|w| w.speed), 1),
            "-".into(),
        ),
        (
            format!(
                "Delta s at gauges y = {}-{}",
                JUMP_GAUGES_Y.0, JUMP_GAUGES_Y.1
            ),
            f(s.jumps.as_ref().map(|j| j.delta_s), 3),
            "1.3".into(),
        ),
        (
            "Delta v at the gauges".into(),
            f(s.jumps.as_ref().map(|j| j.delta_v), 2),
            "13.38".into(),
        ),
        (
            "Delta s / (rho C)".into(),
            f(s.delta_v_predicted, 2),
            "13.38".into(),
        ),
        (
            "rho C Delta v - Delta s = Delta w- (residual)".into(),
            f(s.jumps.as_ref().map(|j| j.delta_w_minus), 4),
            "-".into(),
        ),
        (
            "  Delta w- from the characteristics ahead".into(),
            f(s.jumps.as_ref().map(|j| j.delta_w_minus_predicted), 4),
            "-".into(),
        ),
        (
            "band width, 40 % of peak (um)".into(),
            f(s.band_width_peak_um, 2),
            "10.32".into(),
        ),
        (
            "band width, 40 % of rise (um)".into(),
            f(s.band_width_rise_um, 2),
            "-".into(),
        ),
        (
            "peak plastic strain".into(),
            format!("{:.3}", s.peak_plastic_strain),
            "-".into(),
        ),
        (
            format!("odd-even amplitude of v, y <= {CORE_Y}"),
            format!("{:.3}", s.odd_even_v),
            "-".into(),
        ),
        (
            "peak temperature rise (C)".into(),
            format!("{:.1}", s.peak_temperature_c),
            "-".into(),
        ),
    ];
    for (q, a, b) in rows {
        println!("{q:<44} {a:>12} {b:>12}");
    }
    println!("by threshold beta: t_ASB (ds/dt at y = 0 below -beta mu) and the front's speed (arrival of that rate at y = {}-{}):", FRONT_GAUGES_Y.0, FRONT_GAUGES_Y.1);
    for (o, (_, c)) in s.onsets.iter().zip(&s.wave_speeds) {
        println!(
            "  beta = {:>5}: t_ASB {:>9}  speed {:>8}",
            o.beta,
            f(o.t_us, 4),
            f(*c, 1)
        );
    }
    let w = &s.work;
    println!(
        "wall {:.2} s; steps {} ({} before t_ASB, {} after), rejected {}, rhs calls {}, Jacobians {}, factorizations {}, Newton iterations {}",
        s.wall_s,
        w.steps,
        f(w.steps_before_asb.map(|x| x as f64), 0),
        f(w.steps_before_asb.map(|b| (w.steps - b) as f64), 0),
        w.rejected_steps,
        w.rhs_calls,
        w.jac_evals,
        w.factorizations,
        w.newton_iters
    );
    println!(
        "energy balance: E(t) - E(0) - int s(1) v(1) dt = {:.3e}, {:.3e} of the energy exchanged at y = 1 ({:.4e})",
        s.energy.residual(),
        s.conservation_residual,
        s.energy.exchanged
    );
    if let Some(t) = s.resumed_from_us {
        println!("resumed from the checkpoint at {t:.4} us");
    }
    println!("output in {}", out.display());
}
