//! One integration of a race [`Case`] to its end time by one solver, timed, with its work
//! counters: msph's BDF and Radau IIA, diffsol's BDF and ESDIRK34 (dense `FaerLU` for the
//! dense systems, `FaerSparseLU` for the sparse ones).

use crate::diffsol_eqn::MsphEqn;
use crate::race_problems::Case;
use diffsol::{
    FaerLU, FaerMat, FaerSparseLU, FaerSparseMat, OdeSolverMethod, OdeSolverStopReason, Vector,
};
use msph::ode::{
    Advance, Bdf, BdfOptions, Integrator, OdeSystem, Radau, RadauOptions, RhsError, Tolerance,
};
use msph::sparse::SparsityPattern;
use std::cell::Cell;
use std::rc::Rc;
use std::time::Instant;

/// The solvers of the race.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// msph's variable-order BDF.
    MsphBdf,
    /// msph's Radau IIA (order 5).
    MsphRadau,
    /// diffsol's BDF (NDF formulas, ode15s-like).
    DiffsolBdf,
    /// diffsol's ESDIRK34.
    DiffsolEsdirk,
}

impl Solver {
    /// All four.
    pub const ALL: [Solver; 4] = [
        Solver::MsphBdf,
        Solver::MsphRadau,
        Solver::DiffsolBdf,
        Solver::DiffsolEsdirk,
    ];
    /// The name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Solver::MsphBdf => "msph-bdf",
            Solver::MsphRadau => "msph-radau",
            Solver::DiffsolBdf => "diffsol-bdf",
            Solver::DiffsolEsdirk => "diffsol-esdirk34",
        }
    }
    /// By name.
    pub fn by_name(s: &str) -> Option<Solver> {
        Self::ALL.into_iter().find(|v| v.name() == s)
    }
}

/// What one integration produced.
#[derive(Clone, Debug)]
pub struct Run {
    /// The state at the end time.
    pub y: Vec<f64>,
    /// Wall seconds (solver set-up and integration).
    pub wall: f64,
    /// CPU seconds of the process over the same span (equal to the wall on an idle machine,
    /// single-threaded; below it when other processes share the cores).
    pub cpu: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Factorisations (msph) / linear-solver set-ups (diffsol).
    pub factorizations: usize,
    /// Newton iterations.
    pub newton_iters: usize,
    /// Right-hand-side calls.
    pub rhs_calls: usize,
    /// Jacobian evaluations.
    pub jac_evals: usize,
    /// Rejected steps (error test).
    pub rejected: usize,
    /// Seconds in the right-hand side.
    pub rhs_s: f64,
    /// Seconds in the analytic Jacobian.
    pub jac_s: f64,
    /// msph only: seconds assembling and factorising `M`, and solving with it.
    pub factor_solve_s: Option<(f64, f64)>,
}

/// CPU seconds used by this process so far.
pub fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec to write; the clock id is a constant of the platform.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_PROCESS_CPUTIME_ID is available on Linux");
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

/// Time spent in a system's right-hand side and Jacobian.
#[derive(Default)]
struct Clock {
    rhs: Cell<f64>,
    jac: Cell<f64>,
}

/// A system whose right-hand side and Jacobian are timed into a shared [`Clock`].
struct Timed {
    sys: Box<dyn OdeSystem>,
    clock: Rc<Clock>,
}

impl Timed {
    fn new(sys: Box<dyn OdeSystem>) -> (Self, Rc<Clock>) {
        let clock = Rc::new(Clock::default());
        (
            Self {
                sys,
                clock: clock.clone(),
            },
            clock,
        )
    }
}

impl OdeSystem for Timed {
    fn len(&self) -> usize {
        self.sys.len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let s = Instant::now();
        let r = self.sys.rhs(t, y, f);
        self.clock
            .rhs
            .set(self.clock.rhs.get() + s.elapsed().as_secs_f64());
        r
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        self.sys.jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        let s = Instant::now();
        let r = self.sys.jacobian(t, y, j);
        self.clock
            .jac
            .set(self.clock.jac.get() + s.elapsed().as_secs_f64());
        r
    }
}

/// Integrates `case` to its end time with `solver` at `rtol` (and the case's `atol(rtol)`).
///
/// # Errors
/// The solver's failure, as text.
pub fn run(case: &Case, solver: Solver, rtol: f64) -> Result<Run, String> {
    let atol = case.atol(rtol);
    match solver {
        Solver::MsphBdf | Solver::MsphRadau => msph_run(case, solver, rtol, atol),
        Solver::DiffsolBdf | Solver::DiffsolEsdirk => {
            if case.dense {
                diffsol_dense(case, solver == Solver::DiffsolBdf, rtol, atol)
            } else {
                diffsol_sparse(case, solver == Solver::DiffsolBdf, rtol, atol)
            }
        }
    }
}

fn msph_run(case: &Case, solver: Solver, rtol: f64, atol: f64) -> Result<Run, String> {
    let (sys, clock) = Timed::new(case.system());
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let tol = Tolerance::Scalar(atol);
    let mut integ: Box<dyn Integrator<System = Timed>> = match solver {
        Solver::MsphBdf => {
            let opts = BdfOptions::with_tolerances(rtol, tol).t_stop(case.t_end);
            Box::new(Bdf::new(sys, 0.0, &case.y0, opts).map_err(|e| e.to_string())?)
        }
        _ => {
            let o = RadauOptions::with_tolerances(rtol, tol).t_stop(case.t_end);
            Box::new(Radau::new(sys, 0.0, &case.y0, o).map_err(|e| e.to_string())?)
        }
    };
    let y = match integ.advance_to(case.t_end).map_err(|e| e.to_string())? {
        Advance::Reached { y, .. } => y,
        Advance::Event { .. } => return Err("unexpected event".into()),
    };
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let s = integ.stats();
    let lt = integ.solve_timings();
    Ok(Run {
        rhs_s: clock.rhs.get(),
        jac_s: clock.jac.get(),
        factor_solve_s: Some((lt.factor.as_secs_f64(), lt.solve.as_secs_f64())),
        y,
        wall,
        cpu,
        steps: s.steps,
        factorizations: s.factorizations,
        newton_iters: s.newton_iters,
        rhs_calls: s.rhs_calls,
        jac_evals: s.jac_evals,
        rejected: s.rejected_steps,
    })
}

macro_rules! diffsol_runner {
    ($name:ident, $mat:ty, $ls:ty) => {
        fn $name(case: &Case, bdf: bool, rtol: f64, atol: f64) -> Result<Run, String> {
            let (sys, clock) = Timed::new(case.system());
            let t0 = Instant::now();
            let c0 = cpu_seconds();
            let problem = MsphEqn::<$mat, _>::new(sys, &case.y0).problem(rtol, atol);
            let e = |e: diffsol::error::DiffsolError| e.to_string();
            let (y, st) = if bdf {
                let mut s = problem.bdf::<$ls>().map_err(e)?;
                s.set_stop_time(case.t_end).map_err(e)?;
                while !matches!(s.step().map_err(e)?, OdeSolverStopReason::TstopReached) {}
                (s.state().y.clone_as_vec(), s.get_statistics().clone())
            } else {
                let mut s = problem.esdirk34::<$ls>().map_err(e)?;
                s.set_stop_time(case.t_end).map_err(e)?;
                while !matches!(s.step().map_err(e)?, OdeSolverStopReason::TstopReached) {}
                (s.state().y.clone_as_vec(), s.get_statistics().clone())
            };
            let wall = t0.elapsed().as_secs_f64();
            let cpu = cpu_seconds() - c0;
            Ok(Run {
                cpu,
                rhs_s: clock.rhs.get(),
                jac_s: clock.jac.get(),
                factor_solve_s: None,
                y,
                wall,
                steps: st.number_of_steps,
                factorizations: st.number_of_linear_solver_setups,
                newton_iters: st.number_of_nonlinear_solver_iterations,
                rhs_calls: problem.eqn.rhs_calls.get(),
                jac_evals: problem.eqn.jac_evals.get(),
                rejected: st.number_of_error_test_failures,
            })
        }
    };
}

diffsol_runner!(diffsol_dense, FaerMat<f64>, FaerLU<f64>);
diffsol_runner!(diffsol_sparse, FaerSparseMat<f64>, FaerSparseLU<f64>);
