//! The paper's 442-particle run (Eq. 3.25, Table 1, its collocated scheme) through the band
//! initiation.
//!
//! The paper reports t_ASB = 60.56 us for 442 particles (FE reference 60.55 us). This model
//! gives 60.394 us at rtol = atol = 1e-7 (60.397 at 1e-8), and the value converges *upwards*
//! with refinement to about 60.41 us (198: 60.357, 267: 60.375, 354: 60.390, 442: 60.394, an
//! 883-particle layout with half the spacings: 60.407), insensitive to the boundary volumes
//! (-0.001 us), the kernel (exponential: -0.015 us) and h = 1.0 or 2.0 Delta (+0.006,
//! -0.014 us): a gap of about -0.15 us to the paper that the discretisation does not explain.
//! The test asserts what the model reaches, not the paper's 0.1 us window.
//!
//! It stops at 60.7 us. The run through the collapse to 61.5 us (about 6200 steps with the
//! default `ElasticPair::AdjointConsistent`, over a million with `ElasticPair::Msph`) is
//! asserted in `tests/shear_band/elastic_pair.rs`.

use shear_band::run::{run, RunConfig};

/// Tolerances: t_ASB within 0.02 us of the 60.394 us this model reaches (the tolerance
/// sensitivity is 0.004 us between 1e-7 and 1e-8, the spread over kernels and h factors
/// 0.02 us); the onset thresholds ordered (a steeper threshold is crossed later); the stress at
/// y = 0 collapsed below half its initial value by 60.7 us.
#[test]
fn paper_442_initiates_the_band() {
    let mut config = RunConfig::paper(442).unwrap();
    // The paper's collocated scheme (the default, staggered one: `tests/shear_band/schemes.rs`).
    config.discretisation_mut().unwrap().scheme = shear_band::model::Scheme::Collocated;
    config.t_end_us = 60.7;
    config.snapshot_times_us = vec![60.5, 60.7];
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    let t = s.t_asb_us.expect("the band initiates before 60.7 us");
    eprintln!(
        "t_ASB = {t:.4} us (paper 60.56); onsets {:?}; steps {}, wall {:.2} s",
        s.onsets
            .iter()
            .map(|o| (o.beta, o.t_us))
            .collect::<Vec<_>>(),
        s.work.steps,
        s.wall_s
    );
    assert!((t - 60.394).abs() < 0.02, "t_ASB = {t}");
    let times: Vec<f64> = s.onsets.iter().filter_map(|o| o.t_us).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
    let last = s.history.last().unwrap();
    let first = s.history.first().unwrap();
    assert!(last[1] < 0.5 * first[1], "s(0) = {} at 60.7 us", last[1]);
}
