//! The energy balance of the shear band ([`shear_band::energy`]): `E(t) - E(0)` against
//! the work done at `y = 1`, before localisation (to 20 us, the homogeneous-like loading with
//! the elastic transient of the initial state).
//!
//! What was measured (relative residual = residual / energy exchanged, at 20 us):
//! 198 particles 9.412e-4 (rtol 1e-5), 9.464e-4 (1e-7), 9.466e-4 (1e-9); 442 particles
//! 1.239e-4 (1e-7). So the residual is the spatial discretisation's: it falls by 7.6 from 198
//! to 442 particles (the smallest spacing halves, the coarse one falls by 2.2) and changes by
//! 2e-7 from rtol 1e-7 to 1e-9; halving the output interval of the trapezoidal rule in time
//! (0.1 us to 0.05 us) changes it by 1.2e-7. The tolerances below leave a factor of 2 to 50
//! around those.

use shear_band::run::{run, RunConfig, RunSummary};

fn run_to(particles: usize, t_end_us: f64, rtol: f64, history_us: f64) -> RunSummary {
    let mut c = RunConfig::paper(particles).unwrap();
    c.t_end_us = t_end_us;
    c.rtol = rtol;
    c.atol = rtol;
    c.history_interval_us = history_us;
    c.snapshot_times_us = vec![];
    let s = run(&c, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    s
}

/// The residual relative to the energy exchanged: below 2e-3 at 198 particles and below 3e-4
/// at 442 (spatial); the integrator's share (rtol 1e-7 against 1e-9) below 1e-5; the time
/// quadrature's share (output interval 0.1 us against 0.05 us) below 1e-6 (measured: see the
/// printout); and the residual falls by more than 3 from 198 to 442 particles.
#[test]
fn energy_balance_before_localisation() {
    let r198 = run_to(198, 20.0, 1e-7, 0.1);
    let r198_tight = run_to(198, 20.0, 1e-9, 0.1);
    let r198_fine_t = run_to(198, 20.0, 1e-7, 0.05);
    let r442 = run_to(442, 20.0, 1e-7, 0.1);
    let (a, b, c, d) = (
        r198.conservation_residual,
        r198_tight.conservation_residual,
        r198_fine_t.conservation_residual,
        r442.conservation_residual,
    );
    eprintln!(
        "relative residual at 20 us: 198 rtol 1e-7 {a:.4e}, rtol 1e-9 {b:.4e}, output 0.05 us {c:.4e}; 442 {d:.4e}; exchanged {:.4e}",
        r198.energy.exchanged
    );
    // The energy exchanged is the boundary work: s ~ 1 over t = 0.01 (20 us).
    assert!((r198.energy.exchanged - 0.0163).abs() < 1e-3);
    assert!(a.abs() < 2e-3, "{a}");
    assert!(d.abs() < 3e-4, "{d}");
    assert!((a - b).abs() < 1e-5, "integrator share {}", a - b);
    assert!((a - c).abs() < 1e-6, "time quadrature share {}", a - c);
    assert!(a.abs() > 3.0 * d.abs(), "{a} vs {d}");
}
