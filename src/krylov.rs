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

use crate::sparse::CsrMatrix;
use rayon::prelude::*;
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
}

impl Default for KrylovOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            max_iter: 10_000,
            restart: 50,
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

/// A right preconditioner: `z = M^{-1} r` for some `M ~ A`.
pub trait Preconditioner: Sync {
    /// `z = M^{-1} r`.
    fn apply(&self, r: &[f64], z: &mut [f64]);
}

/// No preconditioning, `M = I`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Identity;

impl Preconditioner for Identity {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
    }
}

/// Jacobi (diagonal) preconditioning, `M = diag(A)`.
#[derive(Clone, Debug)]
pub struct Jacobi {
    inv_diag: Vec<f64>,
}

impl Jacobi {
    /// The inverse diagonal of `a`.
    ///
    /// # Errors
    /// [`KrylovError::DimensionMismatch`] if `a` is not square, [`KrylovError::MissingDiagonal`]
    /// or [`KrylovError::ZeroPivot`] naming the first bad row.
    pub fn new(a: &CsrMatrix) -> Result<Self, KrylovError> {
        check_square(a)?;
        let inv_diag = (0..a.nrows())
            .map(|i| {
                let k = a
                    .pattern()
                    .find(i, i)
                    .ok_or(KrylovError::MissingDiagonal { row: i })?;
                let d = a.values()[k];
                if d == 0.0 || !d.is_finite() {
                    return Err(KrylovError::ZeroPivot { row: i, value: d });
                }
                Ok(1.0 / d)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { inv_diag })
    }
}

impl Preconditioner for Jacobi {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.par_iter_mut()
            .zip(r.par_iter())
            .zip(self.inv_diag.par_iter())
            .for_each(|((z, r), d)| *z = r * d);
    }
}

/// Incomplete LU factorisation with zero fill, ILU(0): `L U ~ A` with `L` unit lower and `U`
/// upper triangular, both on the pattern of `A`, equal to `A` on that pattern except for the
/// dropped fill (Saad, Alg. 10.4, the IKJ variant).
///
/// Building it costs about `sum_i sum_{k < i in row i} |row k|` flops, that is `nnz` times
/// half the mean row length; each application is two triangular solves (one mat-vec's
/// work, serial).
#[derive(Clone, Debug)]
pub struct Ilu0 {
    row_ptr: Vec<usize>,
    col_idx: Vec<usize>,
    diag: Vec<usize>,
    values: Vec<f64>,
}

impl Ilu0 {
    /// Factorises `a`.
    ///
    /// # Errors
    /// [`KrylovError::DimensionMismatch`] if `a` is not square, [`KrylovError::MissingDiagonal`]
    /// for a row with no diagonal entry, [`KrylovError::ZeroPivot`] for a zero or non-finite
    /// pivot of `U`.
    pub fn new(a: &CsrMatrix) -> Result<Self, KrylovError> {
        check_square(a)?;
        let n = a.nrows();
        let p = a.pattern();
        let row_ptr = p.row_ptr().to_vec();
        let col_idx = p.col_idx().to_vec();
        let mut values = a.values().to_vec();
        let mut diag = Vec::with_capacity(n);
        for i in 0..n {
            diag.push(
                p.find(i, i)
                    .ok_or(KrylovError::MissingDiagonal { row: i })?,
            );
        }
        // marker[j] = position of column j in the current row, or usize::MAX.
        let mut marker = vec![usize::MAX; n];
        for i in 0..n {
            let (start, end) = (row_ptr[i], row_ptr[i + 1]);
            for q in start..end {
                marker[col_idx[q]] = q;
            }
            for q in start..diag[i] {
                let k = col_idx[q];
                let pivot = values[diag[k]];
                let lik = values[q] / pivot;
                values[q] = lik;
                for r in diag[k] + 1..row_ptr[k + 1] {
                    let m = marker[col_idx[r]];
                    if m != usize::MAX {
                        values[m] -= lik * values[r];
                    }
                }
            }
            let d = values[diag[i]];
            if d == 0.0 || !d.is_finite() {
                return Err(KrylovError::ZeroPivot { row: i, value: d });
            }
            for q in start..end {
                marker[col_idx[q]] = usize::MAX;
            }
        }
        Ok(Self {
            row_ptr,
            col_idx,
            diag,
            values,
        })
    }
}

impl Preconditioner for Ilu0 {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        let n = self.diag.len();
        // L y = r (unit lower), in place in z.
        for i in 0..n {
            let mut s = r[i];
            for q in self.row_ptr[i]..self.diag[i] {
                s -= self.values[q] * z[self.col_idx[q]];
            }
            z[i] = s;
        }
        // U z = y.
        for i in (0..n).rev() {
            let mut s = z[i];
            for q in self.diag[i] + 1..self.row_ptr[i + 1] {
                s -= self.values[q] * z[self.col_idx[q]];
            }
            z[i] = s / self.values[self.diag[i]];
        }
    }
}

fn check_square(a: &CsrMatrix) -> Result<(), KrylovError> {
    if a.nrows() != a.ncols() {
        return Err(KrylovError::DimensionMismatch {
            what: "matrix columns (must be square)",
            expected: a.nrows(),
            found: a.ncols(),
        });
    }
    Ok(())
}

fn check_inputs(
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
    Ok(())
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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `r = b - A x`; returns `||r||`.
fn residual(a: &CsrMatrix, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
    par_mul_vec(a, x, r);
    for (ri, bi) in r.iter_mut().zip(b) {
        *ri = bi - *ri;
    }
    norm(r)
}

/// Solves `A x = b` by right-preconditioned BiCGSTAB, starting from the `x` given and leaving
/// the solution in it.
///
/// # Errors
/// Bad dimensions or options; [`KrylovError::Breakdown`] when `rho`, `(r0, v)` or `omega`
/// vanishes twice in a row (once is answered by a restart from the true residual);
/// [`KrylovError::NotConverged`] at the iteration limit (the last iterate stays in `x`).
pub fn bicgstab<P: Preconditioner + ?Sized>(
    a: &CsrMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats, KrylovError> {
    check_inputs(a, b, x, opts)?;
    let n = b.len();
    let bnorm = norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut stats = KrylovStats {
        iterations: 0,
        matvecs: 1,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut r = vec![0.0; n];
    let mut rnorm = residual(a, b, x, &mut r);
    if rnorm <= tol {
        stats.residual_norm = rnorm;
        return Ok(stats);
    }
    let (mut r0, mut p, mut v) = (r.clone(), vec![0.0; n], vec![0.0; n]);
    let (mut phat, mut s, mut shat, mut t) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut fresh = true; // just (re)started from the true residual
    let breakdown = |it, quantity, value| KrylovError::Breakdown {
        method: "BiCGSTAB",
        iteration: it,
        quantity,
        value,
    };
    while stats.iterations < opts.max_iter {
        stats.iterations += 1;
        let it = stats.iterations;
        let rho_new = dot(&r0, &r);
        if rho_new == 0.0 || !rho_new.is_finite() {
            if fresh {
                return Err(breakdown(it, "rho = (r0, r)", rho_new));
            }
            restart(a, b, x, &mut r, &mut r0, &mut p, &mut v, &mut stats);
            (rho, alpha, omega, fresh) = (1.0, 1.0, 1.0, true);
            continue;
        }
        let beta = (rho_new / rho) * (alpha / omega);
        for i in 0..n {
            p[i] = r[i] + beta * (p[i] - omega * v[i]);
        }
        m.apply(&p, &mut phat);
        par_mul_vec(a, &phat, &mut v);
        stats.matvecs += 1;
        stats.preconditioner_applications += 1;
        let r0v = dot(&r0, &v);
        if r0v == 0.0 || !r0v.is_finite() {
            if fresh {
                return Err(breakdown(it, "(r0, v)", r0v));
            }
            restart(a, b, x, &mut r, &mut r0, &mut p, &mut v, &mut stats);
            (rho, alpha, omega, fresh) = (1.0, 1.0, 1.0, true);
            continue;
        }
        alpha = rho_new / r0v;
        for i in 0..n {
            s[i] = r[i] - alpha * v[i];
        }
        let snorm = norm(&s);
        if snorm <= tol {
            for i in 0..n {
                x[i] += alpha * phat[i];
            }
            // Check against the true residual before declaring convergence.
            rnorm = residual(a, b, x, &mut r);
            stats.matvecs += 1;
            if rnorm <= tol {
                stats.residual_norm = rnorm;
                return Ok(stats);
            }
            r0.copy_from_slice(&r);
            p.fill(0.0);
            v.fill(0.0);
            stats.restarts += 1;
            (rho, alpha, omega, fresh) = (1.0, 1.0, 1.0, true);
            continue;
        }
        m.apply(&s, &mut shat);
        par_mul_vec(a, &shat, &mut t);
        stats.matvecs += 1;
        stats.preconditioner_applications += 1;
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
        for i in 0..n {
            x[i] += alpha * phat[i] + omega * shat[i];
            r[i] = s[i] - omega * t[i];
        }
        rnorm = norm(&r);
        rho = rho_new;
        let was_fresh = fresh;
        fresh = false;
        if !rnorm.is_finite() {
            return Err(breakdown(it, "residual norm", rnorm));
        }
        if rnorm <= tol {
            // Check against the true residual before declaring convergence.
            let true_norm = residual(a, b, x, &mut r);
            stats.matvecs += 1;
            if true_norm <= tol {
                stats.residual_norm = true_norm;
                return Ok(stats);
            }
        } else if omega == 0.0 {
            // t is orthogonal to s: the stabilising step did nothing.
            if was_fresh {
                return Err(breakdown(it, "omega", omega));
            }
            residual(a, b, x, &mut r);
            stats.matvecs += 1;
        } else {
            continue;
        }
        r0.copy_from_slice(&r);
        p.fill(0.0);
        v.fill(0.0);
        stats.restarts += 1;
        (rho, alpha, omega, fresh) = (1.0, 1.0, 1.0, true);
    }
    let rn = residual(a, b, x, &mut r);
    Err(KrylovError::NotConverged {
        iterations: stats.iterations,
        relative_residual: rn / bnorm.max(f64::MIN_POSITIVE),
        target: tol / bnorm.max(f64::MIN_POSITIVE),
    })
}

#[allow(clippy::too_many_arguments)]
fn restart(
    a: &CsrMatrix,
    b: &[f64],
    x: &[f64],
    r: &mut [f64],
    r0: &mut [f64],
    p: &mut [f64],
    v: &mut [f64],
    stats: &mut KrylovStats,
) {
    residual(a, b, x, r);
    stats.matvecs += 1;
    stats.restarts += 1;
    r0.copy_from_slice(r);
    p.fill(0.0);
    v.fill(0.0);
}

/// Solves `A x = b` by right-preconditioned restarted GMRES(`opts.restart`), starting from the
/// `x` given and leaving the solution in it.
///
/// # Errors
/// Bad dimensions or options (`restart` must be at least 1); [`KrylovError::Breakdown`] if the
/// residual becomes non-finite; [`KrylovError::NotConverged`] at the iteration limit (the last
/// iterate stays in `x`).
pub fn gmres<P: Preconditioner + ?Sized>(
    a: &CsrMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats, KrylovError> {
    check_inputs(a, b, x, opts)?;
    if opts.restart == 0 {
        return Err(KrylovError::BadOption {
            name: "restart",
            value: 0.0,
            why: "the Krylov dimension must be at least 1",
        });
    }
    let n = b.len();
    let mdim = opts.restart;
    let bnorm = norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut stats = KrylovStats {
        iterations: 0,
        matvecs: 0,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut r = vec![0.0; n];
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(mdim + 1);
    // Hessenberg columns, each of length mdim + 1, and the Givens rotations.
    let mut hess = vec![vec![0.0; mdim + 1]; mdim];
    let (mut cs, mut sn, mut g) = (vec![0.0; mdim], vec![0.0; mdim], vec![0.0; mdim + 1]);
    let mut z = vec![0.0; n];
    let mut w = vec![0.0; n];
    loop {
        let beta = residual(a, b, x, &mut r);
        stats.matvecs += 1;
        if !beta.is_finite() {
            return Err(KrylovError::Breakdown {
                method: "GMRES",
                iteration: stats.iterations,
                quantity: "residual norm",
                value: beta,
            });
        }
        if beta <= tol {
            stats.residual_norm = beta;
            return Ok(stats);
        }
        if stats.iterations >= opts.max_iter {
            return Err(KrylovError::NotConverged {
                iterations: stats.iterations,
                relative_residual: beta / bnorm.max(f64::MIN_POSITIVE),
                target: tol / bnorm.max(f64::MIN_POSITIVE),
            });
        }
        if stats.matvecs > 1 {
            stats.restarts += 1;
        }
        basis.clear();
        basis.push(r.iter().map(|v| v / beta).collect());
        g.fill(0.0);
        g[0] = beta;
        let mut k = 0;
        while k < mdim && stats.iterations < opts.max_iter {
            stats.iterations += 1;
            m.apply(&basis[k], &mut z);
            par_mul_vec(a, &z, &mut w);
            stats.matvecs += 1;
            stats.preconditioner_applications += 1;
            let h = &mut hess[k];
            for (j, vj) in basis.iter().enumerate() {
                let hj = dot(&w, vj);
                h[j] = hj;
                for (wi, vi) in w.iter_mut().zip(vj) {
                    *wi -= hj * vi;
                }
            }
            let hk1 = norm(&w);
            h[k + 1] = hk1;
            for j in 0..k {
                let t = cs[j] * h[j] + sn[j] * h[j + 1];
                h[j + 1] = -sn[j] * h[j] + cs[j] * h[j + 1];
                h[j] = t;
            }
            let d = h[k].hypot(h[k + 1]);
            if d == 0.0 || !d.is_finite() {
                return Err(KrylovError::Breakdown {
                    method: "GMRES",
                    iteration: stats.iterations,
                    quantity: "Hessenberg column norm",
                    value: d,
                });
            }
            cs[k] = h[k] / d;
            sn[k] = h[k + 1] / d;
            h[k] = d;
            h[k + 1] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k += 1;
            let est = g[k].abs();
            if est <= tol || hk1 == 0.0 {
                break;
            }
            basis.push(w.iter().map(|v| v / hk1).collect());
        }
        // y = H^{-1} g (upper triangular k x k), x += M^{-1} (V y).
        let mut y = g[..k].to_vec();
        for i in (0..k).rev() {
            for j in i + 1..k {
                y[i] -= hess[j][i] * y[j];
            }
            y[i] /= hess[i][i];
        }
        w.fill(0.0);
        for (vj, yj) in basis.iter().zip(&y) {
            for (wi, vi) in w.iter_mut().zip(vj) {
                *wi += yj * vi;
            }
        }
        m.apply(&w, &mut z);
        stats.preconditioner_applications += 1;
        for (xi, zi) in x.iter_mut().zip(&z) {
            *xi += zi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::SparsityPattern;
    use std::sync::Arc;

    /// Upwinded convection-diffusion on an `m x m` grid: nonsymmetric, diagonally dominant.
    fn convection_diffusion(m: usize, wind: f64) -> CsrMatrix {
        let n = m * m;
        let mut rows = Vec::with_capacity(n);
        let mut vals = Vec::new();
        for i in 0..n {
            let (ix, iy) = (i % m, i / m);
            let mut row = vec![(i, 4.0 + wind)];
            if ix > 0 {
                row.push((i - 1, -1.0 - wind));
            }
            if ix + 1 < m {
                row.push((i + 1, -1.0));
            }
            if iy > 0 {
                row.push((i - m, -1.0));
            }
            if iy + 1 < m {
                row.push((i + m, -1.0));
            }
            row.sort_by_key(|e| e.0);
            vals.extend(row.iter().map(|e| e.1));
            rows.push(row.iter().map(|e| e.0).collect());
        }
        CsrMatrix::new(Arc::new(SparsityPattern::from_rows(n, rows).unwrap()), vals)
    }

    fn check(a: &CsrMatrix, x: &[f64], b: &[f64], rtol: f64) {
        let ax = a.mul_vec(x);
        let r: f64 = ax
            .iter()
            .zip(b)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(r <= rtol * norm(b), "residual {r}");
    }

    #[test]
    fn all_solvers_and_preconditioners_converge() {
        let a = convection_diffusion(30, 2.0);
        let n = a.nrows();
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let opts = KrylovOptions {
            rtol: 1e-10,
            ..Default::default()
        };
        let precs: Vec<(&str, Box<dyn Preconditioner>)> = vec![
            ("identity", Box::new(Identity)),
            ("jacobi", Box::new(Jacobi::new(&a).unwrap())),
            ("ilu0", Box::new(Ilu0::new(&a).unwrap())),
        ];
        let mut iters = Vec::new();
        for (name, p) in &precs {
            let mut x = vec![0.0; n];
            let s = bicgstab(&a, &b, &mut x, p.as_ref(), &opts).unwrap();
            // The returned residual is the true one; allow 10x for the final recomputation.
            check(&a, &x, &b, 1e-9);
            assert!(s.residual_norm <= 1e-10 * s.rhs_norm, "{name}");
            let mut x = vec![0.0; n];
            let sg = gmres(&a, &b, &mut x, p.as_ref(), &opts).unwrap();
            check(&a, &x, &b, 1e-9);
            iters.push((name.to_string(), s.iterations, sg.iterations));
        }
        // ILU(0) must beat no preconditioning by a clear margin on this problem.
        assert!(iters[2].1 * 2 < iters[0].1, "{iters:?}");
        assert!(iters[2].2 * 2 < iters[0].2, "{iters:?}");
    }

    #[test]
    fn ilu0_is_exact_for_a_tridiagonal_matrix() {
        // No fill for a tridiagonal matrix: ILU(0) = LU, one application solves the system.
        let n: usize = 20;
        let rows = (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect::<Vec<_>>());
        let p = Arc::new(SparsityPattern::from_rows(n, rows).unwrap());
        let mut v = Vec::new();
        for i in 0..n {
            for &j in p.row(i) {
                v.push(if j == i {
                    3.0
                } else if j < i {
                    -1.0
                } else {
                    -1.5
                });
            }
        }
        let a = CsrMatrix::new(p, v);
        let b: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut x = vec![0.0; n];
        Ilu0::new(&a).unwrap().apply(&b, &mut x);
        check(&a, &x, &b, 1e-14);
    }

    #[test]
    fn errors_are_typed() {
        let p = Arc::new(SparsityPattern::from_rows(2, vec![vec![1], vec![0, 1]]).unwrap());
        let a = CsrMatrix::new(p, vec![1.0, 1.0, 1.0]);
        assert_eq!(
            Ilu0::new(&a).unwrap_err(),
            KrylovError::MissingDiagonal { row: 0 }
        );
        assert_eq!(
            Jacobi::new(&a).unwrap_err(),
            KrylovError::MissingDiagonal { row: 0 }
        );
        let a = convection_diffusion(4, 0.0);
        let mut x = vec![0.0; 3];
        assert!(matches!(
            bicgstab(&a, &[1.0; 16], &mut x, &Identity, &KrylovOptions::default()),
            Err(KrylovError::DimensionMismatch { .. })
        ));
        let mut x = vec![0.0; 16];
        let opts = KrylovOptions {
            max_iter: 1,
            rtol: 1e-14,
            ..Default::default()
        };
        assert!(matches!(
            gmres(&a, &[1.0; 16], &mut x, &Identity, &opts),
            Err(KrylovError::NotConverged { .. })
        ));
    }

    #[test]
    fn zero_rhs_returns_at_once() {
        let a = convection_diffusion(5, 1.0);
        let mut x = vec![0.0; 25];
        let s = bicgstab(&a, &[0.0; 25], &mut x, &Identity, &KrylovOptions::default()).unwrap();
        assert_eq!(s.iterations, 0);
        assert!(x.iter().all(|&v| v == 0.0));
    }
}
