//! Preconditioned Krylov solvers for the nonsymmetric sparse systems the MSPH operators give.
//!
//! The MSPH Laplacian is not symmetric (each row solves its own moment system), so conjugate
//! gradients does not apply. This module gives two standard nonsymmetric methods on a
//! [`CsrMatrix`], both *right* preconditioned, so that the residual they monitor is the true
//! residual `b - A x` of the unpreconditioned system:
//!
//! - [`bicgstab`]: BiCGSTAB (van der Vorst, SIAM J. Sci. Stat. Comput. 13, 1992), two
//!   mat-vecs and two preconditioner applications per iteration, short recurrences (fixed
//!   memory of eight vectors). The recurrence residual is checked against the true residual
//!   when it claims convergence; if they disagree, the method restarts from the true residual.
//! - [`gmres`]: restarted GMRES(m) (Saad and Schultz, SIAM J. Sci. Stat. Comput. 7, 1986) with
//!   modified Gram-Schmidt Arnoldi and Givens rotations: one mat-vec per iteration, `m + 1`
//!   stored basis vectors, a monotone residual within each cycle.
//!
//! Preconditioners ([`Preconditioner`]): [`Identity`], [`Jacobi`] (inverse diagonal) and
//! [`Ilu0`], the incomplete LU factorisation with no fill (Saad, *Iterative Methods for Sparse
//! Linear Systems*, 2nd ed., Alg. 10.4), whose factors share the matrix's pattern.
//!
//! The recurrences are written once, over a [`KrylovSpace`]: the operator's application and
//! the inner product ([`bicgstab_in`], [`gmres_in`]). [`CsrSpace`] is a [`CsrMatrix`] in one
//! process ([`bicgstab`] and [`gmres`] are these on it); the `mpi` feature's distributed
//! solvers are the same recurrences on a space whose inner products are global reductions and
//! whose mat-vecs exchange halos.
//!
//! One file a concern: [`options`](KrylovOptions) (options, report, errors), `bicgstab`,
//! `gmres`, `preconditioners` and `stops`, the typed stops both solvers share (and so the
//! distributed ones, which run the same recurrences):
//!
//! - [`KrylovError::Diverged`] (BiCGSTAB): if the residual first exceeds
//!   [`KrylovOptions::divergence_factor`] (default `1e6`) times the initial residual at
//!   iteration `k`, the solve stops at iteration `2 k` unless it has converged by then,
//!   instead of running to `max_iter` on an operator it cannot solve (one with eigenvalues on
//!   both sides of the imaginary axis, say);
//! - [`KrylovError::Stagnated`] (GMRES): a full restart cycle that cuts the residual by less
//!   than the factor [`KrylovOptions::stagnation_ratio`] (default `0.99`: less than 1 %) stops
//!   the solve.
//!
//! Convergence is declared when `||b - A x||_2 <= max(rtol ||b||_2, atol)`. The matrix-vector
//! products run in parallel over rows (rayon); every row is summed in the same order whatever
//! the number of threads, and the dot products are serial, so results do not depend on the
//! thread count.
//!
//! ```
//! use msph::krylov::{bicgstab, Ilu0, KrylovOptions};
//! use msph::sparse::{CsrMatrix, SparsityPattern};
//! use std::sync::Arc;
//!
//! // A small nonsymmetric tridiagonal system (convection-diffusion).
//! let n: usize = 50;
//! let rows = (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect::<Vec<_>>());
//! let p = Arc::new(SparsityPattern::from_rows(n, rows).unwrap());
//! let mut v = Vec::new();
//! for i in 0..n {
//!     for &j in p.row(i) {
//!         v.push(if j == i { 2.0 } else if j < i { -1.3 } else { -0.7 });
//!     }
//! }
//! let a = CsrMatrix::new(p, v);
//! let b = vec![1.0; n];
//! let mut x = vec![0.0; n];
//! let ilu = Ilu0::new(&a)?;
//! let stats = bicgstab(&a, &b, &mut x, &ilu, &KrylovOptions::default())?;
//! assert!(stats.residual_norm <= 1e-10 * stats.rhs_norm);
//! # Ok::<(), msph::krylov::KrylovError>(())
//! ```

mod bicgstab;
mod gmres;
mod options;
mod preconditioners;
mod stops;
#[cfg(test)]
mod tests;

pub use bicgstab::{bicgstab, bicgstab_in};
pub use gmres::{gmres, gmres_in};
#[cfg(feature = "mpi")]
pub(crate) use options::check_stops;
pub use options::{KrylovError, KrylovOptions, KrylovStats};
pub use preconditioners::{Identity, Ilu0, Jacobi, Preconditioner};

use crate::sparse::CsrMatrix;
use rayon::prelude::*;

type Result<T> = std::result::Result<T, KrylovError>;

/// The operator and the inner product a Krylov solve runs on: `y = A x` and `(x, y)` over
/// vectors of one length (a process's part of them, for a distributed space). The solvers
/// steer every branch by values of [`dot`](KrylovSpace::dot), so a space whose inner product
/// is the same on every rank (a global reduction) runs the same iteration on every rank.
pub trait KrylovSpace {
    /// `y = A x`.
    fn apply(&mut self, x: &[f64], y: &mut [f64]);
    /// The inner product `(x, y) = sum_i x_i y_i` (over every rank, for a distributed space).
    fn dot(&self, x: &[f64], y: &[f64]) -> f64;
    /// The 2-norm, `sqrt((x, x))`.
    fn norm(&self, x: &[f64]) -> f64 {
        self.dot(x, x).sqrt()
    }
}

/// A [`CsrMatrix`] in one process: [`par_mul_vec`] and the inner product summed serially in
/// index order (so that neither depends on the thread count).
#[derive(Clone, Copy, Debug)]
pub struct CsrSpace<'a>(pub &'a CsrMatrix);

impl KrylovSpace for CsrSpace<'_> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        par_mul_vec(self.0, x, y);
    }
    fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        dot(x, y)
    }
}

/// `y = A x`, rows in parallel (each row summed serially, so thread-count independent).
pub fn par_mul_vec(a: &CsrMatrix, x: &[f64], y: &mut [f64]) {
    let p = a.pattern();
    let (rp, ci, v) = (p.row_ptr(), p.col_idx(), a.values());
    y.par_iter_mut().enumerate().for_each(|(i, yi)| {
        let r = rp[i]..rp[i + 1];
        *yi = ci[r.clone()]
            .iter()
            .zip(&v[r])
            .map(|(&j, &w)| w * x[j])
            .sum();
    });
}

/// `sum_i a_i b_i`, serially in index order (so independent of the thread count).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `r = b - A x`; returns `||r||`.
fn residual<S: KrylovSpace + ?Sized>(space: &mut S, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
    space.apply(x, r);
    for (ri, bi) in r.iter_mut().zip(b) {
        *ri = bi - *ri;
    }
    space.norm(r)
}
