//! Stiff ODE integration: a variable-order, variable-step BDF method in Nordsieck form.
//!
//! # The problem
//!
//! [`Bdf`] integrates `y' = f(t, y)`, `y(t0) = y0` for a system described by the [`OdeSystem`]
//! trait: the right-hand side, optionally the sparsity pattern of `df/dy` (a
//! [`SparsityPattern`](crate::sparse::SparsityPattern)), an analytic Jacobian and event
//! functions. Integration runs forward in time (`t_out > t`).
//!
//! # The method
//!
//! The implementation follows CVODE (Hindmarsh et al., ACM TOMS 31, 2005; Byrne and Hindmarsh,
//! ACM TOMS 1, 1975) closely:
//!
//! * **Form.** Fixed-leading-coefficient BDF of orders 1 to 5 in *Nordsieck* form: the history is
//!   the array `z_j = h^j y^(j)(t_n) / j!`, `j = 0..=q`. A step predicts `z <- z P` (Pascal
//!   triangle), solves the corrector for `Δ = y_n - y_n^(0)`,
//!
//!   `G(Δ) = Δ - γ f(t_n, y_n^(0) + Δ) + z_1^(0)/l_1 = 0`,  `γ = h / l_1`,
//!
//!   and corrects `z <- z + Δ l`, where the vector `l` of the fixed-leading-coefficient form is
//!   rebuilt each step from the last `q` step sizes (CVODE's `cvSetBDF`). A step-size change by
//!   a factor `η` scales `z_j` by `η^j`; an order change adjusts `z` as `cvAdjustOrder` does.
//! * **Error estimate.** The local truncation error is `tq_2 ||Δ||` in the weighted RMS norm
//!   `||v|| = sqrt(mean((v_i w_i)^2))`, `w_i = 1 / (rtol |y_i| + atol_i)`, with `tq_2` the error
//!   constant of the variable-step formula (`cvSetTqBDF`). A step passes if it is `<= 1`.
//! * **Step and order selection.** After a successful step the step ratio for the current order is
//!   `η_q = 1 / ((6 E_q)^(1/(q+1)) + 1e-6)`. Once `q + 1` steps have been taken at order `q`, the
//!   estimates of orders `q - 1` (from `z_q`, safety factor 6) and `q + 1` (from the difference of
//!   successive corrections, safety factor 10) are formed too and the order with the largest `η`
//!   is chosen. The step changes only if `η >= 1.5`, at most by 10 (10^4 after the first step),
//!   and never above `h_max`.
//! * **Failures.** After an error-test failure the step is retried with
//!   `η = max(0.1, 1/((6 E)^(1/(q+1)) + 1e-6))` (at most 0.2 after two failures); after three the
//!   order is reduced, at order 1 the history is rebuilt from `f`; seven failures at one step are
//!   an error. A Newton convergence failure (or a refused / non-finite right-hand side) retries
//!   with `h/4`, after refreshing a stale Jacobian; ten at one step are an error.
//! * **Newton iteration.** Modified Newton with `M = I - γ J`. `J` is kept across steps and
//!   re-evaluated after 50 steps or when the iteration fails with a stale `J`; `M` is refactorised
//!   when `γ` changed by more than 30 % since the last factorisation, after 20 steps, or on
//!   failure. With a stale `γ` the correction is scaled by `2 / (1 + γ/γ_old)`. Each iteration
//!   updates the rate `c = max(0.3 c, ||δ_m|| / ||δ_{m-1}||)` and the iteration is accepted when
//!   `||δ_m|| min(1, c) <= 0.1 / tq_2` (a tenth of the error-test tolerance); it fails after
//!   `max_newton_iters` (3) iterations or if `||δ_m|| > 2 ||δ_{m-1}||`. Unlike CVODE, `c` is reset
//!   to 1 at each step, so a first iterate is accepted only if `||δ_0|| <= 0.1 / tq_2`: carrying a
//!   small rate over from earlier steps let stale-Jacobian iterates pass on OREGO and E5, the
//!   residual `z_1 - h f(y_n)` drifted and steps were rejected repeatedly.
//!   [`NewtonKind::FixedPoint`] replaces the linear solve by `δ = -G` for non-stiff problems.
//! * **Jacobians.** Analytic when [`OdeSystem::jacobian`] returns `Ok(true)`, otherwise by forward
//!   differences with Curtis-Powell-Reid column grouping (a greedy colouring of the column
//!   intersection graph of the pattern), so a banded system costs about its bandwidth in
//!   right-hand-side calls. See [`jacobian`].
//! * **Linear algebra.** Dense LU with partial pivoting, banded LU with partial pivoting (LAPACK
//!   `dgbtrf` storage) or sparse LU through `faer` with one symbolic analysis reused for every
//!   refactorisation; see [`linsolve`] and [`LinearSolverKind`].
//! * **Stability limit detection.** BDF3-5 are not A-stable: for eigenvalues `hλ` near the
//!   imaginary axis (undamped oscillations, waves) they amplify oscillatory modes, the error test
//!   then keeps the step small and the solution is polluted at high order. With
//!   [`BdfOptions::stability_limit_detection`] (on by default) the integrator looks for such a
//!   mode, in the spirit of CVODE's STALD but with a simpler test: at orders `q >= 3`, after
//!   `q + 5` steps at a constant step size and order, it fits the two-term recurrence
//!   `z_q(n+1) = a z_q(n) + b z_q(n-1)` to the last four Nordsieck vectors `z_q` (weighted least
//!   squares over all components). A mode `z_q(n) ~ Re(c R^n)` of the step's amplification
//!   factor `R` satisfies it with `a = 2 Re R`, `b = -|R|^2`. The order is reduced by one if the
//!   recurrence explains `z_q` (relative residual below 0.1: one mode dominates), `|R| > 1` (it
//!   grows at a fixed step) and `R` rotates by more than 0.45 rad per step (fewer than 14 steps
//!   per period, which an oscillation the error test resolves at order >= 3 does not need). The
//!   usual order selection may raise the order again later. Reductions are counted in
//!   [`Stats::stability_order_reductions`]. On `x' = -ω (y - cos t) - sin t`,
//!   `y' = ω (x - sin t) + cos t` with `ω = 1000` at `rtol = 1e-3` it cuts the steps from about
//!   63 000 to 400 and the error from `2e-2` to `5e-6`; on the stiff test set it is neutral; on
//!   some resolved-wave problems it costs up to 50 % more steps (false detections): turn it off
//!   there.
//! * **Dense output and events.** [`Bdf::interpolate`] evaluates the Nordsieck polynomial
//!   anywhere in the last step; [`Bdf::advance_to`] never shortens steps to hit output times
//!   (except that it never passes [`BdfOptions::t_stop`]) and locates sign changes of the event
//!   functions by the Illinois method on that polynomial.
//!
//! # Example
//!
//! The Robertson chemical kinetics problem to `t = 40`:
//!
//! ```
//! use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};
//!
//! struct Robertson;
//! impl OdeSystem for Robertson {
//!     fn len(&self) -> usize { 3 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
//!         f[2] = 3e7 * y[1] * y[1];
//!         f[1] = -f[0] - f[2];
//!         Ok(())
//!     }
//! }
//!
//! // The tolerances of CVODE's cvRoberts_dns example.
//! let atol = Tolerance::PerComponent(vec![1e-8, 1e-14, 1e-6]);
//! let opts = BdfOptions { rtol: 1e-4, atol, ..Default::default() };
//! let mut bdf = Bdf::new(Robertson, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
//! let Advance::Reached { y, .. } = bdf.advance_to(40.0).unwrap() else { unreachable!() };
//! // y1(40) = 0.715827...; the global error is a few times rtol.
//! assert!((y[0] - 0.7158271).abs() < 1e-3);
//! assert!(bdf.stats().steps < 150);
//! ```

use crate::sparse::SparsityPattern;

mod bdf;
pub mod jacobian;
pub mod linsolve;
pub mod test_problems;

pub use bdf::{Bdf, BdfSnapshot};

/// Unit roundoff of `f64`.
pub(crate) const UROUND: f64 = f64::EPSILON;

/// A refusal by the right-hand side to evaluate at a state (outside its domain, or a
/// non-finite intermediate). The integrator treats it like a convergence failure: it retries the
/// step with a quarter of the step size, and reports [`OdeError::RhsRefused`] if that keeps
/// failing.
#[derive(Clone, Debug, PartialEq)]
pub struct RhsError {
    /// The offending component, if known.
    pub component: Option<usize>,
    /// What went wrong.
    pub message: String,
}

impl RhsError {
    /// A refusal with a message and no component.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            component: None,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for RhsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.component {
            Some(c) => write!(f, "{} (component {c})", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

/// A system of ODEs `y' = f(t, y)`.
pub trait OdeSystem {
    /// Number of unknowns.
    fn len(&self) -> usize;
    /// Whether the system has no unknowns.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Evaluates `dydt = f(t, y)`. May refuse a state with an [`RhsError`].
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError>;
    /// Sparsity pattern of `df/dy` (CSR, `len x len`). `None` = dense.
    ///
    /// It is queried once, when the integrator is built. It must contain every entry the analytic
    /// Jacobian fills, and for finite differences every entry that can be non-zero (a missing
    /// entry is silently treated as zero, which slows or breaks Newton convergence).
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        None
    }
    /// Analytic Jacobian: fill `values` (one per entry of [`Self::jacobian_pattern`], in CSR
    /// order; or `n*n` row-major when the pattern is `None`). Return `Ok(false)` if not provided
    /// (then finite differences are used).
    fn jacobian(&mut self, _t: f64, _y: &[f64], _values: &mut [f64]) -> Result<bool, RhsError> {
        Ok(false)
    }
    /// Number of event functions `g_k(t, y)` whose sign changes are located.
    fn num_events(&self) -> usize {
        0
    }
    /// Evaluates the event functions `g_k(t, y)`, `k < num_events()`.
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
}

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

/// Options of [`Bdf`].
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
        }
    }
}

/// The result of [`Bdf::advance_to`].
#[derive(Clone, Debug, PartialEq)]
pub enum Advance {
    /// The output time (or `t_stop`, if it comes first) was reached; `y` is the solution there.
    Reached {
        /// The time reached.
        t: f64,
        /// The solution at `t`.
        y: Vec<f64>,
    },
    /// Event function `index` changed sign at `t` before the output time.
    Event {
        /// Index of the event function.
        index: usize,
        /// Location of the root.
        t: f64,
        /// The solution at `t`.
        y: Vec<f64>,
        /// `true` if `g` went from negative to positive.
        rising: bool,
    },
}

/// Counters of the work done.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Successful steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub rejected_steps: usize,
    /// All right-hand-side evaluations (including those for Jacobians and the initial step).
    pub rhs_calls: usize,
    /// Right-hand-side evaluations made for finite-difference Jacobians.
    pub rhs_calls_jacobian: usize,
    /// Jacobian evaluations (analytic or finite differences).
    pub jac_evals: usize,
    /// LU factorisations of `M = I - γ J`.
    pub factorizations: usize,
    /// Corrector iterations.
    pub newton_iters: usize,
    /// Corrector convergence failures (including refused and non-finite right-hand sides).
    pub newton_conv_failures: usize,
    /// Steps taken at each order (index = order, 0 unused).
    pub order_counts: [usize; 6],
    /// Order reductions by stability limit detection.
    pub stability_order_reductions: usize,
    /// Event function evaluations.
    pub event_evals: usize,
    /// Number of colours (rhs calls per finite-difference Jacobian).
    pub jacobian_colors: usize,
}

/// Failures of the integrator. Each carries the time `t` reached, the step size `h` and order
/// being attempted, and `worst`: the (up to 3) components with the largest weighted local error
/// (or Newton correction) at the failure, largest first.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// The step size fell below `h_min` or below `10 uround |t|`.
    #[error("step size underflow at t = {t:e}: h = {h:e} (order {order}); components {worst:?} dominate the error. The solution may blow up or have a singularity here; check the model near t, or loosen rtol/atol (or lower h_min)")]
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// Dominant components.
        worst: Vec<usize>,
    },
    /// Too many error-test failures at one step.
    #[error("{failures} error-test failures at one step at t = {t:e}, h = {h:e} (order {order}); components {worst:?} dominate the error. Check those components (discontinuity or singularity?), or raise atol for components that are tiny")]
    ErrorTestFailures {
        /// Time reached.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// Dominant components.
        worst: Vec<usize>,
        /// Failures at that step.
        failures: usize,
    },
    /// Too many corrector convergence failures at one step.
    #[error("{failures} corrector convergence failures at one step at t = {t:e}, h = {h:e} (order {order}); components {worst:?} dominate the Newton correction. Check the Jacobian (analytic one and pattern), or use modified Newton for a stiff problem")]
    ConvergenceFailures {
        /// Time reached.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// Dominant components.
        worst: Vec<usize>,
        /// Failures at that step.
        failures: usize,
    },
    /// The right-hand side kept returning non-finite values although the step was reduced.
    #[error("right-hand side not finite at t = {t:e}, h = {h:e} (order {order}), component {component:?}; components {worst:?} dominated the last correction. The model leaves its domain: check it near t or tighten tolerances")]
    NonFiniteRhs {
        /// Time of the evaluation.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// First non-finite component.
        component: Option<usize>,
        /// Dominant components.
        worst: Vec<usize>,
    },
    /// The right-hand side kept refusing the state although the step was reduced.
    #[error("right-hand side refused the state at t = {t:e}, h = {h:e} (order {order}): {message} (component {component:?}); components {worst:?} dominated the last correction. Tighten tolerances or check the model's domain")]
    RhsRefused {
        /// Time of the evaluation.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// The component the system reported.
        component: Option<usize>,
        /// The system's message.
        message: String,
        /// Dominant components.
        worst: Vec<usize>,
    },
    /// `max_steps` steps were taken.
    #[error("{max_steps} steps taken before reaching the output time (at t = {t:e}, h = {h:e}, order {order}; components {worst:?} limit the step). Raise max_steps or loosen the tolerances")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Current step.
        h: f64,
        /// Order.
        order: usize,
        /// The limit.
        max_steps: usize,
        /// Components with the largest weighted local error at the last step.
        worst: Vec<usize>,
    },
    /// Invalid input (lengths, tolerances, options, output times).
    #[error("bad input: {message}")]
    BadInput {
        /// What is wrong.
        message: String,
    },
    /// The iteration matrix could not be factorised even after a fresh Jacobian and smaller step.
    #[error("linear solver failed at t = {t:e}, h = {h:e} (order {order}): {message}; components {worst:?}. The iteration matrix is singular: check the Jacobian pattern")]
    LinearSolver {
        /// Time reached.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// Description.
        message: String,
        /// Dominant components.
        worst: Vec<usize>,
    },
    /// The initial right-hand side evaluation failed (no step can be taken).
    #[error("right-hand side failed at the initial state t = {t:e}: {message}")]
    InitialRhs {
        /// Initial time.
        t: f64,
        /// Description.
        message: String,
    },
}

impl OdeError {
    pub(crate) fn bad(message: impl Into<String>) -> Self {
        OdeError::BadInput {
            message: message.into(),
        }
    }
}

/// The weighted RMS norm `sqrt(mean((v_i w_i)^2))`.
pub(crate) fn wrms(v: &[f64], w: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let s: f64 = v.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum();
    (s / v.len() as f64).sqrt()
}

/// Indices of the (up to) 3 largest `|v_i w_i|`, largest first.
pub(crate) fn worst_components(v: &[f64], w: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    let key = |i: usize| {
        let x = (v[i] * w[i]).abs();
        if x.is_nan() {
            f64::INFINITY
        } else {
            x
        }
    };
    idx.sort_by(|&a, &b| {
        key(b)
            .partial_cmp(&key(a))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    idx.truncate(3);
    idx
}
