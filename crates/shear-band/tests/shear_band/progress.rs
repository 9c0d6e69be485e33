//! The rate a run advances at: steps per second, simulated time per wall second, the time
//! left, and one warning when the simulated-time rate collapses (as after localisation, where
//! a run to 70 us took 196k steps and about 105 s with nothing said).

use shear_band::run::RateMonitor;

/// A run advancing 30 us per wall second for 3 s (the approach to the band), then 0.1 us per
/// second (300 times slower): the rates follow the window, the time left is the remaining
/// simulated time at the current rate, and the collapse is reported once.
#[test]
fn rate_collapse_is_reported_once() {
    let mut m = RateMonitor::new();
    let mut collapses = Vec::new();
    let mut last = None;
    for k in 0..=60 {
        let wall = 0.1 * k as f64;
        let (t_us, steps) = if wall <= 3.0 {
            (30.0 * wall, (1000.0 * wall) as usize)
        } else {
            (
                90.0 + 0.1 * (wall - 3.0),
                3000 + (5000.0 * (wall - 3.0)) as usize,
            )
        };
        let r = m.update(wall, t_us, steps, 100.0);
        if let Some(f) = r.collapsed_by {
            collapses.push((wall, f));
        }
        if (wall - 2.0).abs() < 1e-9 {
            // Inside the fast phase: 30 us/s, 1000 steps/s, (100 - 60) / 30 s left.
            assert!((r.us_per_s - 30.0).abs() < 1e-9, "{r:?}");
            assert!((r.steps_per_s - 1000.0).abs() < 1.0, "{r:?}");
            assert!((r.eta_s.unwrap() - 40.0 / 30.0).abs() < 1e-9, "{r:?}");
        }
        last = Some(r);
    }
    let r = last.unwrap();
    assert!((r.us_per_s - 0.1).abs() < 1e-9, "{r:?}");
    assert!((r.us_per_step - 0.1 / 5000.0).abs() < 1e-9, "{r:?}");
    assert_eq!(collapses.len(), 1, "{collapses:?}");
    assert!(collapses[0].1 > 100.0, "{collapses:?}");
}

/// A run that slows down by less than the threshold (the 442-particle demo slows by about 30
/// at the collapse) is not warned about.
#[test]
fn a_moderate_slowdown_is_not_a_collapse() {
    let mut m = RateMonitor::new();
    for k in 0..=60 {
        let wall = 0.1 * k as f64;
        let t_us = if wall <= 3.0 {
            30.0 * wall
        } else {
            90.0 + (wall - 3.0)
        };
        assert!(m.update(wall, t_us, k, 100.0).collapsed_by.is_none());
    }
}
