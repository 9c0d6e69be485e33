//! The errors of the integrator: [`RhsError`], a right-hand side's refusal of a state (with the
//! model's own error as its typed source), and [`OdeError`], a failure of the integration.

use std::error::Error;
use std::sync::Arc;

/// The model's own error behind an [`RhsError`], shared so that errors stay `Clone`.
type Source = Arc<dyn Error + Send + Sync + 'static>;

/// A refusal by the right-hand side (or the analytic Jacobian) to evaluate at a state (outside
/// its domain, or a non-finite intermediate). The integrator treats it like a convergence
/// failure: it retries the step with a quarter of the step size, and reports
/// [`OdeError::RhsRefused`] if that keeps failing.
///
/// A model with its own error type builds the refusal with [`RhsError::from_source`] and gets
/// its error back from the integrator's failure with [`OdeError::rhs_source`]:
///
/// ```
/// use msph::ode::{Bdf, BdfOptions, OdeError, OdeSystem, RhsError};
///
/// #[derive(Debug, thiserror::Error)]
/// #[error("temperature {0} K outside the table")]
/// struct OutOfTable(f64);
///
/// struct Heating;
/// impl OdeSystem for Heating {
///     fn len(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
///         if y[0] > 2000.0 {
///             return Err(RhsError::from_source(OutOfTable(y[0])).at_component(0));
///         }
///         f[0] = 1000.0;
///         Ok(())
///     }
/// }
///
/// let mut bdf = Bdf::new(Heating, 0.0, &[300.0], BdfOptions::default()).unwrap();
/// let err = bdf.advance_to(10.0).unwrap_err();
/// let model_err = err.rhs_source::<OutOfTable>().expect("the model's own error");
/// assert!(model_err.0 > 2000.0);
/// assert!(matches!(err, OdeError::RhsRefused { component: Some(0), .. }));
/// ```
#[derive(Clone, Debug)]
pub struct RhsError {
    /// The offending component, if known.
    pub component: Option<usize>,
    /// What went wrong.
    pub message: String,
    source: Option<Source>,
}

impl RhsError {
    /// A refusal with a message and no component.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            component: None,
            message: message.into(),
            source: None,
        }
    }

    /// A refusal caused by the model's own error `err`: the message is its `Display` text, and
    /// `err` stays reachable through [`std::error::Error::source`] and [`Self::downcast_ref`].
    pub fn from_source<E: Error + Send + Sync + 'static>(err: E) -> Self {
        Self {
            component: None,
            message: err.to_string(),
            source: Some(Arc::new(err)),
        }
    }

    /// The same refusal, naming the offending component.
    pub fn at_component(mut self, component: usize) -> Self {
        self.component = Some(component);
        self
    }

    /// The model's error of type `E` behind this refusal, if it was built by
    /// [`Self::from_source`] with an `E`.
    pub fn downcast_ref<E: Error + 'static>(&self) -> Option<&E> {
        self.source.as_deref()?.downcast_ref::<E>()
    }
}

/// Equal if component and message are equal and either both or neither have a source whose
/// `Display` texts agree (the source itself need not be comparable).
impl PartialEq for RhsError {
    fn eq(&self, other: &Self) -> bool {
        self.component == other.component
            && self.message == other.message
            && match (&self.source, &other.source) {
                (None, None) => true,
                (Some(a), Some(b)) => Arc::ptr_eq(a, b) || a.to_string() == b.to_string(),
                _ => false,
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

impl Error for RhsError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        self.source.as_deref().map(|e| e as &(dyn Error + 'static))
    }
}

/// Failures of the integrator. Each carries the time `t` reached, the step size `h` and order
/// being attempted, and `worst`: the (up to 3) components with the largest weighted local error
/// (or Newton correction) at the failure, largest first.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OdeError {
    /// The step size fell below `h_min` or below `10 uround |t|`.
    #[error("step size underflow at t = {t:e}: h = {h:e} (order {order}){}. The solution may blow up or have a singularity here; check the model near t, or loosen rtol/atol (or lower h_min)", worst_text(.worst, "dominate the error"))]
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
    #[error("{failures} error-test failures at one step at t = {t:e}, h = {h:e} (order {order}){}. Check the dominant components (discontinuity or singularity?), or raise atol for components that are tiny", worst_text(.worst, "dominate the error"))]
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
    #[error("{failures} corrector convergence failures at one step at t = {t:e}, h = {h:e} (order {order}){}. Check the Jacobian (analytic one and pattern), or use modified Newton for a stiff problem", worst_text(.worst, "dominate the Newton correction"))]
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
    #[error("right-hand side not finite at t = {t:e}, h = {h:e} (order {order}){}{}. The model leaves its domain: check it near t or tighten tolerances", component_text(.component), worst_text(.worst, "dominated the last correction"))]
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
    /// The Jacobian `df/dy` kept having a non-finite entry although the step was reduced.
    #[error("Jacobian not finite at t = {t:e}, h = {h:e} (order {order}): entry df[{row}]/dy[{column}] ({}){}. Check the model's derivative of component {row} with respect to {column} near t", jacobian_origin(.analytic), worst_text(.worst, "dominated the last correction"))]
    NonFiniteJacobian {
        /// Time of the evaluation.
        t: f64,
        /// Attempted step.
        h: f64,
        /// Order.
        order: usize,
        /// Row of the first non-finite entry (the component of `f`).
        row: usize,
        /// Column of that entry (the component of `y` it is the derivative by).
        column: usize,
        /// Whether the Jacobian was the system's analytic one (else finite differences).
        analytic: bool,
        /// Dominant components.
        worst: Vec<usize>,
    },
    /// The right-hand side (or the analytic Jacobian) kept refusing the state although the step
    /// was reduced.
    #[error("right-hand side refused the state at t = {t:e}, h = {h:e} (order {order}): {message}{}{}. Tighten tolerances or check the model's domain", component_text(.component), worst_text(.worst, "dominated the last correction"))]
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
        /// The refusal itself (with the model's own error as its source, if it gave one; boxed
        /// to keep the error small). [`OdeError::rhs_error`] and [`OdeError::rhs_source`] reach
        /// it and the model's error.
        source: Box<RhsError>,
    },
    /// `max_steps` steps were taken.
    #[error("{max_steps} steps taken before reaching the output time (at t = {t:e}, h = {h:e}, order {order}{}). Raise max_steps or loosen the tolerances", worst_text(.worst, "limit the step"))]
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
    #[error("linear solver failed at t = {t:e}, h = {h:e} (order {order}): {message}{}. {}", worst_text(.worst, "dominate"), singular_advice(.message))]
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
    /// The Newton iteration's matrices would not fit in memory: refused before allocating.
    #[error("the {solver:?} iteration matrices of {n} unknowns need about {:.1} GB, more than the {} available: {}", *bytes as f64 / 1e9, available_text(available_bytes), matrix_advice(*solver, *has_pattern))]
    MatrixTooLarge {
        /// Number of unknowns.
        n: usize,
        /// The linear solver the options resolve to.
        solver: crate::ode::LinearSolverKind,
        /// Whether the system gave a Jacobian pattern.
        has_pattern: bool,
        /// Estimated bytes of the Jacobian, its finite-difference colouring and the factors.
        bytes: u64,
        /// The memory available, as the operating system reports it (`None`: unknown; then
        /// only sizes beyond the address space are refused).
        available_bytes: Option<u64>,
    },
    /// The Jacobian check before the first step ([`StepOptions::check_jacobian`](crate::ode::StepOptions::check_jacobian)) found entries that disagree
    /// with finite differences or are missing from the pattern.
    #[error("the Jacobian check at t = {t:e} failed: {report}")]
    JacobianCheck {
        /// The initial time.
        t: f64,
        /// What the check found.
        report: Box<crate::ode::JacobianReport>,
    },
    /// An event function returned a non-finite value.
    #[error("event function {index} is not finite at t = {t:e} (g = {value}): the root search needs a finite g_{index}(t, y) on the whole step; check OdeSystem::events near t")]
    NonFiniteEvent {
        /// Index of the event function.
        index: usize,
        /// Time of the evaluation.
        t: f64,
        /// The value returned.
        value: f64,
    },
    /// The initial right-hand side evaluation failed (no step can be taken).
    #[error("right-hand side failed at the initial state t = {t:e}: {message}")]
    InitialRhs {
        /// Initial time.
        t: f64,
        /// Description.
        message: String,
        /// The refusal, if the right-hand side refused (`None` if it returned a non-finite
        /// value).
        source: Option<RhsError>,
    },
}

/// How a non-finite Jacobian entry came about, for [`OdeError::NonFiniteJacobian`]'s message.
fn jacobian_origin(analytic: &bool) -> &'static str {
    if *analytic {
        "analytic Jacobian"
    } else {
        "finite differences: the right-hand side is not finite next to the state"
    }
}

/// "; components [..] `what`" for a message, empty without components.
fn worst_text(worst: &[usize], what: &str) -> String {
    if worst.is_empty() {
        String::new()
    } else {
        format!("; components {worst:?} {what}")
    }
}

/// ", component i" for a message, empty without one.
fn component_text(component: &Option<usize>) -> String {
    component.map_or(String::new(), |c| format!(", component {c}"))
}

/// What to check for a failed factorisation, by the matrix named in `message`.
fn singular_advice(message: &str) -> &'static str {
    if message.contains("dense") {
        "The iteration matrix is singular: check the Jacobian (analytic entries, or a right-hand side that does not depend smoothly on y)"
    } else {
        "The iteration matrix is singular: check the Jacobian and its pattern (every entry that can be non-zero must be in it)"
    }
}

/// "N GB" of the available memory, for [`OdeError::MatrixTooLarge`]'s message.
fn available_text(available: &Option<u64>) -> String {
    match available {
        Some(b) => format!("{:.1} GB", *b as f64 / 1e9),
        None => "address space".to_string(),
    }
}

/// How to make the iteration matrix smaller, for [`OdeError::MatrixTooLarge`]'s message.
fn matrix_advice(solver: crate::ode::LinearSolverKind, has_pattern: bool) -> &'static str {
    use crate::ode::LinearSolverKind as K;
    match (solver, has_pattern) {
        (_, false) => "without a Jacobian pattern the matrix is dense (n^2 values); return the pattern of df/dy from OdeSystem::jacobian_pattern (banded LU then needs about (2 kl + ku + 1) n values, sparse LU about its fill), with the unknowns ordered so that coupled ones are close (a narrow band)",
        (K::Dense, true) => "the dense solver was chosen: use LinearSolverKind::Auto, Banded or SparseLu with the pattern",
        (K::Banded, true) => "the pattern's band is too wide: reorder the unknowns so that coupled ones are close, or use LinearSolverKind::SparseLu",
        _ => "the pattern has too many entries: check OdeSystem::jacobian_pattern",
    }
}

impl OdeError {
    pub(crate) fn bad(message: impl Into<String>) -> Self {
        OdeError::BadInput {
            message: message.into(),
        }
    }

    /// The right-hand side's refusal behind this failure ([`OdeError::RhsRefused`], or
    /// [`OdeError::InitialRhs`] from a refusal).
    pub fn rhs_error(&self) -> Option<&RhsError> {
        match self {
            OdeError::RhsRefused { source, .. } => Some(&**source),
            OdeError::InitialRhs { source, .. } => source.as_ref(),
            _ => None,
        }
    }

    /// The model's own error of type `E` behind this failure, if the right-hand side refused
    /// with [`RhsError::from_source`] and an `E`.
    pub fn rhs_source<E: Error + 'static>(&self) -> Option<&E> {
        self.rhs_error()?.downcast_ref::<E>()
    }
}
