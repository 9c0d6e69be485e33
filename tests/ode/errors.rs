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
            return Err(RhsError::new("temperature out of table range").at_component(0));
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
    BdfOptions::default()
        .rtol(1e-6)
        .atol(Tolerance::Scalar(1e-9))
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
    let o = opts().max_steps(50);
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
    let o = opts().rtol(-1.0);
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0], o),
        Err(OdeError::BadInput { .. })
    ));
    let o = opts().atol(Tolerance::PerComponent(vec![1e-6, 1e-6]));
    assert!(matches!(
        Bdf::new(BlowUp, 0.0, &[1.0], o),
        Err(OdeError::BadInput { .. })
    ));
    let o = opts().max_order(6);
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
    let o = opts().t_stop(1.0);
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

/// The model's own error type behind a refusal.
#[derive(Debug, PartialEq, thiserror::Error)]
#[error("pressure {pressure} below the vapour pressure")]
struct Cavitation {
    pressure: f64,
}

/// `y' = -1`: refuses with a [`Cavitation`] once `y < 0` (at `t > 1`).
struct Cavitating;
impl OdeSystem for Cavitating {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        if y[0] < 0.0 {
            return Err(RhsError::from_source(Cavitation { pressure: y[0] }).at_component(0));
        }
        f[0] = -1.0;
        Ok(())
    }
}

#[test]
fn the_models_error_is_reachable_from_the_failure() {
    use std::error::Error;
    let mut bdf = Bdf::new(Cavitating, 0.0, &[1.0], opts()).unwrap();
    let err = bdf.advance_to(2.0).unwrap_err();
    assert!(
        matches!(
            err,
            OdeError::RhsRefused {
                component: Some(0),
                ..
            }
        ),
        "{err:?}"
    );
    let model = err.rhs_source::<Cavitation>().expect("the model's error");
    assert!(model.pressure < 0.0);
    assert_eq!(err.rhs_error().unwrap().component, Some(0));
    // Through the standard source chain too: OdeError -> RhsError -> Cavitation.
    let rhs = err.source().expect("the refusal");
    let inner = rhs.source().expect("the model's error");
    assert_eq!(inner.downcast_ref::<Cavitation>(), Some(model));
    assert!(err.to_string().contains("vapour pressure"));
    // A refusal without a source has none, and downcasts to nothing.
    let plain = RhsError::new("out of range");
    assert!(plain.source().is_none());
    assert!(plain.downcast_ref::<Cavitation>().is_none());
}

#[test]
fn a_refusal_at_the_initial_state_keeps_its_source() {
    let mut bdf = Bdf::new(Cavitating, 0.0, &[-1.0], opts()).unwrap();
    let err = bdf.advance_to(1.0).unwrap_err();
    assert!(matches!(err, OdeError::InitialRhs { .. }), "{err:?}");
    assert_eq!(
        err.rhs_source::<Cavitation>(),
        Some(&Cavitation { pressure: -1.0 })
    );
}

/// `y' = -y` with an analytic Jacobian that is NaN in row 1, column 0 once `t > 1`.
struct NanJacobian;
impl OdeSystem for NanJacobian {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -y[0];
        f[1] = -1000.0 * (y[1] - y[0]);
        Ok(())
    }
    fn jacobian(&mut self, t: f64, _y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.copy_from_slice(&[-1.0, 0.0, 1000.0, -1000.0]);
        if t > 1.0 {
            j[2] = f64::NAN;
        }
        Ok(true)
    }
}

/// `y0' = -y0`, `y1' = 0` with `y1 = 1`; `f0` is NaN for `y1 > 1`, so the finite difference
/// in column 1 (which perturbs `y1` upwards) is not finite while every iterate is.
struct NanNextToTheState;
impl OdeSystem for NanNextToTheState {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = if y[1] > 1.0 { f64::NAN } else { -y[0] };
        f[1] = 0.0;
        Ok(())
    }
}

#[test]
fn a_non_finite_jacobian_is_reported_as_such() {
    // Re-evaluated at least every 5 steps, so the NaN is met soon after t = 1.
    let o = opts().jacobian_max_age(5);
    let mut bdf = Bdf::new(NanJacobian, 0.0, &[1.0, 1.0], o).unwrap();
    match bdf.advance_to(10.0) {
        Err(e @ OdeError::NonFiniteJacobian { .. }) => {
            let OdeError::NonFiniteJacobian {
                row,
                column,
                analytic,
                t,
                ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!((row, column, analytic), (1, 0, true));
            assert!(t > 1.0, "t = {t}");
            assert!(e.to_string().contains("df[1]/dy[0]"), "{e}");
        }
        other => panic!("expected NonFiniteJacobian, got {other:?}"),
    }
    let mut bdf = Bdf::new(NanNextToTheState, 0.0, &[1.0, 1.0], opts()).unwrap();
    match bdf.advance_to(1.0) {
        Err(OdeError::NonFiniteJacobian {
            row,
            column,
            analytic,
            ..
        }) => assert_eq!((row, column, analytic), (0, 1, false)),
        other => panic!("expected NonFiniteJacobian, got {other:?}"),
    }
}
