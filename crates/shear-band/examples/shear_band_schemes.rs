//! The schemes of the shear band after the collapse, measured on one layout: the odd-even
//! velocity mode, the plastic strain at the band centre, the time of the peak plastic strain
//! rate, `t_ASB`, the energy balance and the stability audit of the linearised elastic part.
//!
//! ```text
//! cargo run --release -p shear-band --example shear_band_schemes -- --scheme dissipative
//! cargo run --release -p shear-band --example shear_band_schemes -- --scheme staggered \
//!     --elastic-pair msph
//! cargo run --release -p shear-band --example shear_band_schemes -- --refined 4000
//! cargo run --release -p shear-band --example shear_band_schemes -- --table --eta \
//!     --layouts 198,267,354,442,r1000,r2000,r4000
//! ```
//! Prints one JSON object, or with `--table` one Markdown row per layout and scheme as each
//! run ends (the audit, a dense eigenvalue problem, only up to 1000 particles).

use clap::Parser;
use msph::audit::{
    angle_deg, audit as audit_matrix, eigenvalues, largest_bdf_order, AuditMode, AuditOptions,
    BDF_STABILITY_ANGLE_DEG,
};
use shear_band::layout::{paper_layout, refined};
use shear_band::measure::odd_even_rms;
use shear_band::measure::Snapshot;
use shear_band::model::{ElasticPair, Scheme, ShearBand};
use shear_band::run::{run, RunConfig, RunSummary, TimeIntegrator, CORE_Y};
use shear_band::study::{eta0, eta_times_us};
use std::io::Write;

#[derive(Parser, Debug, Clone)]
struct Cli {
    /// Particles of the paper's layout (Eq. 3.25).
    #[arg(long, default_value_t = 442)]
    particles: usize,
    /// The 442 layout refined to this many particles instead ([`refined`]).
    #[arg(long)]
    refined: Option<usize>,
    /// collocated, dissipative or staggered.
    #[arg(long, default_value = "collocated")]
    scheme: String,
    /// The elastic pair: adjoint-consistent, adjoint or msph (for the staggered scheme: the
    /// rectangular MSPH v_y, or the negative adjoint of s_y between the two sets).
    #[arg(long, default_value = "adjoint-consistent")]
    elastic_pair: String,
    /// The dissipation's strength eps_0.
    #[arg(long, default_value_t = shear_band::model::DEFAULT_STRENGTH)]
    strength: f64,
    /// The staggered scheme's c in h = c Delta.
    #[arg(long, default_value_t = shear_band::scheme::STAGGERED_H_FACTOR)]
    staggered_h: f64,
    /// The staggered scheme's hyperviscosity strength eps_0 on the velocity points (0: none).
    #[arg(long, default_value_t = shear_band::scheme::STAGGERED_STRENGTH)]
    staggered_strength: f64,
    /// The dissipation's order (4, 8, ...).
    #[arg(long, default_value_t = 4)]
    order: usize,
    /// rtol = atol.
    #[arg(long, default_value_t = 1e-7)]
    tol: f64,
    /// Final time, us.
    #[arg(long, default_value_t = 61.5)]
    t_end: f64,
    /// Largest BDF order.
    #[arg(long, default_value_t = 2)]
    max_order: usize,
    /// The time integrator: bdf or radau.
    #[arg(long, default_value = "radau")]
    integrator: String,
    /// Also measure eta_0 over 0-60 us against the FE reference (p = 5, rtol 1e-9).
    #[arg(long)]
    eta: bool,
    /// Skip the dense audit (large layouts).
    #[arg(long)]
    no_audit: bool,
    /// Run every layout of `--layouts` with every scheme of `--schemes` and print a Markdown
    /// table.
    #[arg(long)]
    table: bool,
    /// The schemes of `--table` (`staggered:msph` etc. for another elastic pair,
    /// `staggered=0` etc. for another staggered strength eps_0).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "collocated,dissipative,staggered"
    )]
    schemes: Vec<String>,
    /// The layouts of `--table`: paper particle counts, or `rN` for the 442 layout refined to N.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "198,267,354,442,r1000,r2000"
    )]
    layouts: Vec<String>,
}

fn at(snaps: &[Snapshot], t_us: f64) -> Option<&Snapshot> {
    snaps.iter().find(|s| (s.t_us() - t_us).abs() < 1e-6)
}

/// The run `cli` describes.
fn config(cli: &Cli) -> RunConfig {
    let mut config = RunConfig::paper(cli.particles).expect("a paper layout");
    if let Some(n) = cli.refined {
        config.layout = refined(&paper_layout(442).expect("442 layout"), n).expect("refined");
    }
    let scheme = match cli.scheme.as_str() {
        "collocated" => Scheme::Collocated,
        "dissipative" => Scheme::Dissipative {
            strength: cli.strength,
            order: cli.order,
        },
        "staggered" => Scheme::Staggered {
            h_factor: cli.staggered_h,
            strength: cli.staggered_strength,
        },
        other => panic!("unknown scheme {other}: collocated, dissipative or staggered"),
    };
    let d = config.discretisation_mut().expect("MSPH");
    d.scheme = scheme;
    d.elastic_pair = match cli.elastic_pair.as_str() {
        "adjoint-consistent" => ElasticPair::AdjointConsistent,
        "adjoint" => ElasticPair::Adjoint,
        "msph" => ElasticPair::Msph,
        other => panic!("unknown elastic pair {other}: adjoint-consistent, adjoint or msph"),
    };
    config.integrator = match cli.integrator.as_str() {
        "bdf" => TimeIntegrator::Bdf,
        "radau" => TimeIntegrator::Radau,
        other => panic!("unknown integrator {other}: bdf or radau"),
    };
    config.rtol = cli.tol;
    config.atol = cli.tol;
    config.t_end_us = cli.t_end;
    config.max_order = cli.max_order;
    if cli.eta {
        let mut t = eta_times_us();
        t.retain(|&x| x <= 60.0 + 1e-9);
        t.extend(
            config
                .snapshot_times_us
                .iter()
                .copied()
                .filter(|&x| x > 60.0),
        );
        t.sort_by(f64::total_cmp);
        t.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        config.snapshot_times_us = t;
    }
    config
}

/// The stability audit of the linearised elastic part, and where its eigenvalues lie against
/// the BDF sectors (|lambda| >= 1e4, about 1 / step over most of the run).
fn audit(model: &ShearBand) -> serde_json::Value {
    let w = model
        .operators()
        .energy_weights(model.positions(), model.material())
        .expect("weights");
    let a = model
        .operators()
        .elastic_audit(
            model.material(),
            AuditOptions::with_weights(w).mode(AuditMode::Dense),
        )
        .expect("audit");
    // The same spectrum in the energy coordinates, where the dense solve is accurate.
    let scaled = model
        .operators()
        .elastic_operator_in_energy_coordinates(model.positions(), model.material())
        .expect("weights");
    let e = audit_matrix(&scaled, &AuditOptions::default().mode(AuditMode::Dense)).expect("audit");
    let eigs = eigenvalues(&model.operators().elastic_operator(model.material())).expect("evd");
    let big: Vec<_> = eigs
        .iter()
        .copied()
        .filter(|(r, i)| r.hypot(*i) >= 1e4)
        .collect();
    let worst = big
        .iter()
        .map(|&(r, i)| angle_deg(r, i))
        .fold(0.0, f64::max);
    let outside = |a: f64| big.iter().filter(|&&(r, i)| angle_deg(r, i) > a).count();
    serde_json::json!({
        "spectral_abscissa": a.spectral_abscissa,
        "spectral_abscissa_energy": e.spectral_abscissa,
        "numerical_abscissa_energy": e.numerical_abscissa,
        "converged": a.converged,
        "numerical_abscissa": a.numerical_abscissa,
        "radius": a.spectral_radius,
        "largest_bdf_order": largest_bdf_order(&eigs, 1e4),
        "largest_angle_deg": worst,
        "eigenvalues_1e4": big.len(),
        "outside_bdf3": outside(BDF_STABILITY_ANGLE_DEG[2]),
        "outside_bdf4": outside(BDF_STABILITY_ANGLE_DEG[3]),
        "outside_bdf5": outside(BDF_STABILITY_ANGLE_DEG[4]),
    })
}

/// The time of the largest plastic strain rate at y = 0 over the history (refined by a
/// parabola), and every local maximum above half of it (the rate can peak twice: Sec. 3.5
/// of the paper, momentary elastic unloading at the centre).
fn rate_peaks(h: &[[f64; 7]]) -> (f64, Option<f64>, Vec<(f64, f64)>) {
    let k = (0..h.len())
        .max_by(|&a, &b| h[a][4].total_cmp(&h[b][4]))
        .unwrap_or(0);
    let t_peak = if k > 0 && k + 1 < h.len() {
        let (f0, f1, f2) = (h[k - 1][4], h[k][4], h[k + 1][4]);
        let dt = h[k + 1][0] - h[k][0];
        let den = f0 - 2.0 * f1 + f2;
        h[k][0]
            + if den != 0.0 {
                0.5 * dt * (f0 - f2) / den
            } else {
                0.0
            }
    } else {
        h.get(k).map_or(f64::NAN, |r| r[0])
    };
    let peaks = (1..h.len().saturating_sub(1))
        .filter(|&i| h[i][4] > h[i - 1][4] && h[i][4] >= h[i + 1][4] && h[i][4] >= 0.5 * h[k][4])
        .map(|i| (h[i][0], h[i][4]))
        .collect();
    (t_peak, h.get(k).map(|r| r[4]), peaks)
}

/// The FE reference's snapshots to 60 us (p = 5, rtol = atol = 1e-9, as the study's), for
/// eta_0.
fn fe_reference() -> Vec<Snapshot> {
    let mut fe = RunConfig::fe(5.0).expect("fe");
    (fe.rtol, fe.atol) = (1e-9, 1e-9);
    fe.snapshot_times_us = eta_times_us()
        .into_iter()
        .filter(|&t| t <= 60.0 + 1e-9)
        .collect();
    fe.t_end_us = 60.0;
    run(&fe, &mut |_| {}).expect("fe run").snapshots
}

/// One run of `cli`, measured.
fn measure(cli: &Cli, fe: Option<&[Snapshot]>) -> serde_json::Value {
    let config = config(cli);
    let model: ShearBand = config.model().expect("model");
    let audit = (!cli.no_audit).then(|| audit(&model));
    let summary: RunSummary = run(&config, &mut |_| {}).expect("run");
    let snaps = &summary.snapshots;
    let rms = |t| at(snaps, t).map(|s| odd_even_rms(s, CORE_Y));
    let gp0 = |t| at(snaps, t).map(|s| s.gamma_p[0]);
    let (t_peak, peak_rate, peaks) = rate_peaks(&summary.history);
    let eta = fe.and_then(|fe| eta0(snaps, fe, 60.0).map(|e| e.eta0).ok());
    let e = &summary.energy;
    serde_json::json!({
        "scheme": config.method.discretisation().expect("MSPH").scheme.name(),
        "elastic_pair": cli.elastic_pair,
        "integrator": config.integrator.name(),
        "strength": cli.strength,
        "staggered_strength": cli.staggered_strength,
        "order": cli.order,
        "particles": summary.particles,
        "tol": cli.tol,
        "max_order": cli.max_order,
        "t_reached_us": summary.t_reached_us,
        "failure": summary.failure,
        "t_asb_us": summary.t_asb_us,
        "odd_even_rms_61_0": rms(61.0),
        "odd_even_rms_61_5": rms(61.5),
        "gamma_p0_61_0": gp0(61.0),
        "gamma_p0_61_5": gp0(61.5),
        "t_peak_rate_us": t_peak,
        "peak_rate": peak_rate,
        "rate_peaks": peaks,
        "eta0_0_60": eta,
        "steps": summary.work.steps,
        "wall_s": summary.wall_s,
        "energy_residual_rel": e.relative_residual(),
        "energy_dissipated": e.dissipated,
        "energy_exchanged": e.exchanged,
        "wave_speed": summary.wave_speed.as_ref().map(|w| w.speed),
        "band_width_um": summary.band_width_peak_um,
        "band_under_resolved_from_us": summary.band_under_resolved_from_us(),
        "fewest_peak_intervals": summary.fewest_peak_intervals(),
        "audit": audit,
    })
}

/// `x` with `p` decimals, `-` for null.
fn cell(v: &serde_json::Value, p: usize) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.p$}"))
}

/// `x` in scientific notation, `-` for null.
fn sci(v: &serde_json::Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.2e}"))
}

/// The Markdown table of every layout of `cli.layouts` with every scheme of `cli.schemes`, a
/// row per run.
fn table(cli: &Cli) {
    let fe = cli.eta.then(fe_reference);
    println!(
        "| layout | scheme | odd-even 61.0 / 61.5 | gamma_p(0) 61.0 / 61.5 | t peak rate (us) | \
         t_ASB (us) | wave speed | band width (um) | eta_0 | energy residual (rel.) | \
         dissipated / exchanged | spectral (energy coords.) / numerical abscissa | BDF order | \
         steps | wall (s) | under-resolved from (us), fewest intervals |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for layout in &cli.layouts {
        for scheme in &cli.schemes {
            let mut c = cli.clone();
            let (name, pair) = scheme
                .split_once(':')
                .unwrap_or((scheme, &cli.elastic_pair));
            let (name, strength) = match name.split_once('=') {
                Some((name, eps)) => (name, eps.parse().expect("scheme=eps_0: a number")),
                None => (name, cli.staggered_strength),
            };
            (c.scheme, c.elastic_pair) = (name.into(), pair.into());
            c.staggered_strength = strength;
            match layout.strip_prefix('r') {
                Some(n) => c.refined = Some(n.parse().expect("rN: a particle count")),
                None => c.particles = layout.parse().expect("a particle count"),
            }
            let n = c.refined.unwrap_or(c.particles);
            c.no_audit = cli.no_audit || n > 1000;
            let j = measure(&c, fe.as_deref());
            let ratio = j["energy_dissipated"].as_f64().unwrap_or(0.0)
                / j["energy_exchanged"].as_f64().unwrap_or(f64::NAN);
            println!(
                "| {layout} | {scheme} | {} / {} | {} / {} | {} | {} | {} | {} | {} | {} | {:.1e} | {} / {} | {} | {} | {} | {}, {} |",
                cell(&j["odd_even_rms_61_0"], 3),
                cell(&j["odd_even_rms_61_5"], 3),
                cell(&j["gamma_p0_61_0"], 1),
                cell(&j["gamma_p0_61_5"], 1),
                cell(&j["t_peak_rate_us"], 3),
                cell(&j["t_asb_us"], 4),
                cell(&j["wave_speed"], 1),
                cell(&j["band_width_um"], 1),
                sci(&j["eta0_0_60"]),
                sci(&j["energy_residual_rel"]),
                ratio,
                sci(&j["audit"]["spectral_abscissa_energy"]),
                sci(&j["audit"]["numerical_abscissa"]),
                j["audit"]["largest_bdf_order"]
                    .as_u64()
                    .map_or("-".into(), |q| q.to_string()),
                j["steps"],
                cell(&j["wall_s"], 2),
                cell(&j["band_under_resolved_from_us"], 2),
                cell(&j["fewest_peak_intervals"], 1),
            );
            std::io::stdout().flush().expect("stdout");
            eprintln!("{j}");
        }
    }
}

fn main() {
    let cli = Cli::parse();
    if cli.table {
        table(&cli);
        return;
    }
    let fe = cli.eta.then(fe_reference);
    println!("{}", measure(&cli, fe.as_deref()));
}
