//! The accuracy of the dense output against the step ends, for both methods: Radau's
//! collocation polynomial is of the stage order 3 (the step ends are of order 5), BDF's
//! Nordsieck polynomial of the step's order.

use msph::ode::{Bdf, BdfOptions, Integrator, OdeSystem, Radau, RadauOptions, RhsError, Tolerance};

/// `y' = -y + cos t`, `y(0) = 1`: `y = (cos t + sin t)/2 + exp(-t)/2`.
struct Forced;

impl OdeSystem for Forced {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -y[0] + t.cos();
        Ok(())
    }
}

fn exact(t: f64) -> f64 {
    0.5 * (t.cos() + t.sin()) + 0.5 * (-t).exp()
}

/// Largest error at the step ends and at 9 interior points of each step, over `[0, 10]`.
fn errors(integ: &mut dyn Integrator<System = Forced>) -> (f64, f64) {
    let (mut end, mut inner) = (0.0f64, 0.0f64);
    let mut y = [0.0];
    while integ.t() < 10.0 {
        integ.step().unwrap();
        let (t, h) = (integ.t(), integ.last_step());
        end = end.max((integ.y()[0] - exact(t)).abs());
        for k in 1..10 {
            let s = t - h + h * k as f64 / 10.0;
            integ.interpolate(s, &mut y).unwrap();
            inner = inner.max((y[0] - exact(s)).abs());
        }
    }
    (end, inner)
}

/// Measured at rtol 1e-6 (atol 1e-9): Radau's step ends 2.6e-8, interior 1.5e-6 (56 times);
/// BDF 3.9e-6 both. The bounds leave room for other platforms' round-off and step sequences:
/// the interior error at most 1000 times the step ends' for Radau (order 3 against 5), at
/// most 20 times for BDF (the same order inside and at the ends).
#[test]
fn dense_output_error_against_step_ends() {
    let atol = Tolerance::Scalar(1e-9);
    let mut bdf = Bdf::new(
        Forced,
        0.0,
        &[1.0],
        BdfOptions::with_tolerances(1e-6, atol.clone()),
    )
    .unwrap();
    let mut radau = Radau::new(
        Forced,
        0.0,
        &[1.0],
        RadauOptions::with_tolerances(1e-6, atol),
    )
    .unwrap();
    let (be, bi) = errors(&mut bdf);
    let (re, ri) = errors(&mut radau);
    eprintln!("bdf: step ends {be:.1e}, interior {bi:.1e} ({:.0}x); radau: step ends {re:.1e}, interior {ri:.1e} ({:.0}x)", bi / be, ri / re);
    assert!(ri <= 1000.0 * re && bi <= 20.0 * be);
    // Both stay within 10 rtol of the solution (|y| ~ 1) everywhere.
    assert!(ri < 1e-5 && bi < 1e-5);
}
