//! The demo's results: one JSON object (`--json`) or a table beside the paper's values.

use shear_band::measure::odd_even_rms;
use shear_band::measure::FRONT_GAUGES_Y;
use shear_band::model::Discretisation;
use shear_band::run::{RunConfig, RunSummary, CORE_Y, JUMP_GAUGES_Y, RESOLVED_PEAK_INTERVALS};

pub fn json(config: &RunConfig, s: &RunSummary) -> serde_json::Value {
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
        "energy_residual": finite(s.energy_residual()),
        "energy_exchanged": s.energy.exchanged,
        "stopped": s.stopped,
        "resumed_from_us": s.resumed_from_us,
    });
    // Added after the macro, whose recursion limit one more key would pass.
    v["scheme"] = d.scheme.name().into();
    // The smoothing length of the scheme's operators (`h_factor` is the collocated schemes').
    v["scheme_h_factor"] = scheme_h_factor(d).into();
    v["scheme_strength"] = d.scheme.strength().into();
    v["unknowns_per_particle"] = s.unknowns_per_particle.into();
    v["fields"] = s.fields.clone().into();
    v["operators"] = s.operators.clone().into();
    v["strain_rate_per_s"] = s.scales.strain_rate_per_s.into();
    v["thermal_face"] = match config.physics.face {
        shear_band::model::Face::Insulated => "insulated".into(),
        shear_band::model::Face::Held(theta) => format!("held at theta = {theta}").into(),
    };
    v["face_heat"] = s.energy.face_heat.into();
    v["half_height_m"] = s.scales.length_m.into();
    v["integrator"] = config.integrator.name().into();
    v["band_under_resolved_from_us"] = s.band_under_resolved_from_us().into();
    v["rate_peak_intervals"] = s
        .rate_peaks
        .iter()
        .map(|(t, p)| serde_json::json!({"t_us": t, "intervals": p.intervals()}))
        .collect::<Vec<_>>()
        .into();
    v["peak_rate_time_us"] = s.peak_rate_time_us.into();
    v["particles_final"] = s.particles_final.into();
    v["refinements"] = s
        .refinements
        .iter()
        .map(|r| serde_json::json!({"t_us": r.t_us, "added": r.added, "particles": r.particles, "energy": r.energy}))
        .collect::<Vec<_>>()
        .into();
    v["remap_energy"] = s.remap_energy.into();
    v["output_s"] = s.output_s.into();
    for (key, t_us) in [("61_0", 61.0), ("61_5", 61.5)] {
        let snap = s.snapshots.iter().find(|x| (x.t_us() - t_us).abs() < 1e-6);
        v[format!("odd_even_rms_{key}")] = snap.map(|x| odd_even_rms(x, CORE_Y)).into();
        v[format!("gamma_p0_{key}")] = snap.map(|x| x.gamma_p[0]).into();
    }
    v
}

/// The warning for a band whose centre the layout does not resolve
/// ([`RunSummary::band_under_resolved_from_us`]), naming the fewest intervals seen.
pub fn resolution_warning(s: &RunSummary) -> Option<String> {
    let t = s.band_under_resolved_from_us()?;
    // The snapshots before `t` are resolved, so the fewest is reached from `t` on.
    let fewest = s.fewest_peak_intervals()?;
    Some(format!(
        "from {t:.2} us the band's centre is finer than the layout: the plastic strain rate's peak spans {fewest:.1} particle intervals at half its height (resolved: at least {RESOLVED_PEAK_INTERVALS}), so gamma_p(0), the rate at y = 0 and the time of its peak after that depend on the layout; refine it (--layout refined --particles 2000)"
    ))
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

/// `x` with `p` decimals, `-` for none.
fn fmt(x: Option<f64>, p: usize) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.p$}"))
}

/// The rows of the table: quantity, this run, the paper's value (Table 1, Sec. 3.2).
fn rows(config: &RunConfig, s: &RunSummary) -> Vec<(String, String, String)> {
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
    let f = fmt;
    vec![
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
    ]
}

/// `c` in `h = c Delta` of the operators the scheme uses: the staggered scheme's own, else
/// the discretisation's `h_factor`.
fn scheme_h_factor(d: &Discretisation) -> f64 {
    match d.scheme {
        shear_band::model::Scheme::Staggered { h_factor, .. } => h_factor,
        _ => d.h_factor,
    }
}

pub fn table(config: &RunConfig, s: &RunSummary, out: &std::path::Path) {
    let d = msph_discretisation(config);
    let f = fmt;
    println!(
        "MSPH adiabatic shear band: {} particles, {} scheme (hyperviscosity eps_0 = {:e}), kernel {}, h = {} Delta, pair {:?}, {} softening a = {}, rtol {:e}, atol {:e}",
        s.particles,
        d.scheme.name(),
        d.scheme.strength(),
        d.kernel, scheme_h_factor(d), d.pair,
        config.material.softening.name(),
        config.material.softening.a(),
        config.rtol,
        config.atol
    );
    if let Some(e) = &s.failure {
        println!("run stopped at {:.4} us: {e}", s.t_reached_us);
    }
    println!("{:<44} {:>12} {:>12}", "quantity", "this run", "paper");
    for (q, a, b) in rows(config, s) {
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
