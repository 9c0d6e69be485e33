//! Without the temperature perturbation of Eq. 3.19 the solution must stay homogeneous
//! to within round-off and the solver tolerance (the equations have no other source of
//! spatial variation):
//! the MSPH operators reproduce the linear velocity `v = y` and constant `s`, `theta` exactly
//! up to round-off, so only round-off in the operator weights (amplified by `1 / rho` and
//! `1 / Delta`) can break the symmetry between particles.

use msph::ode::{Bdf, BdfOptions, Tolerance};
use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, ShearBand, S, THETA};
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
    let opts = BdfOptions {
        rtol: 1e-7,
        atol: Tolerance::Scalar(1e-7),
        max_order: 2,
        ..BdfOptions::default()
    };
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
