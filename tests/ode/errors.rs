//! Failures are typed errors, reported promptly: never a panic or an endless loop.

use msph::ode::{Advance, Bdf, BdfOptions, OdeError, OdeSystem, RhsError, Tolerance};

/// `y' = -y` for `t < 1`, NaN beyond.
struct NanAfterOne;
impl OdeSystem for NanAfterOne {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = if t > 1.0 { f64::NAN } else { -y[0] };
        Ok(())
    }
}

/// `y' = -y` for `t < 1`; refuses the state beyond.
struct RefuseAfterOne;
impl OdeSystem for RefuseAfterOne {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        if t > 1.0 {
            return Err(RhsError::new("temperature out of table range").with_component(0));
        }
        f[0] = -y[0];
        Ok(())
    }
}

/// `y' = y^2`, `y(0) = 1`: `y = 1/(1 - t)` blows up at `t = 1`.
struct BlowUp;
impl OdeSystem for BlowUp {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[0] * y[0];
        Ok(())
    }
}

/// Fast oscillation: many steps needed.
struct Oscillator;
impl OdeSystem for Oscillator {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = 100.0 * y[1];
        f[1] = -100.0 * y[0];
        Ok(())
    }
}

fn opts() -> BdfOptions {
    BdfOptions {
        rtol: 1e-6,
        atol: Tolerance::Scalar(1e-9),
        ..Default::default()
    }
}

#[test]
fn nan_rhs_gives_non_finite_error() {
    let mut bdf = Bdf::new(NanAfterOne, 0.0, &[1.0], opts()).unwrap();
    match bdf.advance_to(2.0) {
        Err(OdeError::NonFiniteRhs { t, component, .. }) => {
            // The integrator got to t = 1 (within the last step's reach) and named the component.
            assert!(t > 0.9 && t <= 1.0 + 1e-6, "t = {t}");
            assert_eq!(component, Some(0));
        }
        other => panic!("expected NonFiniteRhs, got {other:?}"),
    }
    assert!(bdf.stats().steps < 10_000);
}

#[test]
fn refused_rhs_gives_rhs_refused() {
    let mut bdf = Bdf::new(RefuseAfterOne, 0.0, &[1.0], opts()).unwrap();
    match bdf.advance_to(2.0) {
        Err(e @ OdeError::RhsRefused { .. }) => {
            let OdeError::RhsRefused {
                component,
                ref message,
                t,
                ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(component, Some(0));
            assert!(message.contains("table"));
            assert!(t <= 1.0 + 1e-6);
            assert!(e.to_string().contains("refused"));
        }
        other => panic!("expected RhsRefused, got {other:?}"),
    }
}

#[test]
fn too_many_steps() {
    let o = BdfOptions {
        max_steps: 50,
        ..opts()
    };
    let mut bdf = Bdf::new(Oscillator, 0.0, &[1.0, 0.0], o).unwrap();
    match bdf.advance_to(100.0) {
        Err(OdeError::TooManySteps {
            max_steps, worst, ..
        }) => {
            assert_eq!(max_steps, 50);
            assert!(!worst.is_empty() && worst.len() <= 2);
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
    assert_eq!(bdf.stats().steps, 50);
}

#[test]
fn blow_up_is_a_typed_error() {
    let mut bdf = Bdf::new(BlowUp, 0.0, &[1.0], opts()).unwrap();
    let r = bdf.advance_to(2.0);
    match r {
        Err(OdeError::StepSizeUnderflow { t, worst, .. })
        | Err(OdeError::ErrorTestFailures { t, worst, .. })
        | Err(OdeError::ConvergenceFailures { t, worst, .. })
        | Err(OdeError::NonFiniteRhs { t, worst, .. }) => {
            // The singularity is at t = 1; the integrator cannot pass it.
            assert!(t < 1.0 && t > 0.99, "t = {t}");
            assert_eq!(worst, vec![0]);
        }
        other => panic!("expected a typed failure near t = 1, got {other:?}"),
    }
    assert!(bdf.stats().steps < 100_000);
}

#[test]
fn bad_input() {
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0, 2.0], opts()),
        Err(OdeError::BadInput { .. })
    ));
    let o = BdfOptions {
        rtol: -1.0,
        ..opts()
    };
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0], o),
        Err(OdeError::BadInput { .. })
    ));
    let o = BdfOptions {
        atol: Tolerance::PerComponent(vec![1e-6, 1e-6]),
        ..opts()
    };
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0], o),
        Err(OdeError::BadInput { .. })
    ));
    let o = BdfOptions {
        max_order: 6,
        ..opts()
    };
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0], o),
        Err(OdeError::BadInput { .. })
    ));
    let mut bdf = Bdf::new(NanAfterOne, 0.0, &[1.0], opts()).unwrap();
    assert!(matches!(bdf.advance_to(0.5), Ok(Advance::Reached { .. })));
    assert!(matches!(
        bdf.advance_to(0.1),
        Err(OdeError::BadInput { .. })
    ));
    let mut y = [0.0];
    assert!(matches!(
        bdf.interpolate(5.0, &mut y),
        Err(OdeError::BadInput { .. })
    ));
}

#[test]
fn t_stop_is_never_passed() {
    let o = BdfOptions {
        t_stop: Some(1.0),
        ..opts()
    };
    let mut bdf = Bdf::new(NanAfterOne, 0.0, &[1.0], o).unwrap();
    // The right-hand side is NaN beyond t = 1, so passing t_stop would fail.
    match bdf.advance_to(5.0).unwrap() {
        Advance::Reached { t, y } => {
            assert_eq!(t, 1.0);
            assert_eq!(bdf.t(), 1.0);
            // Tolerance 1e-5: global error of a few hundred rtol at most on this decay.
            assert!((y[0] - (-1.0f64).exp()).abs() < 1e-5);
        }
        other => panic!("{other:?}"),
    }
    assert!(bdf.step().is_err());
}
