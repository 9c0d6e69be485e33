//! A run that refines its layout around the band: the criterion holds at every snapshot, the
//! output times run on without a gap or a repeat across each refinement, the onset (before
//! the first refinement) is the fixed layout's, the energy balance books the remap, and a
//! resume of a refining run is refused naming why.

use shear_band::config::Refine;
use shear_band::run::{run, run_controlled, RunConfig, RunControl, TimeIntegrator};
use shear_band::ShearBandError;

/// The demo's run (442 particles, Radau, the staggered scheme) to 60.9 us, with and without
/// the refinement (criterion 5 intervals, smallest spacing 2e-6 H).
fn config(refine: bool) -> RunConfig {
    let mut c = RunConfig::paper(442).unwrap();
    c.integrator = TimeIntegrator::Radau;
    c.t_end_us = 60.9;
    c.snapshot_times_us = vec![0.0, 60.5, 60.6, 60.7, 60.8, 60.9];
    c.refine = refine.then_some(Refine {
        peak_intervals: 5.0,
        min_spacing: 2e-6,
    });
    c
}

/// Measured: refinements at 60.466 and 60.5 us (17 and 11 particles added), the peak spanning
/// 6.2 to 9.6 intervals at the snapshots (2.1 to 3.7 on the fixed layout); asserted: at least
/// one refinement, every snapshot from `t_ASB` on resolved, the same onset to the last bit
/// (it comes before the first refinement), the same output times, the energy residual with the
/// remap booked within 1e-3 of the energy exchanged (the fixed layout's 1.8e-4; the remaps
/// change the energy by 5e-7 of 0.05 exchanged), and `gamma_p(0)` at 60.9 us within 10 % of
/// the fixed layout's (the refined centre is what changes it; the 4000-particle layout gives
/// 3 % more than the fixed one there).
#[test]
fn a_refined_run_keeps_the_band_resolved() {
    let fixed = run(&config(false), &mut |_| {}).unwrap();
    let mut times = Vec::new();
    let refined = run(&config(true), &mut |p| times.push(p.t_us)).unwrap();
    assert!(refined.failure.is_none(), "{:?}", refined.failure);
    eprintln!(
        "refinements {:?}, peaks {:?}",
        refined.refinements,
        refined
            .rate_peaks
            .iter()
            .map(|(t, p)| (*t, p.intervals()))
            .collect::<Vec<_>>()
    );
    assert!(!refined.refinements.is_empty());
    assert!(fixed.band_under_resolved_from_us().is_some());
    assert_eq!(refined.band_under_resolved_from_us(), None);
    assert_eq!(refined.t_asb_us, fixed.t_asb_us);
    assert!(refined.particles_final > 442);
    assert_eq!(
        refined.particles_final,
        442 + refined.refinements.iter().map(|r| r.added).sum::<usize>()
    );
    // Every output time once, in order: the history holds as many rows as the fixed run's.
    assert_eq!(refined.history.len(), fixed.history.len());
    assert!(times.windows(2).all(|w| w[1] > w[0]));
    for (a, b) in refined.history.iter().zip(&fixed.history) {
        assert_eq!(a[0], b[0]);
    }
    assert!(refined.remap_energy != 0.0 && refined.remap_energy.abs() < 1e-5);
    assert!(
        refined.conservation_residual.abs() < 1e-3,
        "{}",
        refined.conservation_residual
    );
    let g = |s: &shear_band::run::RunSummary| s.snapshots.last().unwrap().gamma_p[0];
    assert!(
        (g(&refined) / g(&fixed) - 1.0).abs() < 0.1,
        "{} {}",
        g(&refined),
        g(&fixed)
    );
}

/// A refining run does not resume (its checkpoint would not carry the refined layout): the
/// typed refusal names it.
#[test]
fn a_refining_run_does_not_resume() {
    let mut c = config(true);
    let dir = std::env::temp_dir().join(format!("msph-refine-resume-{}", std::process::id()));
    c.out_dir = Some(dir.clone());
    let e = run_controlled(&c, &RunControl::new(None, None, true, None), &mut |_| {}).unwrap_err();
    assert!(
        matches!(e, ShearBandError::NotServed { .. }) && e.to_string().contains("--resume"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
