//! The options of the Radau IIA integrator.

use crate::ode::options::{option_setters, step_option_setters};
use crate::ode::StepOptions;

/// Options of [`Radau`](super::Radau): the [`StepOptions`] both integrators share and Radau's
/// own, built as [`BdfOptions`](crate::ode::BdfOptions) are, from `Default` (or
/// [`RadauOptions::with_tolerances`]) with the setters:
///
/// ```
/// use msph::ode::{BdfOptions, RadauOptions, Tolerance};
/// let r = RadauOptions::default().rtol(1e-8).atol(Tolerance::Scalar(1e-10));
/// let b = BdfOptions::default().rtol(1e-8).atol(Tolerance::Scalar(1e-10));
/// assert_eq!(r, RadauOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)));
/// assert_eq!(r.common, b.common);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RadauOptions {
    /// The options both integrators share (tolerances, step limits, `t_stop`, linear solver of
    /// both iteration matrices, Jacobian check).
    pub common: StepOptions,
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
}

impl Default for RadauOptions {
    fn default() -> Self {
        Self {
            common: StepOptions::default(),
            max_newton_iters: 7,
            jacobian_rate: 1e-3,
            keep_step_ratio: 1.2,
            refactor_ratio: 0.0,
            newton_tol: None,
            max_failures: 20,
            condense_max_entries: 0,
            concurrent_min_unknowns: 400,
        }
    }
}

impl RadauOptions {
    step_option_setters!();

    option_setters! {
        /// Sets [`RadauOptions::max_newton_iters`].
        max_newton_iters(max_newton_iters): usize;
        /// Sets [`RadauOptions::jacobian_rate`].
        jacobian_rate(jacobian_rate): f64;
        /// Sets [`RadauOptions::keep_step_ratio`].
        keep_step_ratio(keep_step_ratio): f64;
        /// Sets [`RadauOptions::refactor_ratio`].
        refactor_ratio(refactor_ratio): f64;
        /// Sets [`RadauOptions::newton_tol`].
        newton_tol(newton_tol): f64 as Some;
        /// Sets [`RadauOptions::max_failures`].
        max_failures(max_failures): usize;
        /// Sets [`RadauOptions::condense_max_entries`].
        condense_max_entries(condense_max_entries): usize;
        /// Sets [`RadauOptions::concurrent_min_unknowns`].
        concurrent_min_unknowns(concurrent_min_unknowns): usize;
    }
}
