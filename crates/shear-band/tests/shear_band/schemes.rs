//! The schemes after the collapse ([`Scheme`]): the dissipative one removes the odd-even
//! velocity mode of the collocated pair on the 442 layout, only removes energy, and keeps the
//! elastic part free of growing modes.

use msph::audit::AuditOptions;
use shear_band::energy::quadrature_weights;
use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, Scheme, ShearBand, ShearOperators, S, V};
use shear_band::run::{run, RunConfig, CORE_Y};
use shear_band::scheme::odd_even_rms;
use shear_band::{InitialConditions, Material};

/// The dissipation's power is negative on states with rough velocity and stress deviations
/// of every size (`<f, Q f>_M <= 0`; the boundary term `eps Q_v y` vanishes to round-off
/// because the Laplacian reproduces `v = y`), and zero (below 1e-12) on the homogeneous state.
#[test]
fn dissipation_only_removes_energy() {
    let y = paper_layout(442).unwrap();
    let disc = Discretisation {
        scheme: Scheme::Dissipative {
            strength: 1e-2,
            order: 4,
        },
        ..Discretisation::default()
    };
    let model = ShearBand::new(&y, Material::paper(), &disc).unwrap();
    let w = quadrature_weights(&model).unwrap();
    let mut u = model.initial_state(&InitialConditions::default());
    let mut state = 99u64;
    for k in 0..5 {
        for i in 1..y.len() - 1 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            u[model.fields().at(i, V)] += r * 10f64.powi(k - 2);
            u[model.fields().at(i, S)] += 0.1 * r * (7.0 * y[i]).sin();
        }
        let p = model.dissipation_power(&w, &u);
        assert!(p < 0.0, "a rough state must lose energy: {p:e}");
    }
    // The homogeneous state loses nothing: the Laplacian reproduces v = y and s uniform.
    let h = model.initial_state(&InitialConditions::homogeneous());
    let p0 = model.dissipation_power(&w, &h);
    assert!(p0.abs() < 1e-12, "{p0:e}");
}

/// The elastic part with the default dissipation has no growing mode (spectral abscissa
/// within 1e-8 of the radius: round-off of the dense solve, see
/// [`msph::audit::AuditReport::has_growing_mode`]), and its numerical abscissa in the energy
/// norm is below the collocated pair's (measured 5.0e5 against 6.8e5; the remaining growth is
/// the consistency term's diagonal at the grading change, which the hyperviscosity does not
/// address).
#[test]
fn dissipative_elastic_part_has_no_growing_mode() {
    let y = paper_layout(442).unwrap();
    let m = Material::paper();
    let w = ShearOperators::elastic_energy_weights(&y, &m).unwrap();
    let audit = |scheme| {
        let disc = Discretisation {
            scheme,
            ..Discretisation::default()
        };
        ShearOperators::new(&y, &disc)
            .unwrap()
            .elastic_audit(&m, AuditOptions::with_weights(w.clone()))
            .unwrap()
    };
    let col = audit(Scheme::Collocated);
    let dis = audit(Scheme::dissipative());
    eprintln!("collocated {col:?}\ndissipative {dis:?}");
    assert!(!col.has_growing_mode(1e-8) && !dis.has_growing_mode(1e-8));
    assert!(dis.numerical_abscissa < col.numerical_abscissa);
}

/// The whole 442 run to 61.5 us with the default (dissipative) scheme: the odd-even RMS of
/// `v` in the core at 61.5 us is at most 0.3 (measured 0.17; collocated 6.2), the energy
/// balance with the dissipation's share closes to 1e-3 of the energy exchanged (measured
/// 3.7e-4), the dissipation removed energy, and t_ASB is the collocated scheme's within
/// 0.002 us (measured 60.3932 against 60.3929: the dissipation acts after the collapse).
#[test]
fn dissipative_run_through_the_collapse() {
    let config = RunConfig::paper(442).unwrap();
    assert_eq!(
        config.method.discretisation().unwrap().scheme,
        Scheme::dissipative()
    );
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    let snap = s
        .snapshots
        .iter()
        .find(|x| (x.t_us() - 61.5).abs() < 1e-6)
        .unwrap();
    let rms = odd_even_rms(snap, CORE_Y);
    let e = &s.energy;
    eprintln!(
        "odd-even RMS {rms}, energy residual {:e}, dissipated {:e}, t_ASB {:?}",
        e.relative_residual(),
        e.dissipated,
        s.t_asb_us
    );
    assert!(rms <= 0.3, "{rms}");
    assert!(e.relative_residual().abs() <= 1e-3);
    assert!(e.dissipated < 0.0);
    assert!((s.t_asb_us.unwrap() - 60.3929).abs() < 2e-3);
}
