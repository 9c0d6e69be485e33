//! The elastic derivative pair of the ASB model ([`ElasticPair`]) on the graded 442-particle
//! layout of Eq. 3.25: energy conservation of the elastic part, consistency of `v_y`, and the
//! cost of the run through the collapse to 61.5 us.
//!
//! In the energy coordinates `a_i = sqrt(rho V_i) v_i` (free velocities), `b_i = sqrt(V_i /
//! mu) s_i` (`V` the cells of `[0, 1]`, half cells at the planes) the linearised elastic part
//! `v' = s_y / rho`, `s' = mu v_y` is a matrix `A`; the discrete energy
//! `sum V_i (rho v_i^2 + s_i^2 / mu) / 2 = |(a, b)|^2 / 2` changes at the rate `(a, b)^T
//! (A + A^T) / 2 (a, b)`, whose largest value over unit vectors (the numerical abscissa) bounds
//! the transient growth.

use msph::audit::{audit, AuditMode, AuditOptions};
use msph::cloud::volumes_1d;
use msph::sparse::{CsrMatrix, SparsityPattern};
use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, ElasticPair, ShearOperators};
use shear_band::run::{run, RunConfig};
use shear_band::Material;
use std::f64::consts::PI;
use std::sync::Arc;

fn operators(pair: ElasticPair) -> (Vec<f64>, ShearOperators) {
    let y = paper_layout(442).unwrap();
    // The collocated pair (the paper's scheme; the staggered one's: tests/shear_band/staggered.rs).
    let disc = Discretisation {
        elastic_pair: pair,
        scheme: shear_band::model::Scheme::Collocated,
        ..Discretisation::default()
    };
    let ops = ShearOperators::new(&y, &disc).unwrap();
    (y, ops)
}

/// `A` in the energy coordinates (module docs); the held velocities at `y = 0, 1` drop out.
fn energy_matrix(y: &[f64], ops: &ShearOperators) -> CsrMatrix {
    let n = y.len();
    let m = Material::paper();
    let vol = volumes_1d(y, 0.0, 1.0).unwrap();
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); 2 * n];
    for i in 1..n - 1 {
        let (c, w) = ops.ds.matrix.row(i);
        for (&j, &w) in c.iter().zip(w) {
            rows[i].push((n + j, (vol[i] / m.rho).sqrt() * w * (m.mu / vol[j]).sqrt()));
        }
    }
    for i in 0..n {
        let (c, w) = ops.dv.matrix.row(i);
        for (&j, &w) in c.iter().zip(w) {
            if j != 0 && j != n - 1 {
                rows[n + i].push((j, (vol[i] * m.mu).sqrt() * w / (m.rho * vol[j]).sqrt()));
            }
        }
    }
    for r in &mut rows {
        r.sort_by_key(|e| e.0);
    }
    let values = rows.iter().flatten().map(|e| e.1).collect();
    let cols = rows.iter().map(|r| r.iter().map(|e| e.0).collect());
    CsrMatrix::new(
        Arc::new(SparsityPattern::from_rows(2 * n, cols).unwrap()),
        values,
    )
}

/// `|A + A^T|_F / |A|_F`.
fn skew_defect(a: &CsrMatrix) -> f64 {
    let (mut sym, mut all) = (0.0, 0.0);
    for i in 0..a.nrows() {
        let (c, w) = a.row(i);
        for (&j, &v) in c.iter().zip(w) {
            all += v * v;
            sym += (v + a.get(j, i)).powi(2);
        }
        // Entries of A^T where A has none: (A + A^T)_ij = A_ji.
        for j in 0..a.nrows() {
            if !c.contains(&j) {
                sym += a.get(j, i).powi(2);
            }
        }
    }
    (sym / all).sqrt()
}

/// The numerical abscissa `lambda_max((A + A^T) / 2)` (msph's audit, dense: exact to round-off).
fn numerical_abscissa(a: &CsrMatrix) -> f64 {
    let mut opts = AuditOptions::default();
    opts.mode = AuditMode::Dense;
    audit(a, &opts).unwrap().numerical_abscissa
}

/// [`ElasticPair::Adjoint`] is skew-adjoint in the energy inner product: `|A + A^T| <= 1e-13
/// |A|` (measured 8e-17: round-off), so the elastic part conserves the discrete energy
/// exactly. The MSPH pair is not (measured `|A + A^T| / |A|` = 3.5e-2, numerical abscissa
/// 5.2e6); the consistent adjoint lies between (2.2e-3, abscissa 6.8e5, its diagonal term at
/// the grading change near `y = 0.003`). Asserted: Adjoint round-off, AdjointConsistent at
/// least 5 times below Msph.
#[test]
fn adjoint_pair_conserves_the_elastic_energy() {
    let mut abscissa = Vec::new();
    for pair in [
        ElasticPair::Msph,
        ElasticPair::Adjoint,
        ElasticPair::AdjointConsistent,
    ] {
        let (y, ops) = operators(pair);
        let a = energy_matrix(&y, &ops);
        let skew_defect = skew_defect(&a);
        let w = numerical_abscissa(&a);
        eprintln!("{pair:?}: |A + A^T| / |A| = {skew_defect:.3e}, numerical abscissa {w:.3e}");
        if pair == ElasticPair::Adjoint {
            assert!(skew_defect < 1e-13, "{skew_defect:e}");
        }
        abscissa.push(w);
    }
    assert!(abscissa[1].abs() < 1e-6 * abscissa[0], "{abscissa:?}");
    assert!(abscissa[2] < 0.2 * abscissa[0], "{abscissa:?}");
}

/// `v_y` on admissible smooth fields `v = y + 0.1 sin(2 pi k y)` (odd at 0, odd about 1 at 1)
/// and on the homogeneous `v = y`. Measured max errors for k = 1: Msph 1.8e-4, Adjoint 1.0
/// (at the grading change near y = 0.003), AdjointConsistent 1.8e-2 (against a derivative up
/// to 1.63). `v = y` is exact (offset) for both adjoints.
#[test]
fn velocity_derivative_is_consistent() {
    for (pair, tol) in [
        (ElasticPair::Msph, 1e-3),
        (ElasticPair::AdjointConsistent, 3e-2),
    ] {
        let (y, ops) = operators(pair);
        let lin = ops.dv.apply(&y);
        let e_lin = lin.iter().map(|d| (d - 1.0).abs()).fold(0.0, f64::max);
        assert!(e_lin < 1e-9, "{pair:?}: v = y, error {e_lin:e}");
        let v: Vec<f64> = y.iter().map(|&x| x + 0.1 * (2.0 * PI * x).sin()).collect();
        let dv = ops.dv.apply(&v);
        let err = y
            .iter()
            .zip(&dv)
            .map(|(&x, d)| (d - 1.0 - 0.2 * PI * (2.0 * PI * x).cos()).abs())
            .fold(0.0, f64::max);
        eprintln!("{pair:?}: max error of v_y {err:.3e}");
        assert!(err < tol, "{pair:?}: {err:e}");
    }
}

/// The paper's whole 442-particle run to 61.5 us (its collocated scheme, BDF) with the
/// default pair (its steps and t_ASB: the results table of the crate's README); with [`ElasticPair::Msph`] the same run needs ~1.15 million steps. Asserted:
/// reaches 61.5 us in under 20 000 steps, t_ASB within 0.02 us of 60.394 us, the mid-jump
/// unloading front within 5 % of sqrt(mu/rho).
#[test]
fn paper_442_runs_through_the_collapse_within_a_step_budget() {
    let mut config = RunConfig::paper(442).unwrap();
    config.discretisation_mut().unwrap().scheme = shear_band::model::Scheme::Collocated;
    assert_eq!(
        config.method.discretisation().unwrap().elastic_pair,
        ElasticPair::AdjointConsistent
    );
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    eprintln!(
        "steps {}, wall {:.2} s, t_ASB {:?}, front speed (mid) {:?}",
        s.work.steps,
        s.wall_s,
        s.t_asb_us,
        s.wave_mid.as_ref().map(|w| w.speed)
    );
    assert!((s.t_reached_us - 61.5).abs() < 1e-6, "{}", s.t_reached_us);
    assert!(s.work.steps < 20_000, "{} steps", s.work.steps);
    let t = s.t_asb_us.unwrap();
    assert!((t - 60.394).abs() < 0.02, "t_ASB = {t}");
    let c = Material::paper().wave_speed();
    let mid = s.wave_mid.as_ref().unwrap().speed;
    assert!((mid / c - 1.0).abs() < 0.05, "mid-jump front speed {mid}");
    // The leading edge (the arrival of the stress rate -10 mu, the t_ASB criterion): measured
    // 2508, 1.4 % above C, the excess falling with the far-field spacing (2607 at 198
    // particles; a numerical foot of the front, see README); 2 % leaves room for the solver
    // tolerance. At -30 mu (a third of the front's steepest rate) it reads 2478, within 1 %.
    let lead = s.wave_speed.as_ref().unwrap().speed;
    assert!((lead / c - 1.0).abs() < 0.02, "leading edge speed {lead}");
    assert!(
        lead > mid,
        "the leading edge {lead} runs ahead of the mid-jump {mid}"
    );
    let at30 = s
        .wave_speeds
        .iter()
        .find(|w| w.0 == 30.0)
        .unwrap()
        .1
        .unwrap();
    assert!(
        (at30 / c - 1.0).abs() < 0.01,
        "front speed at -30 mu {at30}"
    );
    // Gauges at y = 0.3-0.5: Delta v agrees with Delta s / (rho C) to the change of the
    // left-going characteristic variable (measured 2.7 %); 5 % is the 10 % halved.
    let j = s.jumps.as_ref().unwrap();
    let predicted = s.delta_v_predicted.unwrap();
    assert!(
        (j.delta_v / predicted - 1.0).abs() < 0.05,
        "{j:?} vs {predicted}"
    );
    assert!(j.gauges >= 10, "{j:?}");
    // ... and that change is the one the characteristics of the state at 60.5 us bring
    // (measured -0.0474 against -0.0468): within 10 % of itself.
    assert!(
        (j.delta_w_minus_predicted / j.delta_w_minus - 1.0).abs() < 0.1,
        "{j:?}"
    );
}
