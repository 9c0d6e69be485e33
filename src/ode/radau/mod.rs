//! The three-stage Radau IIA method of order 5 (Hairer and Wanner, *Solving Ordinary
//! Differential Equations II*, Sec. IV.8, and their code RADAU5), beside [`Bdf`](super::Bdf)
//! with the same interfaces: [`OdeSystem`] with its pattern and Jacobian, [`Tolerance`](super::Tolerance),
//! events, dense output, [`Advance`] and `Clone` snapshots.
//!
//! # The method
//!
//! * **Collocation.** The stage increments `Z = (z_1, z_2, z_3)`, `z_i = Y_i - y_n`, solve
//!   `Z = h (A ⊗ I) F(Z)`, `F_i = f(t_n + c_i h, y_n + z_i)`, with the Radau IIA nodes
//!   `c = ((4 - √6)/10, (4 + √6)/10, 1)`; `y_{n+1} = y_n + z_3` (stiffly accurate). The method is
//!   A-stable and L-stable, of order 5 (stage order 3): eigenvalues on the imaginary axis
//!   (undamped waves) are integrated stably at any step size, where BDF3-5 are not.
//! * **Simplified Newton.** With `J ≈ df/dy` fixed, the iteration for `W = (T^{-1} ⊗ I) Z`
//!   decouples through the eigen-decomposition `A^{-1} = T Λ T^{-1}` (one real eigenvalue
//!   `γ̂ = 1/u_1`, a complex pair `α̂ ± i β̂`) into one real system `(γ̂/h I - J) ΔW_1 = r_1` and
//!   one complex system `((α̂ + i β̂)/h I - J)(ΔW_2 + i ΔW_3) = r_2 + i r_3` per iteration. With
//!   the sparse solver (and with `Auto` when the real matrix is banded) the complex one is
//!   factorised by faer's complex sparse LU; with the dense or banded solver it is solved as a
//!   real `2n x 2n` system with interleaved real and imaginary parts, which keeps the band
//!   (bandwidths `2k + 1`) at about twice the flops. With
//!   [`RadauOptions::condense_max_entries`] the complex Schur complement is factorised by the
//!   banded LU in complex arithmetic, its real and imaginary parts in separate planes, at about
//!   twice the cost of the real factorisation (the factorisation and solve times of a run are
//!   in [`Stats`](super::Stats) and [`SolveTimings`](super::linsolve::SolveTimings); on the
//!   benchmark problems: `cargo bench -p msph-bench --bench radau`). The two systems
//!   may be factorised and solved concurrently ([`RadauOptions::concurrent_min_unknowns`]).
//!   [`RadauOptions::refactor_ratio`] lets the factors of one step size serve nearby ones. The iteration stops when `θ/(1-θ) ||ΔW|| <= κ`,
//!   `κ = max(10 u / rtol', min(0.03, rtol'^{1/2}))`; it is abandoned (step halved) if the rate
//!   `θ >= 0.99`, and the step is cut early if the predicted error after `max_newton_iters`
//!   iterations would not reach `κ` (RADAU5's rules). The starting values extrapolate the last
//!   step's collocation polynomial.
//! * **Error estimate.** RADAU5's embedded estimate of order 3, filtered through the real
//!   matrix: `err = (γ̂/h I - J)^{-1} (f(t_n, y_n) + (e_1 z_1 + e_2 z_2 + e_3 z_3)/h)`, measured in
//!   the RMS norm with weights `1/(atol'_i + rtol' |y_i|)`. As in RADAU5 the user's tolerances
//!   are mapped to `rtol' = 0.1 rtol^{2/3}`, `atol' = rtol' atol / rtol`, which makes the global
//!   error of this order-3 estimate about `rtol` (the test set's accuracy tables show it). After
//!   a rejected (or the first) step a large estimate is recomputed with one more `f` (Hairer's
//!   improvement for stiff components).
//! * **Step size.** `h_new = h fac / err^{1/4}`, `fac = 0.9 (1 + 2 N_it)/(N_newt + 2 N_it)`,
//!   ratio in `[0.2, 8]`, with Gustafsson's predictive controller after accepted steps. The
//!   Jacobian is re-evaluated after a step whose Newton rate exceeded `jacobian_rate`; the step
//!   (and so the LU factors) is kept when the new ratio is in `[1, keep_step_ratio]`. A
//!   failure halves the step (a tenth after the first step's rejection).
//! * **Dense output** is the collocation polynomial of the last step, the cubic through `y_n`
//!   and the three stage values (RADAU5's `CONTR5`): continuous, exact at the nodes, and of the
//!   stage order 3 inside the step, where the step ends are of order 5. Measured on
//!   `y' = -y + cos t` over `[0, 10]` at `rtol = 1e-6` (test `dense_output`): the largest error
//!   at the step ends is `2.6e-8`, inside the steps `1.5e-6`, 56 times more (BDF's Nordsieck
//!   polynomial, of the step's order, is as accurate inside as at the ends there: `3.9e-6`
//!   both). So an output time inside a step is about `rtol`-accurate, not better; for output
//!   at the step ends' accuracy, set `t_stop` to the output time (the step lands on it).
//!   Events are located on the same polynomial by the Illinois method, as BDF does.
//!
//! # Example
//!
//! An undamped oscillator `x' = -ω y, y' = ω x`, `ω = 1000`, over 100 periods at `rtol = 1e-6`:
//!
//! ```
//! use msph::ode::{Advance, OdeSystem, Radau, RadauOptions, RhsError, Tolerance};
//!
//! struct Oscillator;
//! impl OdeSystem for Oscillator {
//!     fn len(&self) -> usize { 2 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = -1000.0 * y[1];
//!         f[1] = 1000.0 * y[0];
//!         Ok(())
//!     }
//! }
//! let opts = RadauOptions::with_tolerances(1e-6, Tolerance::Scalar(1e-6));
//! let mut radau = Radau::new(Oscillator, 0.0, &[1.0, 0.0], opts).unwrap();
//! let t = 0.2 * std::f64::consts::PI; // 100 periods
//! let Advance::Reached { y, .. } = radau.advance_to(t).unwrap() else { unreachable!() };
//! // The amplitude is kept: Radau IIA damps |R(i hω)| < 1 only at unresolved steps.
//! assert!((y[0] - 1.0).abs() < 1e-4 && y[1].abs() < 1e-3);
//! ```

mod complex;
mod condense;
mod matrices;
mod options;
mod output;
mod state;
mod step;

pub use options::RadauOptions;

/// How often [`Radau`] factorised and solved its two Newton systems one after the other and
/// concurrently: `[sequential, concurrent]` counts of factorisation pairs and of solve pairs
/// (the Newton iterations' pairs; the error estimate's real solves are not counted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Concurrency {
    /// Factorisations of the pair, `[sequential, concurrent]`.
    pub factorisations: [usize; 2],
    /// Solves of the pair, `[sequential, concurrent]`.
    pub solves: [usize; 2],
}
pub use state::{RadauSnapshot, RadauState};

use super::events::{EventBook, EventRecord};
use super::jacobian::FdJacobian;
use super::linsolve::{IterationMatrix, SolveTimings};
use super::{Advance, LinearSolverKind, OdeError, OdeSystem, Stats};
use complex::ComplexMatrix;
use condense::Partition;
use matrices::Matrices;

/// The Radau IIA (order 5) coefficients in RADAU5's transformed form (its 20-digit values,
/// rounded to `f64` by the compiler).
#[allow(clippy::excessive_precision)]
mod tableau {
    /// `√6`.
    const SQ6: f64 = 2.449_489_742_783_178;
    /// The nodes `c_1, c_2` (`c_3 = 1`).
    pub const C1: f64 = (4.0 - SQ6) / 10.0;
    pub const C2: f64 = (4.0 + SQ6) / 10.0;
    pub const C1M1: f64 = C1 - 1.0;
    pub const C2M1: f64 = C2 - 1.0;
    pub const C1MC2: f64 = C1 - C2;
    /// The error estimate's weights `e_i` (RADAU5's `DD1..DD3`).
    pub const DD1: f64 = -(13.0 + 7.0 * SQ6) / 3.0;
    pub const DD2: f64 = (-13.0 + 7.0 * SQ6) / 3.0;
    pub const DD3: f64 = -1.0 / 3.0;
    /// `T` of `A^{-1} = T Λ T^{-1}` (RADAU5's values; `T32 = 1`, `T33 = 0`).
    pub const T: [[f64; 3]; 3] = [
        [
            9.123_239_487_089_294_279_2e-2,
            -0.141_255_295_020_954_208_43,
            -3.002_919_410_514_742_449_2e-2,
        ],
        [
            0.241_717_932_707_107_018_96,
            0.204_129_352_293_799_931_99,
            0.382_942_112_757_261_937_79,
        ],
        [0.966_048_182_615_092_936_19, 1.0, 0.0],
    ];
    /// `T^{-1}`.
    pub const TI: [[f64; 3]; 3] = [
        [
            4.325_579_890_063_155_351_0,
            0.339_199_251_815_809_869_54,
            0.541_770_539_935_874_871_19,
        ],
        [
            -4.178_718_591_551_904_727_3,
            -0.327_682_820_761_062_387_08,
            0.476_623_554_500_550_451_96,
        ],
        [
            -0.502_872_634_945_786_875_95,
            2.571_926_949_855_605_429_2,
            -0.596_039_204_828_224_924_97,
        ],
    ];
    /// The eigenvalues of `A^{-1}`: real `γ̂` and the pair `α̂ ± i β̂`.
    pub fn eigenvalues() -> (f64, f64, f64) {
        let (c81, c9) = (81f64.cbrt(), 9f64.cbrt());
        let u1 = (6.0 + c81 - c9) / 30.0;
        let alph = (12.0 - c81 + c9) / 60.0;
        let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
        let cno = alph * alph + beta * beta;
        (1.0 / u1, alph / cno, beta / cno)
    }
}

/// The three-stage Radau IIA integrator of order 5 (RADAU5's strategy); see the
/// [module documentation](crate::ode::radau).
pub struct Radau<S: OdeSystem + ?Sized> {
    opts: RadauOptions,
    /// `rtol'` and `atol'_i` (RADAU5's transformed tolerances).
    rtol: f64,
    atol: Vec<f64>,
    /// Newton stopping tolerance `κ`.
    fnewt: f64,
    /// `(γ̂, α̂, β̂)`.
    eig: (f64, f64, f64),
    st: RadauState,
    /// The two iteration matrices, with the condensation.
    mats: Matrices,
    /// The Jacobian's pattern (`None`: dense).
    jac_pattern: Option<crate::sparse::SparsityPattern>,
    fd: FdJacobian,
    work: step::Work,
    /// The event functions' kinds, recorded events and restart mask.
    events: EventBook,
    /// Last, so that `Radau<S>` coerces to `Radau<dyn OdeSystem>` ([`Radau::erased_mut`]).
    sys: S,
}

impl<S: OdeSystem> Radau<S> {
    /// Sets up the integration of `system` from `(t0, y0)`: queries the Jacobian pattern and
    /// prepares the linear solvers; no right-hand side is evaluated until the first step.
    pub fn new(system: S, t0: f64, y0: &[f64], options: RadauOptions) -> Result<Self, OdeError> {
        let n = system.len();
        let atol_user = options.common.validate(n, t0, y0)?;
        if options.max_newton_iters < 2 || options.max_failures == 0 {
            return Err(OdeError::bad(
                "max_newton_iters must be >= 2 and max_failures >= 1",
            ));
        }
        if !(options.keep_step_ratio >= 1.0
            && options.jacobian_rate > 0.0
            && (0.0..1.0).contains(&options.refactor_ratio))
        {
            return Err(OdeError::bad(format!(
                "need keep_step_ratio >= 1 ({}), jacobian_rate > 0 ({}), 0 <= refactor_ratio < 1 ({})",
                options.keep_step_ratio, options.jacobian_rate, options.refactor_ratio
            )));
        }
        // RADAU5's tolerance transformation (its rtol > 0 path; rtol = 0 keeps atol as is).
        let rtol_user = options.common.rtol.max(10.0 * super::UROUND);
        let rtol = 0.1 * rtol_user.powf(2.0 / 3.0);
        let atol: Vec<f64> = atol_user.iter().map(|a| rtol * a / rtol_user).collect();
        let fnewt = options
            .newton_tol
            .unwrap_or((10.0 * super::UROUND / rtol).max(0.03f64.min(rtol.sqrt())));
        if !(fnewt > 0.0 && fnewt.is_finite()) {
            return Err(OdeError::bad(format!(
                "newton_tol = {fnewt} must be finite and > 0"
            )));
        }
        let pattern = system.jacobian_pattern();
        if let Some(p) = &pattern
            && (p.nrows() != n || p.ncols() != n)
        {
            return Err(OdeError::bad(format!(
                "Jacobian pattern is {}x{}, the system has {n} unknowns",
                p.nrows(),
                p.ncols()
            )));
        }
        if options.common.linear_solver == LinearSolverKind::Banded && pattern.is_none() && n > 0 {
            return Err(OdeError::bad("the banded solver needs a Jacobian pattern"));
        }
        let part = match (&pattern, options.common.linear_solver) {
            (
                Some(p),
                LinearSolverKind::Auto | LinearSolverKind::Banded | LinearSolverKind::SparseLu,
            ) => Partition::detect(p, options.condense_max_entries),
            _ => None,
        };
        let s_pattern = part.as_ref().map(|p| p.s_pattern.clone());
        let (m, m_pattern) = match &s_pattern {
            Some(sp) => (sp.nrows(), Some(sp)),
            None => (n, pattern.as_ref()),
        };
        // The complex matrix: about 9 times the real one when dense (the 2n x 2n interleaved
        // LU and its index), 4 times when banded (interleaved or in two planes), twice when
        // sparse (complex values).
        let real_bytes = super::linsolve::matrix_bytes(options.common.linear_solver, m, m_pattern);
        let complex_factor =
            match super::linsolve::resolve_kind(options.common.linear_solver, m, m_pattern) {
                LinearSolverKind::Dense | LinearSolverKind::Auto => 10,
                LinearSolverKind::Banded => 5,
                LinearSolverKind::SparseLu => 3,
            };
        let bytes = real_bytes
            .saturating_mul(complex_factor)
            .saturating_add(super::linsolve::jacobian_bytes(n, pattern.as_ref()));
        super::linsolve::check_memory(n, options.common.linear_solver, m_pattern, bytes)?;
        let real = IterationMatrix::new(options.common.linear_solver, m, m_pattern)
            .map_err(OdeError::bad)?;
        // With `Auto`, a banded real matrix gets a complex sparse LU: faer's complex
        // factorisation costs about a quarter of the banded LU of the interleaved real form
        // (measured on the 2210-unknown shear band, bandwidths 16).
        let complex_kind = match (options.common.linear_solver, real.kind()) {
            (LinearSolverKind::Auto, LinearSolverKind::Banded) => LinearSolverKind::SparseLu,
            (_, k) => k,
        };
        // Condensed: the Schur complement is complex, so it is factorised in complex
        // arithmetic, by the banded LU where the real one is banded (on the shear band's
        // condensed bandwidths, 18, a quarter of faer's complex sparse LU's time).
        let complex = match (&s_pattern, real.kind()) {
            (Some(sp), LinearSolverKind::Banded) => Ok(ComplexMatrix::banded(sp)),
            (Some(_), _) => ComplexMatrix::new(LinearSolverKind::SparseLu, m, m_pattern),
            (None, _) => ComplexMatrix::new(complex_kind, m, m_pattern),
        }
        .map_err(OdeError::bad)?;
        debug_assert!(part.is_none() || complex.is_native());
        let mats = Matrices::new(real, complex, part, m, options.concurrent_min_unknowns);
        let fd = FdJacobian::new(n, pattern.as_ref());
        let jac_len = pattern.as_ref().map_or(n * n, |p| p.nnz());
        let mut st = RadauState::initial(t0, y0, jac_len, system.num_events());
        st.stats.jacobian_colors = fd.num_colors();
        Ok(Self {
            events: EventBook::new(&system),
            sys: system,
            opts: options,
            rtol,
            atol,
            fnewt,
            eig: tableau::eigenvalues(),
            st,
            mats,
            jac_pattern: pattern,
            fd,
            work: step::Work::new(n),
        })
    }

    /// Continues from a snapshot taken by [`Self::snapshot`] of an integrator with the same
    /// system and options: the factorisations are recomputed from the saved Jacobian and step
    /// size, so the run continues bit for bit. A snapshot whose arrays do not fit is refused.
    pub fn from_snapshot(
        system: S,
        snapshot: RadauSnapshot,
        options: RadauOptions,
    ) -> Result<Self, OdeError> {
        let n = system.len();
        if snapshot.n != n || snapshot.y.len() != n {
            return Err(OdeError::bad(format!(
                "snapshot of {} unknowns ({} values of y), the system has {n}",
                snapshot.n,
                snapshot.y.len()
            )));
        }
        let mut r = Self::new(system, snapshot.t, &snapshot.y, options)?;
        r.restore(snapshot)?;
        Ok(r)
    }

    /// Continues this integrator (its system and options) from `snapshot`, with the checks of
    /// [`Self::from_snapshot`] (a snapshot that fails them leaves the integrator as it was).
    /// The snapshot holds no tolerances: restoring one taken with other `rtol` / `atol`
    /// continues its state under the new tolerances (not the run it came from).
    pub fn restore(&mut self, snapshot: RadauSnapshot) -> Result<(), OdeError> {
        let n = self.st.n;
        if snapshot.n != n || snapshot.y.len() != n {
            return Err(OdeError::bad(format!(
                "snapshot of {} unknowns ({} values of y), the system has {n}",
                snapshot.n,
                snapshot.y.len()
            )));
        }
        snapshot.check_shape(n, self.st.jac.len(), self.st.g_prev.len())?;
        let factored = snapshot.h_factored;
        self.st = snapshot;
        self.set_ewt();
        self.events = EventBook::new(&self.sys);
        if factored > 0.0 && self.st.jac_valid {
            self.factor(factored).map_err(|m| self.linear_error(m))?;
            // Recomputing the factors is not new work of the run.
            self.st.stats.factorizations -= 1;
        } else {
            self.st.h_factored = 0.0;
        }
        Ok(())
    }

    /// The integrator's state, to continue from with [`Self::from_snapshot`].
    pub fn snapshot(&self) -> RadauSnapshot {
        self.st.clone()
    }
    /// Gives the system back.
    pub fn into_system(self) -> S {
        self.sys
    }

    /// The integrator with its system behind `dyn OdeSystem`: the stepping code is written for
    /// that one type, so it is compiled once, in this crate, for every system (as
    /// [`Bdf`](crate::ode::Bdf)'s).
    fn erased_mut(&mut self) -> &mut Radau<dyn OdeSystem + '_> {
        self
    }

    /// As [`Self::erased_mut`], shared.
    fn erased(&self) -> &Radau<dyn OdeSystem + '_> {
        self
    }

    /// Evaluates the collocation polynomial of the last step at `t` in `[t() - h_last, t()]`
    /// (RADAU5's `CONTR5`; of order 3, exact at the nodes).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        self.erased().interpolate_dyn(t, out)
    }

    /// Steps until `t() >= t_out` (or `t_stop`) and returns the interpolated solution at `t_out`
    /// (at `t_stop` if that comes first), or the first event before it; as
    /// [`Bdf::advance_to`](crate::ode::Bdf::advance_to): steps are never shortened for output
    /// times, only to land on `t_stop`, and after an event the next call continues from it.
    pub fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        self.erased_mut().advance_to_dyn(t_out)
    }

    /// Takes one step and returns the time reached (events are not searched; the next
    /// [`Self::advance_to`] searches the last step only).
    pub fn step(&mut self) -> Result<f64, OdeError> {
        self.erased_mut().step_dyn()
    }

    /// Restarts the integration at `t` from the state `y` (after a terminal event whose
    /// handler changes the state), as [`Bdf::reset`](crate::ode::Bdf::reset): the collocation
    /// history and the step size are discarded, a new initial step is chosen, the Jacobian is
    /// re-evaluated, the counters go on, and the function of a terminal event at `t` is masked
    /// until the end of the first step.
    ///
    /// # Errors
    /// [`OdeError::BadInput`] for a `y` of the wrong length or not finite, or a `t` outside
    /// the last step or after `t_stop`.
    pub fn reset(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        self.erased_mut().reset_dyn(t, y)
    }

    /// Takes the non-terminal events passed since the last call, earliest first.
    pub fn take_events(&mut self) -> Vec<EventRecord> {
        std::mem::take(&mut self.events.log)
    }
}

impl<S: OdeSystem + ?Sized> Radau<S> {
    /// The current time (end of the last step).
    pub fn t(&self) -> f64 {
        self.st.t
    }
    /// The solution at [`Self::t`].
    pub fn y(&self) -> &[f64] {
        &self.st.y
    }
    /// The step size to be attempted next (0 before the start).
    pub fn h(&self) -> f64 {
        self.st.h
    }
    /// The step size of the last successful step (0 before the first).
    pub fn last_step(&self) -> f64 {
        self.st.h_old
    }
    /// Work counters (`factorizations` counts the pair of real and complex factorisations).
    pub fn stats(&self) -> &Stats {
        &self.st.stats
    }
    /// Time spent factorising and solving with the real `n x n` and the complex (interleaved
    /// `2n x 2n`) matrix, separately; not part of a snapshot.
    pub fn solve_timings_by_matrix(&self) -> (SolveTimings, SolveTimings) {
        (self.mats.real.timings(), self.mats.complex.timings())
    }
    /// Wall-clock time spent factorising and solving, both matrices together, with the
    /// condensation's eliminations and back substitutions (where the two matrices are handled
    /// concurrently, their times overlap and this is less than the sum of
    /// [`Self::solve_timings_by_matrix`]); `solves` counts the systems solved. Not part of a
    /// snapshot.
    pub fn solve_timings(&self) -> SolveTimings {
        self.mats.timings()
    }
    /// The system.
    pub fn system(&self) -> &S {
        &self.sys
    }
    /// The system, mutable (changing it between steps changes the problem).
    pub fn system_mut(&mut self) -> &mut S {
        &mut self.sys
    }
    /// Marks the Jacobian as out of date (call it after changing `df/dy` through
    /// [`Self::system_mut`]).
    pub fn invalidate_jacobian(&mut self) {
        self.st.jac_valid = false;
        self.st.jac_current = false;
        self.st.h_factored = 0.0;
    }
    /// The options in use.
    pub fn options(&self) -> &RadauOptions {
        &self.opts
    }
    /// The linear solver of the real matrix (the complex one uses the same, except that with
    /// [`LinearSolverKind::Auto`] a banded real matrix goes with a complex sparse LU).
    pub fn linear_solver(&self) -> LinearSolverKind {
        self.mats.real.kind()
    }

    /// Factorises both iteration matrices for the step size `h`.
    fn factor(&mut self, h: f64) -> Result<(), String> {
        self.st.h_factored = 0.0;
        self.st.stats.factorizations += 1;
        self.mats.factor(self.eig, h, &self.st.jac)?;
        self.st.h_factored = h;
        Ok(())
    }

    /// How often the two Newton systems were handled one after the other and concurrently
    /// ([`RadauOptions::concurrent_min_unknowns`]); not part of a snapshot.
    pub fn concurrency(&self) -> Concurrency {
        let [f, s] = self.mats.concurrency_counts();
        Concurrency {
            factorisations: f,
            solves: s,
        }
    }

    /// How many unknowns the Newton systems eliminate locally
    /// ([`RadauOptions::condense_max_entries`]; 0: none).
    pub fn condensed_unknowns(&self) -> usize {
        self.mats.condensed_unknowns()
    }

    /// The error for a failed factorisation.
    fn linear_error(&self, message: String) -> OdeError {
        OdeError::LinearSolver {
            t: self.st.t,
            h: self.st.h,
            order: 5,
            message,
            worst: Vec::new(),
        }
    }
}
