//! Without the temperature perturbation of Eq. 3.19 the solution must stay homogeneous
//! to within round-off and the solver tolerance (the equations have no other source of
//! spatial variation):
//! the MSPH operators reproduce the linear velocity `v = y` and constant `s`, `theta` exactly
//! up to round-off, so only round-off in the operator weights (amplified by `1 / rho` and
//! `1 / Delta`) can break the symmetry between particles.

use msph::ode::{Bdf, BdfOptions, Tolerance};
use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, ShearBand, GAMMA_P, PSI, S, THETA};
use shear_band::run::solution_at;
use shear_band::{units, InitialConditions, Material};

fn spread(model: &ShearBand, u: &[f64], c: usize) -> f64 {
    let f = model.field(u, c).unwrap();
    let lo = f.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    hi - lo
}

/// The graded 442-particle layout integrated to 30 us at `rtol = atol = 1e-7`, no
/// perturbation. Tolerance: the spread of `theta` over the particles at most `1e-9` (the
/// integrator's local error control acts on the same equation at every particle, so it does not
/// spread the field; what is left is round-off), of `s` at most `1e-9`; `theta` itself must
/// have risen (the state evolves: plastic heating at unit strain rate).
#[test]
fn no_perturbation_stays_homogeneous() {
    let y = paper_layout(442).unwrap();
    let model = ShearBand::new(&y, Material::paper(), &Discretisation::default()).unwrap();
    let u0 = model.initial_state(&InitialConditions::homogeneous());
    let theta0 = u0[THETA];
    assert_eq!(spread(&model, &u0, THETA), 0.0);
    let theta_100 = model.fields().at(100, THETA);
    let opts = BdfOptions::default()
        .rtol(1e-7)
        .atol(Tolerance::Scalar(1e-7))
        .max_order(2);
    let mut bdf = Bdf::new(model, 0.0, &u0, opts).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for k in 1..=30 {
        let t = units::t_from_us(k as f64);
        let u = solution_at(&mut bdf, t, &mut |_, _, _, _| {}).unwrap();
        worst.0 = worst.0.max(spread(bdf.system(), &u, THETA));
        worst.1 = worst.1.max(spread(bdf.system(), &u, S));
        if k == 30 {
            assert!(u[theta_100] > theta0 + 0.01, "theta did not rise");
        }
    }
    eprintln!(
        "spread of theta {:e}, of s {:e}; steps {}",
        worst.0,
        worst.1,
        bdf.stats().steps
    );
    assert!(worst.0 <= 1e-9, "theta spread {:e}", worst.0);
    assert!(worst.1 <= 1e-9, "s spread {:e}", worst.1);
}

/// The spatially homogeneous problem as ODEs in time: with `v = y` (`v_y = 1`) and `s`,
/// `theta`, `psi`, `gamma_p` uniform, Eqs. 3.13-3.17 reduce to `s' = mu (1 - phi)`,
/// `theta' = s phi`, `psi' = s phi / (1 + psi/psi0)^n`, `gamma_p' = phi` (no conduction, no
/// inertia: `s_y = 0`).
struct Homogeneous(Material);

impl msph::ode::OdeSystem for Homogeneous {
    fn len(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), msph::ode::RhsError> {
        let m = &self.0;
        let r = m
            .flow_rate(0, y[0], y[1], y[2])
            .map_err(msph::ode::RhsError::from_source)?;
        let work = y[0] * r.phi;
        f.copy_from_slice(&[m.mu * (1.0 - r.phi), work, work / r.hardening, r.phi]);
        Ok(())
    }
}

/// The worst relative difference, over the particles, the fields and the times every 10 us
/// to 60 us, between the MSPH model of the 442 layout with no perturbation integrated at
/// `rtol = atol = rtol` (BDF 2, the demo's order) and the homogeneous ODEs integrated at
/// `1e-12` (BDF up to order 5).
fn homogeneous_difference(rtol: f64) -> f64 {
    let y = paper_layout(442).unwrap();
    let material = Material::paper();
    let model = ShearBand::new(&y, material, &Discretisation::default()).unwrap();
    let ic = InitialConditions::homogeneous();
    let u0 = model.initial_state(&ic);
    let f = *model.fields();
    let opts = |rtol: f64, max_order: usize| {
        BdfOptions::default()
            .rtol(rtol)
            .atol(Tolerance::Scalar(rtol))
            .max_order(max_order)
    };
    let mut bdf = Bdf::new(model, 0.0, &u0, opts(rtol, 2)).unwrap();
    let r0 = [u0[f.at(0, S)], ic.theta0, ic.psi, 0.0];
    let mut reference = Bdf::new(Homogeneous(material), 0.0, &r0, opts(1e-12, 5)).unwrap();
    let mut worst = 0.0f64;
    for k in 1..=6 {
        let t = units::t_from_us(10.0 * k as f64);
        let u = solution_at(&mut bdf, t, &mut |_, _, _, _| {}).unwrap();
        let r = solution_at(&mut reference, t, &mut |_, _, _, _| {}).unwrap();
        for (c, want) in [S, THETA, PSI, GAMMA_P].into_iter().zip(r) {
            for i in 0..y.len() {
                worst = worst.max((u[f.at(i, c)] - want).abs() / want.abs());
            }
        }
    }
    eprintln!(
        "homogeneous ODEs, rtol {rtol:e}: worst relative difference {worst:.3e}; steps {} (model) and {} (reference)",
        bdf.stats().steps,
        reference.stats().steps
    );
    worst
}

/// The unperturbed scene against an independent integration of the homogeneous ODEs (above).
/// The MSPH operators reproduce `v = y` and uniform fields to round-off, so the two differ by
/// the model run's time-integration error alone: the global error of BDF 2 under a local
/// error control `rtol`, which grows as about `rtol^(2/3)` (measured: 2.9e-7, 1.0e-7, 2.5e-8,
/// 5.3e-9 at rtol 1e-8 to 1e-11, the worst in `theta`). Tolerances: at rtol 1e-9 at most
/// `200 rtol`, and at 1e-10 at least 3 times smaller (`10^(2/3) = 4.6` expected): the
/// difference is the integrator's and converges with its tolerance, not a defect of the model.
#[test]
fn unperturbed_scene_matches_the_homogeneous_odes() {
    let (w9, w10) = (homogeneous_difference(1e-9), homogeneous_difference(1e-10));
    assert!(w9 <= 200.0 * 1e-9, "{w9:e}");
    assert!(w10 <= w9 / 3.0, "{w10:e} against {w9:e}");
}
