//! Event location by the Illinois method on the dense output.

use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};

/// `y' = -y`, `y(0) = 1`; events `g0 = y - 0.5` (at `ln 2`) and `g1 = y - 0.25` (at `2 ln 2`).
struct Decay;
impl OdeSystem for Decay {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -y[0];
        Ok(())
    }
    fn num_events(&self) -> usize {
        2
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - 0.5;
        g[1] = y[0] - 0.25;
    }
}

/// A harmonic oscillator `x'' = -x` with event `g = x` (zeros at `π/2 + kπ`), both directions.
struct Oscillator;
impl OdeSystem for Oscillator {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[1];
        f[1] = -y[0];
        Ok(())
    }
    fn num_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
}

/// Event times within the tolerance: with rtol = 1e-10 the solution (and its interpolant) is
/// accurate to ~1e-10 relative, and `|g'| = y = 0.5` at the root, so the root is off by at most
/// ~1e-9; `1e-8` leaves a factor 10 for the accumulated global error.
#[test]
fn decay_events_at_ln2_and_2ln2() {
    let opts = BdfOptions::default()
        .rtol(1e-10)
        .atol(Tolerance::Scalar(1e-12));
    let mut bdf = Bdf::new(Decay, 0.0, &[1.0], opts).unwrap();
    let ln2 = std::f64::consts::LN_2;
    match bdf.advance_to(5.0).unwrap() {
        Advance::Event {
            index,
            t,
            y,
            rising,
        } => {
            assert_eq!(index, 0);
            assert!(!rising);
            assert!((t - ln2).abs() < 1e-8, "t = {t}, error {:e}", t - ln2);
            assert!((y[0] - 0.5).abs() < 1e-8);
        }
        other => panic!("{other:?}"),
    }
    // Continues from the event without reporting it again; the next is g1.
    match bdf.advance_to(5.0).unwrap() {
        Advance::Event { index, t, .. } => {
            assert_eq!(index, 1);
            assert!((t - 2.0 * ln2).abs() < 1e-8, "t = {t}");
        }
        other => panic!("{other:?}"),
    }
    match bdf.advance_to(5.0).unwrap() {
        Advance::Reached { t, y } => {
            assert_eq!(t, 5.0);
            // Global error of a few hundred rtol at most (relative).
            assert!((y[0] - (-5.0f64).exp()).abs() < 1e-8 * (-5.0f64).exp() * 100.0);
        }
        other => panic!("{other:?}"),
    }
}

/// An output time before the root: `Reached` first, then the event.
#[test]
fn output_before_event() {
    let opts = BdfOptions::default()
        .rtol(1e-8)
        .atol(Tolerance::Scalar(1e-10));
    let mut bdf = Bdf::new(Decay, 0.0, &[1.0], opts).unwrap();
    assert!(matches!(bdf.advance_to(0.5).unwrap(), Advance::Reached { t, .. } if t == 0.5));
    assert!(matches!(bdf.advance_to(0.6).unwrap(), Advance::Reached { t, .. } if t == 0.6));
    match bdf.advance_to(1.0).unwrap() {
        // Tolerance 1e-6: rtol 1e-8 with a global error amplification below 100.
        Advance::Event { index: 0, t, .. } => assert!((t - std::f64::consts::LN_2).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
}

/// Zeros of `cos t` at `π/2 + kπ`, alternating direction, each reported once.
#[test]
fn oscillator_zero_crossings() {
    let opts = BdfOptions::default()
        .rtol(1e-9)
        .atol(Tolerance::Scalar(1e-11));
    let mut bdf = Bdf::new(Oscillator, 0.0, &[1.0, 0.0], opts).unwrap();
    let mut found = Vec::new();
    while let Advance::Event { t, rising, .. } = bdf.advance_to(10.0).unwrap() {
        found.push((t, rising));
    }
    assert_eq!(found.len(), 3, "{found:?}");
    for (k, (t, rising)) in found.iter().enumerate() {
        let exact = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI;
        // Global error of the oscillator grows linearly in t: 1e-6 is ~100 rtol times t.
        assert!((t - exact).abs() < 1e-6, "event {k} at {t}, exact {exact}");
        assert_eq!(*rising, k % 2 == 1);
    }
}
