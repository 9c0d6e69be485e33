//! The options of the BDF integrator ([`BdfOptions`]: the shared [`StepOptions`], order and
//! step-size limits, the corrector, the failure limits) and their validation.

use crate::ode::options::{option_setters, step_option_setters};
use crate::ode::{OdeError, StepOptions};

/// The nonlinear solver for the corrector equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NewtonKind {
    /// Modified Newton with `M = I - γ J`, `J` and its factorisation reused across steps.
    #[default]
    Modified,
    /// Functional (fixed-point) iteration, no Jacobian: for non-stiff problems only.
    FixedPoint,
}

/// Options of [`Bdf`](super::Bdf): the [`StepOptions`] both integrators share and BDF's own,
/// built from `Default` with the setters (one per field, named after it):
///
/// ```
/// use msph::ode::{BdfOptions, Tolerance};
/// let o = BdfOptions::default().rtol(1e-8).atol(Tolerance::Scalar(1e-10)).max_order(4);
/// assert_eq!(o, BdfOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)).max_order(4));
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct BdfOptions {
    /// The options both integrators share (tolerances, step limits, `t_stop`, linear solver,
    /// Jacobian check).
    pub common: StepOptions,
    /// Maximum order, `1..=5` (default 5).
    pub max_order: usize,
    /// Minimum step size (default 0); a step below it is an error.
    pub h_min: f64,
    /// The corrector iteration (default modified Newton).
    pub newton: NewtonKind,
    /// Keep the order fixed at this value (for order tests). Default `None`.
    pub fixed_order: Option<usize>,
    /// Take steps of exactly this size, without error control (for order tests). Default `None`.
    /// With it a Newton failure is an error instead of a step reduction.
    pub fixed_step: Option<f64>,
    /// Reduce the order when growth consistent with BDF instability is detected (default on;
    /// see the module documentation).
    pub stability_limit_detection: bool,
    /// Maximum corrector iterations per attempt (default 3, as CVODE).
    pub max_newton_iters: usize,
    /// Steps between Jacobian re-evaluations (default 50).
    pub jacobian_max_age: usize,
    /// Maximum error-test failures at one step (default 7).
    pub max_error_test_failures: usize,
    /// Maximum corrector convergence failures at one step (default 10).
    pub max_convergence_failures: usize,
}

impl Default for BdfOptions {
    fn default() -> Self {
        Self {
            common: StepOptions::default(),
            max_order: 5,
            h_min: 0.0,
            newton: NewtonKind::Modified,
            fixed_order: None,
            fixed_step: None,
            stability_limit_detection: true,
            max_newton_iters: 3,
            jacobian_max_age: 50,
            max_error_test_failures: 7,
            max_convergence_failures: 10,
        }
    }
}

impl BdfOptions {
    step_option_setters!();

    option_setters! {
        /// Sets [`BdfOptions::max_order`].
        max_order(max_order): usize;
        /// Sets [`BdfOptions::h_min`].
        h_min(h_min): f64;
        /// Sets [`BdfOptions::newton`].
        newton(newton): NewtonKind;
        /// Sets [`BdfOptions::fixed_order`].
        fixed_order(fixed_order): usize as Some;
        /// Sets [`BdfOptions::fixed_step`].
        fixed_step(fixed_step): f64 as Some;
        /// Sets [`BdfOptions::stability_limit_detection`].
        stability_limit_detection(stability_limit_detection): bool;
        /// Sets [`BdfOptions::max_newton_iters`].
        max_newton_iters(max_newton_iters): usize;
        /// Sets [`BdfOptions::jacobian_max_age`].
        jacobian_max_age(jacobian_max_age): usize;
        /// Sets [`BdfOptions::max_error_test_failures`].
        max_error_test_failures(max_error_test_failures): usize;
        /// Sets [`BdfOptions::max_convergence_failures`].
        max_convergence_failures(max_convergence_failures): usize;
    }
}

/// Checks `t0`, `y0` and the options for a system of `n` unknowns; returns `atol_i` per
/// component.
pub(crate) fn validate(
    n: usize,
    t0: f64,
    y0: &[f64],
    opts: &BdfOptions,
) -> Result<Vec<f64>, OdeError> {
    let atol = opts.common.validate(n, t0, y0)?;
    if !(1..=5).contains(&opts.max_order) {
        return Err(OdeError::bad(format!(
            "max_order = {} must be in 1..=5",
            opts.max_order
        )));
    }
    if let Some(q) = opts.fixed_order
        && !(1..=5).contains(&q)
    {
        return Err(OdeError::bad(format!("fixed_order = {q} must be in 1..=5")));
    }
    if let Some(h) = opts.fixed_step
        && !(h > 0.0 && h.is_finite())
    {
        return Err(OdeError::bad(format!(
            "fixed_step = {h} must be finite and > 0"
        )));
    }
    if !(opts.h_min >= 0.0 && opts.h_min <= opts.common.h_max) {
        return Err(OdeError::bad(format!(
            "need 0 <= h_min <= h_max (h_min = {}, h_max = {})",
            opts.h_min, opts.common.h_max
        )));
    }
    if opts.max_newton_iters == 0
        || opts.max_error_test_failures == 0
        || opts.max_convergence_failures == 0
    {
        return Err(OdeError::bad(
            "max_newton_iters, max_error_test_failures and max_convergence_failures must be >= 1",
        ));
    }
    Ok(atol)
}
