//! The options of the Radau IIA integrator.

use crate::ode::{LinearSolverKind, Tolerance};

/// Options of [`Radau`](super::Radau). Built as [`BdfOptions`](crate::ode::BdfOptions) are:
/// with a struct literal over `Default`, or with [`RadauOptions::with_tolerances`] and the
/// other fields set:
///
/// ```
/// use msph::ode::{BdfOptions, RadauOptions, Tolerance};
/// let r = RadauOptions { rtol: 1e-8, atol: Tolerance::Scalar(1e-10), ..Default::default() };
/// let b = BdfOptions { rtol: 1e-8, atol: Tolerance::Scalar(1e-10), ..Default::default() };
/// assert_eq!(r, RadauOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)));
/// assert_eq!(b, BdfOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RadauOptions {
    /// Relative tolerance (default `1e-6`).
    pub rtol: f64,
    /// Absolute tolerance (default `1e-9`).
    pub atol: Tolerance,
    /// Initial step size (default: estimated from `||y0|| / ||f(t0, y0)||`).
    pub h0: Option<f64>,
    /// Maximum step size (default `f64::INFINITY`).
    pub h_max: f64,
    /// Maximum number of steps in the life of the integrator (default 500 000).
    pub max_steps: usize,
    /// A time never to step past (the last step is shortened to land on it).
    pub t_stop: Option<f64>,
    /// The linear solver of both iteration matrices (default [`LinearSolverKind::Auto`], chosen
    /// by the real `n x n` matrix).
    pub linear_solver: LinearSolverKind,
    /// Maximum simplified-Newton iterations per attempt (default 7, RADAU5's `NIT`).
    pub max_newton_iters: usize,
    /// The Jacobian is re-evaluated after a step whose Newton contraction rate `θ` exceeded this
    /// (default 0.001, RADAU5's `THET`; smaller re-evaluates more often).
    pub jacobian_rate: f64,
    /// The step size (and the factorisations) are kept when the proposed ratio
    /// `h_new / h` lies in `[1, keep_step_ratio]` and the Jacobian is kept (default 1.2, RADAU5's
    /// `QUOT2`).
    pub keep_step_ratio: f64,
    /// The LU factors of step size `h_f` are reused for a step `h` while
    /// `|h / h_f - 1| <= refactor_ratio` and the Jacobian is unchanged (default 0: refactorise
    /// for every new step size, as RADAU5). The simplified Newton iteration stays consistent
    /// (its residual uses the new `h`); only its contraction rate suffers, by at most about
    /// `|1 - h_f / h|` on stiff modes and modes on the imaginary axis. Worth it where the
    /// factorisations dominate (large banded or sparse systems).
    pub refactor_ratio: f64,
    /// The Newton stopping tolerance `κ` relative to the (transformed) error tolerance
    /// (default `None`: RADAU5's `max(10 u / rtol', min(0.03, rtol'^{1/2}))`; larger values
    /// stop earlier, Hairer and Wanner suggest at most 0.1).
    pub newton_tol: Option<f64>,
    /// Maximum failed attempts (Newton failures or error-test failures) at one step (default 20).
    pub max_failures: usize,
    /// Static condensation of local unknowns (default 0: off): the unknowns whose row and
    /// column of the Jacobian pattern each hold at most this many entries are eliminated
    /// exactly, block by block, from both Newton systems, so that only the Schur complement on
    /// the others is factorised (module `condense`; in a particle model, internal variables
    /// that only their own particle's equations see). The solution changes by round-off only.
    /// Applied with a Jacobian pattern and the banded or sparse real solver (the complex
    /// system then by the complex sparse LU); otherwise ignored.
    pub condense_max_entries: usize,
    /// The real and the complex Newton systems are independent: with at least this many
    /// unknowns in them (after condensation) each factorisation pair, and each Newton
    /// iteration's pair of solves, may run on two threads of rayon's pool (`rayon::join`).
    /// Radau times both ways as it goes and takes the faster (trying the other every 16th
    /// time), and does not try concurrency where the sequential way takes under 1 ms, so a
    /// machine whose other core is busy falls back to sequential work. `usize::MAX`: always
    /// sequential. The results are the same either way, bit for bit. The default, 400, is
    /// from `cargo bench -p msph-bench --bench radau` (module `matrices` has the table).
    pub concurrent_min_unknowns: usize,
    /// Before the first step, compare the Jacobian (analytic one and pattern) with central
    /// differences at the initial state ([`check_jacobian`](crate::ode::check_jacobian)) and
    /// refuse a disagreeing one with [`OdeError::JacobianCheck`](crate::ode::OdeError::JacobianCheck)
    /// (default `false`: it costs `2n` right-hand sides and `n^2` values, for small instances;
    /// couplings that vanish at the initial state are not seen).
    pub check_jacobian: bool,
}

impl Default for RadauOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-9),
            h0: None,
            h_max: f64::INFINITY,
            max_steps: 500_000,
            t_stop: None,
            linear_solver: LinearSolverKind::Auto,
            max_newton_iters: 7,
            jacobian_rate: 1e-3,
            keep_step_ratio: 1.2,
            refactor_ratio: 0.0,
            newton_tol: None,
            max_failures: 20,
            condense_max_entries: 0,
            concurrent_min_unknowns: 400,
            check_jacobian: false,
        }
    }
}

impl RadauOptions {
    /// The default options with these tolerances.
    pub fn with_tolerances(rtol: f64, atol: Tolerance) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }
}
