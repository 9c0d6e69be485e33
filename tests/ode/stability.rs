//! Stability limit detection on a problem with eigenvalues on the imaginary axis.

use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Stats, Tolerance};

/// `x' = -ω (y - cos t) - sin t`, `y' = ω (x - sin t) + cos t`: solution `(sin t, cos t)`,
/// eigenvalues `±iω`. The fast mode is not excited but BDF3-5 amplify it for moderate `hω`.
struct Rotor {
    w: f64,
}
impl OdeSystem for Rotor {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let (dx, dy) = (y[0] - t.sin(), y[1] - t.cos());
        f[0] = -self.w * dy + t.cos();
        f[1] = self.w * dx - t.sin();
        Ok(())
    }
}

fn run(stald: bool) -> (f64, Stats) {
    let opts = BdfOptions::default()
        .rtol(1e-3)
        .atol(Tolerance::Scalar(1e-5))
        .stability_limit_detection(stald);
    let mut bdf = Bdf::new(Rotor { w: 1000.0 }, 0.0, &[0.0, 1.0], opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(50.0).unwrap() else {
        panic!("no events")
    };
    let err = (y[0] - 50f64.sin()).abs().max((y[1] - 50f64.cos()).abs());
    (err, bdf.stats().clone())
}

/// With detection the order is reduced and the run is both cheaper and accurate; the error
/// bound 1e-2 is ten times rtol (global error over 8 periods of the solution). Without it, BDF5
/// is held back by the unstable fast mode (measured: ~63 000 steps, error 2e-2).
#[test]
fn detection_reduces_order_on_imaginary_axis_eigenvalues() {
    let (err_on, on) = run(true);
    let (err_off, off) = run(false);
    assert!(on.stability_order_reductions > 0);
    assert_eq!(off.stability_order_reductions, 0);
    assert!(err_on < 1e-2, "error with detection {err_on:e}");
    assert!(
        on.steps * 10 < off.steps,
        "steps with {} without {}",
        on.steps,
        off.steps
    );
    assert!(err_on < err_off);
}
