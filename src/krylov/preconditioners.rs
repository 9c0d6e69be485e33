//! Right preconditioners: [`Identity`], [`Jacobi`] (inverse diagonal) and [`Ilu0`], the
//! incomplete LU factorisation with no fill (Saad, *Iterative Methods for Sparse Linear
//! Systems*, 2nd ed., Alg. 10.4), whose factors share the matrix's pattern.

use super::options::check_square;
use super::KrylovError;
use crate::sparse::CsrMatrix;
use rayon::prelude::*;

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
