//! The BDF integrator (see the [module documentation](super) for the method), in parts:
//!
//! * [`options`]: the options and their validation;
//! * [`state`]: everything that evolves, one `Clone` type that is also the snapshot;
//! * [`start`]: the initial step and the first Nordsieck row;
//! * [`nordsieck`]: the Nordsieck array's operations (rescale, predict, correct, order change)
//!   and the method's coefficients;
//! * [`newton`]: the corrector iteration and the iteration matrix;
//! * [`step`]: one step, its local error test and the recovery from failures;
//! * [`select`]: the next step size and order;
//! * [`stability`]: stability limit detection;
//! * [`output`]: the dense output, and output times, events and restarts through the path
//!   both integrators share (`ode::advance`);
//! * [`snapshot`]: taking a snapshot and continuing from one.

mod newton;
mod nordsieck;
mod options;
mod output;
mod select;
mod snapshot;
mod stability;
mod start;
mod state;
mod step;

pub use options::{BdfOptions, NewtonKind};
pub use state::{BdfSnapshot, BdfState, Stats};

use super::events::{EventBook, EventRecord};
use super::jacobian::FdJacobian;
use super::linsolve::{self, IterationMatrix};
use super::{Advance, LinearSolverKind, OdeError, OdeSystem};

/// Variable-order, variable-step BDF integrator (orders 1-5, Nordsieck form, CVODE's strategy).
pub struct Bdf<S: OdeSystem + ?Sized> {
    opts: BdfOptions,
    /// `atol_i` per component.
    atol: Vec<f64>,
    /// Everything that evolves (and is saved in a snapshot).
    st: BdfState,
    /// `M = I - γ J` and its factors (`None` for fixed-point iteration).
    matrix: Option<IterationMatrix>,
    /// The finite-difference Jacobian's colouring (`None` for fixed-point iteration).
    fd: Option<FdJacobian>,
    work: Work,
    /// The event functions' kinds, recorded events and restart mask.
    events: EventBook,
    /// Last, so that `Bdf<S>` coerces to `Bdf<dyn OdeSystem>` ([`Bdf::erased_mut`]).
    sys: S,
}

/// Scratch vectors, overwritten before they are read within a step (not part of the state).
struct Work {
    /// `f` at the current iterate.
    ftemp: Vec<f64>,
    /// The current iterate `y_n^(m)`.
    ycur: Vec<f64>,
    /// The Newton residual / correction, and other temporaries.
    tempv: Vec<f64>,
}

impl<S: OdeSystem> Bdf<S> {
    /// Sets up the integration of `system` from `(t0, y0)`. Queries the Jacobian pattern and
    /// prepares the linear solver (symbolic analysis, colouring); no right-hand side is evaluated
    /// until the first step.
    pub fn new(system: S, t0: f64, y0: &[f64], options: BdfOptions) -> Result<Self, OdeError> {
        let n = system.len();
        let atol = options::validate(n, t0, y0, &options)?;
        let qmax = options.fixed_order.unwrap_or(options.max_order);
        let q = options.fixed_order.unwrap_or(1);
        let (matrix, fd, jac_len) = Self::linear_setup(&system, n, &options)?;
        let ne = system.num_events();
        let mut st = BdfState::initial(t0, y0, qmax, q, jac_len, ne);
        if options.fixed_order.is_some() {
            st.hold_order();
        }
        st.stats.jacobian_colors = fd.as_ref().map_or(0, |f| f.num_colors());
        st.set_ewt(options.common.rtol, &atol);
        Ok(Self {
            events: EventBook::new(&system),
            sys: system,
            opts: options,
            atol,
            st,
            matrix,
            fd,
            work: Work {
                ftemp: vec![0.0; n],
                ycur: vec![0.0; n],
                tempv: vec![0.0; n],
            },
        })
    }

    /// The iteration matrix, the finite-difference Jacobian and the number of Jacobian values
    /// for `options.newton` and `options.common.linear_solver`.
    #[allow(clippy::type_complexity)]
    fn linear_setup(
        system: &S,
        n: usize,
        options: &BdfOptions,
    ) -> Result<(Option<IterationMatrix>, Option<FdJacobian>, usize), OdeError> {
        if options.newton == NewtonKind::FixedPoint {
            return Ok((None, None, 0));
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
        let bytes = linsolve::matrix_bytes(options.common.linear_solver, n, pattern.as_ref())
            .saturating_add(linsolve::jacobian_bytes(n, pattern.as_ref()));
        linsolve::check_memory(n, options.common.linear_solver, pattern.as_ref(), bytes)?;
        let m = IterationMatrix::new(options.common.linear_solver, n, pattern.as_ref())
            .map_err(OdeError::bad)?;
        let fd = FdJacobian::new(n, pattern.as_ref());
        let nv = pattern.as_ref().map_or(n * n, |p| p.nnz());
        Ok((Some(m), Some(fd), nv))
    }

    /// Gives the system back.
    pub fn into_system(self) -> S {
        self.sys
    }

    /// The integrator with its system behind `dyn OdeSystem`. The stepping code is written for
    /// that one type, so it is compiled once, in this crate, for every system (`Bdf<S>` only
    /// forwards to it): a system call through `dyn` costs one indirect call per right-hand side
    /// or Jacobian evaluation.
    fn erased_mut(&mut self) -> &mut Bdf<dyn OdeSystem + '_> {
        self
    }

    /// As [`Self::erased_mut`], shared.
    fn erased(&self) -> &Bdf<dyn OdeSystem + '_> {
        self
    }

    /// Initialises the Nordsieck history from known derivatives: `derivs[k]` is `y^(k+1)(t0)`,
    /// so `z_j = h^j derivs[j-1] / j!` for `j = 1..=min(order, derivs.len())`. Only before the
    /// first step. With it, a run at a fixed order starts at full accuracy (order tests).
    pub fn set_history_derivatives(&mut self, derivs: &[Vec<f64>]) -> Result<(), OdeError> {
        self.erased_mut().set_history_derivatives_dyn(derivs)
    }

    /// Takes one internal step and returns the time reached (events are not searched; the
    /// next [`Self::advance_to`] searches the last step only).
    pub fn step(&mut self) -> Result<f64, OdeError> {
        self.erased_mut().step_dyn()?;
        Ok(self.st.t)
    }

    /// Restarts the integration at `t` from the state `y`, e.g. after a terminal event at `t`
    /// whose handler changes the state (a bounce, a switch): the step history is discarded,
    /// the next step starts at order 1 with a new initial step (as [`Self::new`] would, the
    /// counters go on), and the Jacobian is re-evaluated. `t` must lie in the last step
    /// (an event's time does). If the last terminal event was at `t`, its function is masked
    /// until the end of the first step: the state's leaving that root is not a new event.
    ///
    /// # Errors
    /// [`OdeError::BadInput`] for a `y` of the wrong length or not finite, or a `t` outside
    /// the last step or after `t_stop`.
    pub fn reset(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        self.erased_mut().reset_dyn(t, y)
    }

    /// Evaluates the Nordsieck polynomial of the last step at `t` in `[t() - h_last, t()]`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        self.erased().interpolate_dyn(t, out)
    }

    /// Steps until `t() >= t_out` (or `t_stop`) and returns the interpolated solution at `t_out`
    /// (at `t_stop` if that comes first: then `Reached { t: t_stop, .. }`), or the first event
    /// before it. Steps are never shortened for output times, only to land on `t_stop`. After an
    /// event, the next call continues from it without reporting it again. `t_out` may lie
    /// anywhere at or after the start of the last step (output times inside a step already taken
    /// are interpolated without stepping); it is an error before that.
    pub fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        self.erased_mut().advance_to_dyn(t_out)
    }
}

impl<S: OdeSystem + ?Sized> Bdf<S> {
    /// The current time (end of the last step).
    pub fn t(&self) -> f64 {
        self.st.t
    }
    /// The solution at [`Self::t`].
    pub fn y(&self) -> &[f64] {
        &self.st.zn[0]
    }
    /// The step size to be attempted next (0 before the start).
    pub fn h(&self) -> f64 {
        if self.st.nst > 0 {
            self.st.hprime
        } else {
            self.st.h
        }
    }
    /// The step size of the last successful step (0 before the first).
    pub fn last_step(&self) -> f64 {
        self.st.hu
    }
    /// The order of the last step (the order to be used next before the first step).
    pub fn order(&self) -> usize {
        self.st.q
    }
    /// Work counters.
    pub fn stats(&self) -> &Stats {
        &self.st.stats
    }
    /// The system.
    pub fn system(&self) -> &S {
        &self.sys
    }
    /// The system, mutable (changing it between steps changes the problem: if `f` jumps, reset).
    pub fn system_mut(&mut self) -> &mut S {
        &mut self.sys
    }
    /// Marks the Jacobian as out of date, so that it is re-evaluated at the next step (call it
    /// after changing the system through [`Self::system_mut`] in a way that changes `df/dy`).
    pub fn invalidate_jacobian(&mut self) {
        self.st.jac_valid = false;
        self.st.factored = false;
    }
    /// Takes the non-terminal events passed since the last call (see
    /// [`EventKind::terminal`](crate::ode::EventKind::terminal)), earliest first.
    pub fn take_events(&mut self) -> Vec<EventRecord> {
        std::mem::take(&mut self.events.log)
    }
    /// Whether the Jacobian was found poor: a fresh finite-difference Jacobian on the system's
    /// pattern left the corrector contracting slowly, so the pattern probably misses entries
    /// ([`check_jacobian`](crate::ode::check_jacobian) names them). From then on the corrector
    /// accepts only well-converged iterates (slower, never less accurate); with a complete
    /// pattern this stays `false` and the corrector is CVODE's.
    pub fn poor_jacobian_detected(&self) -> bool {
        self.st.poor_jacobian
    }

    /// The options in use.
    pub fn options(&self) -> &BdfOptions {
        &self.opts
    }
    /// The linear solver in use (`None` for fixed-point iteration).
    pub fn linear_solver(&self) -> Option<LinearSolverKind> {
        self.matrix.as_ref().map(|m| m.kind())
    }

    /// Time spent factorising and solving with the iteration matrix (`None` for fixed-point
    /// iteration); not part of a snapshot.
    pub fn solve_timings(&self) -> Option<super::linsolve::SolveTimings> {
        self.matrix.as_ref().map(|m| m.timings())
    }

    /// Sets the error weights from the current solution.
    fn set_ewt(&mut self) {
        self.st.set_ewt(self.opts.common.rtol, &self.atol);
    }
}
