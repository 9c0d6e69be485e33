//! The analytic Jacobian of the ASB model against central finite differences.

use super::small_layout;
use msph::neighbours::PairSmoothing;
use shear_band::model::{Discretisation, Face, Physics, Scheme, ShearBand, S, THETA};
use shear_band::{InitialConditions, Material, ShearBandError};

/// A state off the initial manifold: the Eq. 3.19 state with smooth variations of every field,
/// a particle deforming elastically (|s| < Y) and one at negative stress (the odd flow rule).
fn perturbed_state(model: &ShearBand) -> Vec<f64> {
    let mut u = model.initial_state(&InitialConditions::default());
    let f = *model.fields();
    let change = [
        |x: f64, y: f64| x + 0.3 * (7.0 * y).sin(),
        |x: f64, y: f64| x * (1.0 + 0.004 * (5.0 * y).cos()),
        |x: f64, y: f64| x + 0.2 * y * y,
        |x: f64, y: f64| x + 0.05 * y,
        |_: f64, y: f64| 0.1 * y,
    ];
    for (i, &y) in model.positions().iter().enumerate() {
        for (c, g) in change.iter().enumerate() {
            if let Some(k) = f.index(i, c) {
                u[k] = g(u[k], y);
            }
        }
    }
    u[f.at(5, S)] *= 0.9; // elastic
    u[f.at(12, S)] *= -1.002; // plastic at negative stress
    u
}

fn rhs(model: &mut ShearBand, u: &[f64]) -> Vec<f64> {
    let mut f = vec![0.0; u.len()];
    model.rhs_into(u, &mut f).unwrap();
    f
}

/// Every column by central differences with step `1e-7 max(|u_j|, 1e-2)`. Truncation error
/// `O(step^2 f''')`: the flow rule has `1/m = 40`, so relative to the entry it is about
/// `(40 x 1e-7)^2 ~ 1e-11`; round-off is `eps |f| / step ~ 1e-9` relative to the row scale.
/// Tolerance: `1e-6` times (the entry plus the largest entry of its row). Checked for the
/// full model and for each reduced one (no conduction, no hardening, the elastic pair, a
/// held face), whose patterns hold only their own fields, and for the staggered scheme (its
/// velocity held at `y = 1` only).
#[test]
fn analytic_jacobian_matches_finite_differences() {
    let strong = Scheme::Dissipative {
        strength: 1e-2,
        order: 4,
    };
    let paper = Material::paper();
    let adiabatic = Material {
        kappa: 0.0,
        ..paper
    };
    let soft = Material { n: 0.0, ..paper };
    let full = Physics::full();
    let held = full.with_face(Face::Held(0.1003));
    for (pair, scheme, material, physics, per_particle) in [
        (PairSmoothing::Gather, Scheme::Collocated, paper, full, 5),
        (PairSmoothing::Mean, Scheme::Collocated, paper, full, 5),
        (PairSmoothing::Mean, strong, paper, full, 5),
        (
            PairSmoothing::Mean,
            strong,
            adiabatic,
            Physics::of(&adiabatic),
            5,
        ),
        (PairSmoothing::Mean, strong, soft, Physics::of(&soft), 4),
        (PairSmoothing::Mean, strong, paper, Physics::elastic(), 2),
        (PairSmoothing::Mean, Scheme::Collocated, paper, held, 5),
        (PairSmoothing::Mean, Scheme::staggered(), paper, full, 5),
        (PairSmoothing::Mean, Scheme::staggered(), paper, held, 5),
    ] {
        let disc = Discretisation {
            pair,
            scheme,
            ..Discretisation::default()
        };
        let mut model = ShearBand::with_physics(&small_layout(), material, &disc, physics).unwrap();
        assert_eq!(model.fields().per_particle(), per_particle);
        assert_eq!(
            model.operators().lap.is_some(),
            physics.plasticity && physics.conduction && material.kappa > 0.0
        );
        let u = perturbed_state(&model);
        let n = u.len();
        let pattern = model.pattern().clone();
        let mut values = vec![0.0; pattern.nnz()];
        model.jacobian_values(&u, &mut values).unwrap();
        let mut fd = vec![vec![0.0; n]; n];
        for j in 0..n {
            let step = 1e-7 * u[j].abs().max(1e-2);
            let mut up = u.clone();
            up[j] += step;
            let mut um = u.clone();
            um[j] -= step;
            let (fp, fm) = (rhs(&mut model, &up), rhs(&mut model, &um));
            for i in 0..n {
                fd[i][j] = (fp[i] - fm[i]) / (2.0 * step);
            }
        }
        for (i, row) in fd.iter().enumerate() {
            let scale = row.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
            for (j, &want) in row.iter().enumerate() {
                let got = pattern.find(i, j).map_or(0.0, |k| values[k]);
                if pattern.find(i, j).is_none() {
                    assert!(
                        want.abs() <= 1e-9 * scale.max(1.0),
                        "{pair:?}: entry ({i}, {j}) = {want} is missing from the pattern"
                    );
                }
                let tol = 1e-6 * (want.abs() + scale);
                assert!(
                    (got - want).abs() <= tol,
                    "{pair:?}: J[{i}][{j}] analytic {got} vs fd {want} (tol {tol})"
                );
            }
        }
    }
}

/// The pattern is banded in the interleaved layout: the half bandwidth is at most five times
/// the largest neighbour offset plus four (twice the offset with the hyperviscosity, whose
/// stencil is that of two Laplacians).
#[test]
fn pattern_is_banded() {
    let model = ShearBand::new(
        &small_layout(),
        Material::paper(),
        &Discretisation::default(),
    )
    .unwrap();
    let p = model.pattern();
    let band = (0..p.nrows())
        .flat_map(|i| p.row(i).iter().map(move |&j| i.abs_diff(j)))
        .max()
        .unwrap();
    let reach = (0..model.particles())
        .flat_map(|i| {
            model
                .operators()
                .ds
                .matrix
                .pattern()
                .row(i)
                .iter()
                .map(move |&j| i.abs_diff(j))
        })
        .max()
        .unwrap();
    let nc = model.fields().per_particle();
    assert!(band < nc * 2 * reach + nc, "{band} vs reach {reach}");
}

/// A vanishing flow stress is a typed error naming the particle, not a NaN.
#[test]
fn vanishing_flow_stress_names_the_particle() {
    let mut model = ShearBand::new(
        &small_layout(),
        Material::paper(),
        &Discretisation::default(),
    )
    .unwrap();
    let mut u = model.initial_state(&InitialConditions::default());
    let k = model.fields().at(7, THETA);
    u[k] = 1.0 / 0.4973 + 1e-3;
    let mut f = vec![0.0; u.len()];
    match model.rhs_into(&u, &mut f) {
        Err(ShearBandError::FlowStressVanished { particle, .. }) => assert_eq!(particle, 7),
        other => panic!("expected FlowStressVanished, got {other:?}"),
    }
    // Just below 1/a the flow stress is tiny but positive: the rate overflows, typed too.
    u[k] = 1.0 / 0.4973 - 1e-9;
    assert!(matches!(
        model.rhs_into(&u, &mut f),
        Err(ShearBandError::FlowRateOverflow { particle: 7, .. })
    ));
}

/// Bad input is refused with typed errors.
#[test]
fn bad_input_is_typed() {
    let y = small_layout();
    let disc = Discretisation {
        kernel: "nope".into(),
        ..Discretisation::default()
    };
    assert!(matches!(
        ShearBand::new(&y, Material::paper(), &disc),
        Err(ShearBandError::UnknownKernel { .. })
    ));
    let mut bad = y.clone();
    bad[3] = bad[2];
    assert!(matches!(
        ShearBand::new(&bad, Material::paper(), &Discretisation::default()),
        Err(ShearBandError::BadLayout { particle: 3, .. })
    ));
    let m = Material {
        rho: -1.0,
        ..Material::paper()
    };
    assert!(matches!(
        ShearBand::new(&y, m, &Discretisation::default()),
        Err(ShearBandError::BadParameter { name: "rho", .. })
    ));
}
