//! The options of the Krylov solvers, the report of a converged solve, and the errors.

use crate::sparse::CsrMatrix;
use thiserror::Error;

/// Why a Krylov solve or a preconditioner set-up failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KrylovError {
    /// The matrix is not square, or a vector's length does not match it.
    #[error("{what}: expected length {expected}, found {found}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A row has no stored diagonal entry (Jacobi and ILU(0) need one in every row).
    #[error("row {row} has no stored diagonal entry; store it (even if zero) or use another preconditioner")]
    MissingDiagonal {
        /// The row.
        row: usize,
    },
    /// A zero or non-finite pivot (diagonal of the matrix or of the incomplete factor `U`).
    #[error("row {row}: pivot {value} is zero or not finite; the preconditioner cannot be built, try Jacobi or Identity")]
    ZeroPivot {
        /// The row.
        row: usize,
        /// The pivot found.
        value: f64,
    },
    /// A scalar of the recurrence vanished or became non-finite, and a restart from the true
    /// residual did not help.
    #[error("{method} breakdown at iteration {iteration}: {quantity} = {value}; try GMRES or another preconditioner")]
    Breakdown {
        /// The method.
        method: &'static str,
        /// The iteration (counted from 1).
        iteration: usize,
        /// Which quantity.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// The iteration limit was reached. The iterate reached is left in `x`.
    #[error("not converged after {iterations} iterations: relative residual {relative_residual:.3e} > {target:.1e}; raise max_iter or use a better preconditioner")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// `||b - A x|| / ||b||` at the end.
        relative_residual: f64,
        /// The relative target `max(rtol, atol / ||b||)`.
        target: f64,
    },
    /// BiCGSTAB's residual grew: it first exceeded [`KrylovOptions::divergence_factor`] times
    /// the initial residual at iteration `first_exceeded = k`, and the solve had not
    /// converged by iteration `2 k` (or the residual overflowed). The iterate reached is left
    /// in `x`.
    #[error("{method} diverged: the residual first exceeded {factor:.0e} times the initial one at iteration {first_exceeded} and is {residual:.3e} times it at iteration {iteration}; the operator may have eigenvalues on both sides of the imaginary axis (check it with msph::audit), or use GMRES or a direct solve (msph::solve::SparseLu)")]
    Diverged {
        /// The method.
        method: &'static str,
        /// The iteration at which the solve stopped (counted from 1).
        iteration: usize,
        /// The first iteration whose residual exceeded the limit.
        first_exceeded: usize,
        /// The true residual `||b - A x||_2` at the stop over the initial one
        /// `||b - A x_0||_2` (infinite if it overflowed).
        residual: f64,
        /// The limit in force, [`KrylovOptions::divergence_factor`].
        factor: f64,
    },
    /// A full GMRES restart cycle ended with the residual above
    /// [`KrylovOptions::stagnation_ratio`] times the residual it began with: the restarted
    /// method makes (almost) no progress. The iterate reached is left in `x`.
    #[error("{method} stagnated: the restart cycle ending at iteration {iteration} cut the residual only to {reduction:.4} of its start (limit {limit}), relative residual {residual:.3e}; raise restart, use a better preconditioner (Ilu0), or a direct solve (msph::solve::SparseLu)")]
    Stagnated {
        /// The method.
        method: &'static str,
        /// The iteration (inner iterations over all cycles) at which the cycle ended.
        iteration: usize,
        /// The true relative residual `||b - A x||_2 / ||b||_2` at the stop.
        residual: f64,
        /// The cycle's residual at its end over the residual at its start.
        reduction: f64,
        /// The limit in force, [`KrylovOptions::stagnation_ratio`].
        limit: f64,
    },
    /// A bad option.
    #[error("{name} = {value}: {why}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        why: &'static str,
    },
}

/// Options of the Krylov solvers: `KrylovOptions::default().rtol(1e-9).restart(30)`.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct KrylovOptions {
    /// Relative tolerance on the residual 2-norm, relative to `||b||_2` (default `1e-10`).
    pub rtol: f64,
    /// Absolute tolerance on the residual 2-norm (default `0`).
    pub atol: f64,
    /// Iteration limit (default 10 000): for GMRES, inner iterations over all cycles.
    pub max_iter: usize,
    /// Krylov dimension per GMRES cycle (default 50); unused by BiCGSTAB.
    pub restart: usize,
    /// BiCGSTAB's divergence limit `F` (default `1e6`): if the residual first exceeds `F`
    /// times the initial residual at iteration `k`, the solve returns
    /// [`KrylovError::Diverged`] at iteration `2 k` unless it has converged by then (after
    /// such a peak the recurrence has lost about `eps F` of relative accuracy, so it rarely
    /// can). `f64::INFINITY` turns the test off. Unused by GMRES, whose residual never grows.
    pub divergence_factor: f64,
    /// GMRES's stagnation limit `s` (default `0.99`): a full restart cycle that ends with the
    /// residual above `s` times the residual it began with (cuts it by less than 1 %) returns
    /// [`KrylovError::Stagnated`]. At that rate the default 10 000 iterations in cycles of 50
    /// cut the residual by at most `0.99^200 = 0.13`, far from any useful tolerance, and a
    /// restarted GMRES that stalls stays stalled. Short cycles (a small `restart`) cut less
    /// per cycle: raise `s` with them; `f64::INFINITY` turns the test off. Unused by BiCGSTAB.
    pub stagnation_ratio: f64,
}

impl Default for KrylovOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            max_iter: 10_000,
            restart: 50,
            divergence_factor: 1e6,
            stagnation_ratio: 0.99,
        }
    }
}

impl KrylovOptions {
    /// Sets the relative tolerance [`KrylovOptions::rtol`].
    pub fn rtol(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }
    /// Sets the absolute tolerance [`KrylovOptions::atol`].
    pub fn atol(mut self, atol: f64) -> Self {
        self.atol = atol;
        self
    }
    /// Sets the iteration limit [`KrylovOptions::max_iter`].
    pub fn max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }
    /// Sets the GMRES cycle length [`KrylovOptions::restart`].
    pub fn restart(mut self, restart: usize) -> Self {
        self.restart = restart;
        self
    }
    /// Sets BiCGSTAB's divergence limit [`KrylovOptions::divergence_factor`].
    pub fn divergence_factor(mut self, factor: f64) -> Self {
        self.divergence_factor = factor;
        self
    }
    /// Sets GMRES's stagnation limit [`KrylovOptions::stagnation_ratio`].
    pub fn stagnation_ratio(mut self, ratio: f64) -> Self {
        self.stagnation_ratio = ratio;
        self
    }
}

/// What a converged solve did.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct KrylovStats {
    /// Iterations (BiCGSTAB: full iterations, two mat-vecs each; GMRES: inner iterations).
    pub iterations: usize,
    /// Matrix-vector products, the initial and final true residuals included.
    pub matvecs: usize,
    /// Preconditioner applications.
    pub preconditioner_applications: usize,
    /// `||b - A x||_2` of the returned `x`, computed afresh (not the recurrence).
    pub residual_norm: f64,
    /// `||b||_2`.
    pub rhs_norm: f64,
    /// Restarts from the true residual (BiCGSTAB) or GMRES cycles begun after the first.
    pub restarts: usize,
}

pub(crate) fn check_square(a: &CsrMatrix) -> Result<(), KrylovError> {
    if a.nrows() != a.ncols() {
        return Err(KrylovError::DimensionMismatch {
            what: "matrix columns (must be square)",
            expected: a.nrows(),
            found: a.ncols(),
        });
    }
    Ok(())
}

pub(crate) fn check_inputs(
    a: &CsrMatrix,
    b: &[f64],
    x: &[f64],
    opts: &KrylovOptions,
) -> Result<(), KrylovError> {
    check_square(a)?;
    for (what, len) in [("right-hand side", b.len()), ("initial guess", x.len())] {
        if len != a.nrows() {
            return Err(KrylovError::DimensionMismatch {
                what,
                expected: a.nrows(),
                found: len,
            });
        }
    }
    if !(opts.rtol >= 0.0 && opts.rtol.is_finite()) {
        return Err(KrylovError::BadOption {
            name: "rtol",
            value: opts.rtol,
            why: "must be a finite number >= 0",
        });
    }
    if !(opts.atol >= 0.0 && opts.atol.is_finite()) {
        return Err(KrylovError::BadOption {
            name: "atol",
            value: opts.atol,
            why: "must be a finite number >= 0",
        });
    }
    check_stops(opts)
}

/// The stopping limits: a divergence factor above 1 and a stagnation ratio above 0 (either
/// may be infinite, which turns its test off).
pub(crate) fn check_stops(opts: &KrylovOptions) -> Result<(), KrylovError> {
    if opts.divergence_factor.is_nan() || opts.divergence_factor <= 1.0 {
        return Err(KrylovError::BadOption {
            name: "divergence_factor",
            value: opts.divergence_factor,
            why: "must be above 1 (f64::INFINITY turns the test off)",
        });
    }
    if opts.stagnation_ratio.is_nan() || opts.stagnation_ratio <= 0.0 {
        return Err(KrylovError::BadOption {
            name: "stagnation_ratio",
            value: opts.stagnation_ratio,
            why: "must be above 0 (f64::INFINITY turns the test off)",
        });
    }
    Ok(())
}
