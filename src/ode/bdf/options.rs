//! The options of the integrator ([`BdfOptions`]: tolerances, order and step limits, the
//! corrector and linear solvers, the failure limits) and their validation.

use crate::ode::OdeError;

/// Absolute tolerance, `atol_i` in the error weights `w_i = 1 / (rtol |y_i| + atol_i)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    /// The same for every component.
    Scalar(f64),
    /// One per component.
    PerComponent(Vec<f64>),
}

impl Tolerance {
    /// The tolerance of component `i`.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Tolerance::Scalar(a) => *a,
            Tolerance::PerComponent(v) => v[i],
        }
    }
}

/// The nonlinear solver for the corrector equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NewtonKind {
    /// Modified Newton with `M = I - γ J`, `J` and its factorisation reused across steps.
    #[default]
    Modified,
    /// Functional (fixed-point) iteration, no Jacobian: for non-stiff problems only.
    FixedPoint,
}

/// The linear solver for `M = I - γ J`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverKind {
    /// Dense LU if `n <= 64` or there is no pattern; banded LU if the pattern's lower plus upper
    /// bandwidth is at most 64; sparse LU otherwise.
    #[default]
    Auto,
    /// Dense LU with partial pivoting (`n^2` storage, `n^3/3` flops per factorisation).
    Dense,
    /// Banded LU with partial pivoting, bandwidths taken from the pattern.
    Banded,
    /// Sparse LU (faer), symbolic analysis done once.
    SparseLu,
}

/// Options of [`Bdf`](super::Bdf).
#[derive(Clone, Debug, PartialEq)]
pub struct BdfOptions {
    /// Relative tolerance (default `1e-6`).
    pub rtol: f64,
    /// Absolute tolerance (default `1e-9`).
    pub atol: Tolerance,
    /// Maximum order, `1..=5` (default 5).
    pub max_order: usize,
    /// Initial step; `None` = CVODE's estimate from `f(t0, y0)` and a second-derivative estimate.
    pub h0: Option<f64>,
    /// Maximum step size (default `f64::INFINITY`).
    pub h_max: f64,
    /// Minimum step size (default 0); a step below it is an error.
    pub h_min: f64,
    /// Maximum number of steps in the life of the integrator (default 500 000).
    pub max_steps: usize,
    /// A time never to step past (the last step is shortened to land on it).
    pub t_stop: Option<f64>,
    /// The corrector iteration (default modified Newton).
    pub newton: NewtonKind,
    /// The linear solver (default [`LinearSolverKind::Auto`]).
    pub linear_solver: LinearSolverKind,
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
    /// Before the first step, compare the Jacobian (analytic one and pattern) with central
    /// differences at the initial state ([`check_jacobian`](crate::ode::check_jacobian)) and
    /// refuse a disagreeing one with [`OdeError::JacobianCheck`](crate::ode::OdeError::JacobianCheck)
    /// (default `false`: it costs `2n` right-hand sides and `n^2` values, for small instances;
    /// couplings that vanish at the initial state are not seen).
    pub check_jacobian: bool,
}

impl Default for BdfOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-9),
            max_order: 5,
            h0: None,
            h_max: f64::INFINITY,
            h_min: 0.0,
            max_steps: 500_000,
            t_stop: None,
            newton: NewtonKind::Modified,
            linear_solver: LinearSolverKind::Auto,
            fixed_order: None,
            fixed_step: None,
            stability_limit_detection: true,
            max_newton_iters: 3,
            jacobian_max_age: 50,
            max_error_test_failures: 7,
            max_convergence_failures: 10,
            check_jacobian: false,
        }
    }
}

impl BdfOptions {
    /// The default options with these tolerances (as [`RadauOptions::with_tolerances`](crate::ode::RadauOptions::with_tolerances)).
    pub fn with_tolerances(rtol: f64, atol: Tolerance) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }
}

/// Checks `y0` and the options for a system of `n` unknowns; returns `atol_i` per component.
pub(crate) fn validate(n: usize, y0: &[f64], opts: &BdfOptions) -> Result<Vec<f64>, OdeError> {
    if y0.len() != n {
        return Err(OdeError::bad(format!(
            "y0 has {} components, the system {n}",
            y0.len()
        )));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(OdeError::bad("y0 is not finite"));
    }
    if !(opts.rtol >= 0.0 && opts.rtol.is_finite()) {
        return Err(OdeError::bad(format!(
            "rtol = {} must be finite and >= 0",
            opts.rtol
        )));
    }
    let atol: Vec<f64> = (0..n)
        .map(|i| match &opts.atol {
            Tolerance::Scalar(a) => Ok(*a),
            Tolerance::PerComponent(v) if v.len() == n => Ok(v[i]),
            Tolerance::PerComponent(v) => Err(OdeError::bad(format!(
                "atol has {} components, the system {n}",
                v.len()
            ))),
        })
        .collect::<Result<_, _>>()?;
    if let Some(i) = atol.iter().position(|&a| !(a > 0.0 && a.is_finite())) {
        return Err(OdeError::bad(format!(
            "atol[{i}] = {} must be finite and > 0",
            atol[i]
        )));
    }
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
    if let Some(h) = opts.h0
        && !(h > 0.0 && h.is_finite())
    {
        return Err(OdeError::bad(format!("h0 = {h} must be finite and > 0")));
    }
    if opts.h_max.is_nan()
        || opts.h_min.is_nan()
        || opts.h_max <= 0.0
        || opts.h_min < 0.0
        || opts.h_min > opts.h_max
    {
        return Err(OdeError::bad(format!(
            "need 0 <= h_min <= h_max, 0 < h_max (h_min = {}, h_max = {})",
            opts.h_min, opts.h_max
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
