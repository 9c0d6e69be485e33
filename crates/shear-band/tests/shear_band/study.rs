//! The finite element reference of Sec. 3.2 (Eq. 3.23 meshes) through the runner, the error
//! measure of Eq. 3.24 over time, and MSPH 442 particles against FE `p = 5`.
//!
//! Measured on this model (`t_ASB` at the default threshold `beta = 10`, FE largest BDF order 3,
//! `rtol = atol = 1e-7`): FE `t_ASB` = 60.419 (p = 3), 60.421 (p = 4), 60.424 (p = 5) us, the
//! paper's 60.55 us for all three; MSPH 442 particles (largest BDF order 2) 60.394 us, 0.030 us before FE p = 5.

use shear_band::run::{run, Method, RunConfig, RunSummary};
use shear_band::study::{eta0, eta_times_us, ETA_FINE_FROM_US, ETA_T_END_US};

fn fe(p: f64, rtol: f64) -> RunSummary {
    let mut c = RunConfig::fe(p).unwrap();
    assert_eq!(c.method, Method::FiniteElement);
    assert_eq!(c.layout.len(), 201);
    c.rtol = rtol;
    c.atol = rtol;
    c.t_end_us = ETA_T_END_US;
    c.snapshot_times_us = eta_times_us();
    let s = run(&c, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "p = {p}: {:?}", s.failure);
    s
}

/// Tolerances, from the measured values above and their spread:
/// - FE `t_ASB` for p = 3, 4, 5 within 0.01 us of each other (measured spread 0.005 us; the
///   tolerance effect between rtol 1e-7 and 1e-9 is 0.0015 us);
/// - `eta_0` over 0-60 us (before the band) below 1e-3 for p = 3 and 4 against p = 5 (measured
///   2.6e-4 and 1.9e-4 at rtol 1e-7), and over 0-61 us below 0.15 (measured 0.093, 0.067: the
///   sup sits on the steep unloading front at 61 us, where a small shift of the front is a
///   large relative error; module docs of `shear_band::study`);
/// - p = 4 closer to p = 5 than p = 3 in both windows (mesh convergence).
#[test]
fn fe_meshes_agree_and_converge() {
    let reference = fe(5.0, 1e-9);
    let runs: Vec<(f64, RunSummary)> = [3.0, 4.0, 5.0].iter().map(|&p| (p, fe(p, 1e-7))).collect();
    let t: Vec<f64> = runs
        .iter()
        .map(|(_, s)| s.t_asb_us.expect("the band initiates by 61 us"))
        .collect();
    let t_ref = reference.t_asb_us.unwrap();
    eprintln!("FE t_ASB p = 3, 4, 5: {t:?} us; p = 5 at rtol 1e-9: {t_ref}");
    let spread =
        t.iter().copied().fold(f64::MIN, f64::max) - t.iter().copied().fold(f64::MAX, f64::min);
    assert!(spread < 0.01, "spread {spread}");
    assert!((t[2] - t_ref).abs() < 0.01);
    let e = |s: &RunSummary, t_max: f64| eta0(&s.snapshots, &reference.snapshots, t_max).unwrap();
    let (e3, e4) = (e(&runs[0].1, ETA_T_END_US), e(&runs[1].1, ETA_T_END_US));
    let (p3, p4) = (
        e(&runs[0].1, ETA_FINE_FROM_US),
        e(&runs[1].1, ETA_FINE_FROM_US),
    );
    eprintln!("eta_0 0-61 us: p3 {e3:?}, p4 {e4:?}; 0-60 us: p3 {p3:?}, p4 {p4:?}");
    assert_eq!(e3.samples, eta_times_us().len());
    assert!(p3.eta0 < 1e-3 && p4.eta0 < 1e-3);
    assert!(e3.eta0 < 0.15 && e4.eta0 < 0.15);
    assert!(e4.eta0 < e3.eta0 && p4.eta0 < p3.eta0);
}

/// The paper's claim, Table 1: 442 particles initiate the band within 0.05 us of FE p = 5
/// (here measured 0.018 us apart with the default, staggered scheme, 0.030 with the paper's
/// collocated one, both at rtol = atol = 1e-7, each with its method's largest BDF order, MSPH
/// 2 and FE 5; both runs stop 0.05 us after t_ASB).
#[test]
fn msph_442_initiates_with_fe_p5() {
    let t_asb = |mut c: RunConfig| {
        c.snapshot_times_us = vec![];
        c.stop_after_asb_us = Some(0.05);
        let s = run(&c, &mut |_| {}).unwrap();
        assert!(s.failure.is_none(), "{:?}", s.failure);
        assert!(
            s.t_reached_us < 60.6,
            "stopped after the band: {}",
            s.t_reached_us
        );
        s.t_asb_us.unwrap()
    };
    let msph = t_asb(RunConfig::paper(442).unwrap());
    let fe = t_asb(RunConfig::fe(5.0).unwrap());
    eprintln!(
        "t_ASB MSPH 442 {msph:.4} us, FE p = 5 {fe:.4} us, difference {:.4}",
        msph - fe
    );
    assert!((msph - fe).abs() < 0.05);
}
