//! The sparse LU of a shifted operator `A - sigma I` (faer's LU), for the shift-invert
//! eigenvalue iteration: one factorisation, then solves with `A - sigma I` and its transpose.

use crate::error::{MsphError, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// The factors of `A - sigma I`.
///
/// faer receives the CSR arrays of `A - sigma I` as the CSC matrix of its transpose, so
/// `(A - sigma I) x = b` is faer's transposed solve and `(A - sigma I)^T x = b` its plain one.
pub(crate) struct ShiftedLu {
    lu: Lu<usize, f64>,
}

impl ShiftedLu {
    /// Factorises `a - sigma I` (its pattern joined with the diagonal).
    ///
    /// # Errors
    /// A singular or non-finite shifted matrix, named with the shift.
    pub(crate) fn new(a: &CsrMatrix, sigma: f64) -> Result<Self> {
        let n = a.nrows();
        let p = a.pattern().union(&SparsityPattern::identity(n));
        let mut values = vec![0.0; p.nnz()];
        for i in 0..n {
            let (cols, vals) = a.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                values[p.find(i, j).expect("in the union")] += v;
            }
            values[p.find(i, i).expect("diagonal in the union")] -= sigma;
        }
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            return Err(MsphError::BadParameter {
                name: "audit: operator entry",
                value,
                why: "every entry must be finite for the shift-invert eigenvalue iteration",
            });
        }
        let failed = |_| MsphError::BadParameter {
            name: "audit: shift of the shift-invert iteration",
            value: sigma,
            why: "the sparse LU of A - shift I failed (the shift is an eigenvalue, or A is \
                  singular there): give another shift in RightmostOptions::shift",
        };
        let sym = SymbolicSparseColMatRef::new_checked(n, n, p.row_ptr(), None, p.col_idx());
        let symbolic = SymbolicLu::try_new(sym).map_err(|_| failed(()))?;
        let mat = SparseColMatRef::new(sym, &values);
        let lu = Self {
            lu: Lu::try_new_with_symbolic(symbolic, mat).map_err(|_| failed(()))?,
        };
        // An exactly singular pivot may pass the factorisation and show as non-finite solves.
        let mut probe = vec![1.0; n];
        lu.solve(&mut probe);
        if probe.iter().any(|v| !v.is_finite()) {
            return Err(failed(()));
        }
        Ok(lu)
    }

    /// `x <- (A - sigma I)^{-1} x`.
    pub(crate) fn solve(&self, x: &mut [f64]) {
        let n = x.len();
        self.lu
            .solve_transpose_in_place(faer::MatMut::from_column_major_slice_mut(x, n, 1));
    }

    /// `x <- (A - sigma I)^{-T} x`.
    pub(crate) fn solve_transpose(&self, x: &mut [f64]) {
        let n = x.len();
        self.lu
            .solve_in_place(faer::MatMut::from_column_major_slice_mut(x, n, 1));
    }
}
