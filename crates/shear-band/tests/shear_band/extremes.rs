//! The shear band run at its extremes, each with a bounded step budget (`max_steps`), so that
//! every case ends: it completes (with the energy balance of `shear_band::energy` finite), or
//! stops with a typed error naming where and why (the integrator's time, step and dominant
//! components, and the model's last refusal: particle, temperature, flow stress), never a panic
//! or a hang. 198 particles (the coarsest layout of Eq. 3.25) to keep the test short; the
//! example `shear_band_extremes` runs the same cases with larger budgets.

use shear_band::run::{run, RunConfig, RunSummary};
use shear_band::{InitialConditions, ShearBandError, Softening};

const BUDGET: usize = 15_000;

fn config(t_end_us: f64, rtol: f64) -> RunConfig {
    let mut c = RunConfig::paper(198).unwrap();
    c.t_end_us = t_end_us;
    c.rtol = rtol;
    c.atol = rtol;
    c.max_steps = BUDGET;
    c.snapshot_times_us = vec![60.5, 61.0, 62.0];
    c
}

/// Runs `c`: a completed run, or a failure that names the time and the reason.
fn outcome(name: &str, c: &RunConfig) -> Result<RunSummary, ShearBandError> {
    let r = std::panic::catch_unwind(|| run(c, &mut |_| {}));
    let r = r.unwrap_or_else(|_| panic!("{name}: panicked"));
    match &r {
        Ok(s) => {
            eprintln!(
                "{name:<36} reached {:>8.4} us, steps {:>6}, t_ASB {:?}, energy residual {:+.3e} ({:+.3e} relative){}",
                s.t_reached_us,
                s.work.steps,
                s.t_asb_us,
                s.energy.residual(),
                s.conservation_residual,
                s.failure
                    .as_ref()
                    .map(|f| format!("; stopped: {f}"))
                    .unwrap_or_default()
            );
            assert!(s.energy.residual().is_finite(), "{name}");
            assert!(s.history.iter().flatten().all(|v| v.is_finite()), "{name}");
            if let Some(f) = &s.failure {
                assert!(f.contains("t = "), "{name}: the failure names no time: {f}");
            } else {
                assert!((s.t_reached_us - c.t_end_us).abs() < 1e-6, "{name}");
            }
        }
        Err(e) => eprintln!("{name:<36} error: {e}"),
    }
    r
}

/// Past localisation to 62.5 us, rtol from 1e-3 to 1e-10: the loose tolerance loses the
/// solution right after the band forms (step size underflow, the model refusing a state with
/// psi < -psi0, or, with the staggered scheme at 1e-3, corrector failures with the model's last
/// refusal named: a flow stress that is no longer positive); the others either reach 62.5 us or spend their budget, which the failure
/// says (TooManySteps with the time reached).
#[test]
fn past_localisation_at_every_tolerance() {
    for rtol in [1e-3, 1e-5, 1e-7, 1e-10] {
        let s = outcome(&format!("to 62.5 us, rtol {rtol:e}"), &config(62.5, rtol)).unwrap();
        if let Some(f) = &s.failure {
            assert!(
                f.contains("steps taken")
                    || f.contains("underflow")
                    || f.contains("refused")
                    || f.contains("last refusal"),
                "{f}"
            );
        }
    }
}

/// Thermal softening up to and past where the flow stress vanishes. With a > 1/theta_max(0)
/// (theta_max(0) = 0.2003 at y = 0) the initial state has Y <= 0 at the centre: refused at
/// once with FlowStressVanished at particle 0. Below it the material softens to Y -> 0 during
/// the run: the model refuses states with Y <= 0, so the integrator either steers around them
/// or stops with the refusal named.
#[test]
fn strong_thermal_softening() {
    for a in [2.0, 4.0, 4.99] {
        let mut c = config(62.5, 1e-7);
        c.material.softening = Softening::by_name("affine", a).unwrap();
        let _ = outcome(&format!("affine a = {a}"), &c).unwrap();
    }
    for a in [5.0, 10.0] {
        let mut c = config(62.5, 1e-7);
        c.material.softening = Softening::by_name("affine", a).unwrap();
        match outcome(&format!("affine a = {a}"), &c) {
            Err(ShearBandError::FlowStressVanished {
                particle,
                flow_stress,
                ..
            }) => {
                assert_eq!(particle, 0);
                assert!(flow_stress <= 0.0);
            }
            other => panic!("a = {a}: {other:?}"),
        }
    }
    // Exponential softening never vanishes.
    let mut c = config(62.5, 1e-7);
    c.material.softening = Softening::by_name("exponential", 4.0).unwrap();
    let _ = outcome("exponential a = 4", &c).unwrap();
}

/// No perturbation: no band forms (t_ASB None) and the stress at y = 0 stays within 1e-6 of
/// the one at y = 1 (homogeneous to round-off and tolerance) as far as the budget reaches.
#[test]
fn homogeneous_past_the_paper_time() {
    let mut c = config(62.5, 1e-7);
    c.initial = InitialConditions::homogeneous();
    let s = outcome("homogeneous to 62.5 us", &c).unwrap();
    assert!(s.t_asb_us.is_none(), "{:?}", s.t_asb_us);
    for snap in &s.snapshots {
        let spread = snap.s.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - snap.s.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            spread < 1e-6,
            "spread of s {spread:e} at {} us",
            snap.t_us()
        );
    }
}
