//! One integration of a race [`Case`] to its end time by one solver, timed, with its work
//! counters: msph's BDF and Radau IIA, diffsol's BDF and ESDIRK34 (dense `FaerLU` for the
//! dense systems, `FaerSparseLU` for the sparse ones).

use crate::diffsol_eqn::MsphEqn;
use crate::race_problems::Case;
use diffsol::{
    FaerLU, FaerMat, FaerSparseLU, FaerSparseMat, OdeSolverMethod, OdeSolverStopReason, Vector,
};
use msph::ode::{Advance, Bdf, BdfOptions, Integrator, Radau, RadauOptions, Tolerance};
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
    let sys = case.system();
    let t0 = Instant::now();
    let tol = Tolerance::Scalar(atol);
    let mut integ: Box<dyn Integrator<System = Box<dyn msph::ode::OdeSystem>>> = match solver {
        Solver::MsphBdf => {
            let opts = BdfOptions {
                rtol,
                atol: tol,
                t_stop: Some(case.t_end),
                ..Default::default()
            };
            Box::new(Bdf::new(sys, 0.0, &case.y0, opts).map_err(|e| e.to_string())?)
        }
        _ => {
            let mut o = RadauOptions::with_tolerances(rtol, tol);
            o.t_stop = Some(case.t_end);
            Box::new(Radau::new(sys, 0.0, &case.y0, o).map_err(|e| e.to_string())?)
        }
    };
    let y = match integ.advance_to(case.t_end).map_err(|e| e.to_string())? {
        Advance::Reached { y, .. } => y,
        Advance::Event { .. } => return Err("unexpected event".into()),
    };
    let wall = t0.elapsed().as_secs_f64();
    let s = integ.stats();
    Ok(Run {
        y,
        wall,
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
            let sys = case.system();
            let t0 = Instant::now();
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
            Ok(Run {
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
