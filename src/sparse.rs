//! Compressed sparse row (CSR) storage shared by the operators and the integrator.
//!
//! An MSPH operator is a weight matrix `W` such that the estimate of a derivative of a field `f`
//! at every particle is the sparse product `W f` (Eq. 2.10 solved through Eq. 2.5). The same
//! [`SparsityPattern`] is the sparsity pattern of the Jacobian of any right-hand side built from
//! these operators, which is how the integrator learns which columns it may colour together.

use crate::error::MsphError;
use faer::sparse::{SparseRowMat, SymbolicSparseRowMat};

/// The structure of a CSR matrix: row `i` holds the columns `col_idx[row_ptr[i]..row_ptr[i + 1]]`,
/// sorted ascending and without duplicates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SparsityPattern {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<usize>,
}

impl SparsityPattern {
    /// The parts `(nrows, ncols, row_ptr, col_idx)`, moved out (to edit a pattern in place).
    pub(crate) fn into_parts(self) -> (usize, usize, Vec<usize>, Vec<usize>) {
        (self.nrows, self.ncols, self.row_ptr, self.col_idx)
    }

    /// Builds a pattern from its parts, checking that `row_ptr` is monotone with
    /// `row_ptr[nrows] == col_idx.len()`, and that each row's columns are sorted, unique and
    /// less than `ncols`. Returns `None` if any of these fails.
    pub fn new(
        nrows: usize,
        ncols: usize,
        row_ptr: Vec<usize>,
        col_idx: Vec<usize>,
    ) -> Option<Self> {
        if row_ptr.len() != nrows + 1 || row_ptr[0] != 0 || row_ptr[nrows] != col_idx.len() {
            return None;
        }
        for i in 0..nrows {
            let (a, b) = (row_ptr[i], row_ptr[i + 1]);
            if a > b {
                return None;
            }
            let row = &col_idx[a..b];
            if row.iter().any(|&c| c >= ncols) || row.windows(2).any(|w| w[0] >= w[1]) {
                return None;
            }
        }
        Some(Self {
            nrows,
            ncols,
            row_ptr,
            col_idx,
        })
    }

    /// [`Self::new`] for parts built sorted, unique and in range by construction (the neighbour
    /// search, the splice of enlarged rows): the checks run in debug builds only, not over the
    /// tens of millions of entries of a large build.
    pub(crate) fn new_trusted(
        nrows: usize,
        ncols: usize,
        row_ptr: Vec<usize>,
        col_idx: Vec<usize>,
    ) -> Self {
        debug_assert!(Self::new(nrows, ncols, row_ptr.clone(), col_idx.clone()).is_some());
        assert!(row_ptr.len() == nrows + 1 && row_ptr[nrows] == col_idx.len());
        Self {
            nrows,
            ncols,
            row_ptr,
            col_idx,
        }
    }

    /// Builds a pattern from unsorted rows that may repeat columns (sorted and deduplicated here).
    pub fn from_rows(ncols: usize, rows: impl IntoIterator<Item = Vec<usize>>) -> Option<Self> {
        let mut row_ptr = vec![0];
        let mut col_idx = Vec::new();
        for mut r in rows {
            r.sort_unstable();
            r.dedup();
            col_idx.extend_from_slice(&r);
            row_ptr.push(col_idx.len());
        }
        Self::new(row_ptr.len() - 1, ncols, row_ptr, col_idx)
    }

    /// The dense pattern of an `n x n` matrix.
    pub fn dense(n: usize) -> Self {
        let row_ptr = (0..=n).map(|i| i * n).collect();
        let col_idx = (0..n * n).map(|k| k % n).collect();
        Self {
            nrows: n,
            ncols: n,
            row_ptr,
            col_idx,
        }
    }

    /// The pattern of the `n x n` identity (diagonal).
    pub fn identity(n: usize) -> Self {
        Self {
            nrows: n,
            ncols: n,
            row_ptr: (0..=n).collect(),
            col_idx: (0..n).collect(),
        }
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col_idx.len()
    }
    /// Row pointers, `nrows + 1` of them.
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }
    /// Column indices, row by row.
    pub fn col_idx(&self) -> &[usize] {
        &self.col_idx
    }
    /// The columns of row `i`.
    pub fn row(&self, i: usize) -> &[usize] {
        &self.col_idx[self.row_ptr[i]..self.row_ptr[i + 1]]
    }
    /// The range of positions of row `i` in [`Self::col_idx`] (and in any value array on this
    /// pattern).
    pub fn row_range(&self, i: usize) -> std::ops::Range<usize> {
        self.row_ptr[i]..self.row_ptr[i + 1]
    }

    /// Position of entry `(i, j)` in the value array, if it is stored.
    pub fn find(&self, i: usize, j: usize) -> Option<usize> {
        let r = self.row_range(i);
        self.col_idx[r.clone()]
            .binary_search(&j)
            .ok()
            .map(|k| r.start + k)
    }

    /// The union of two patterns of the same shape.
    ///
    /// # Panics
    /// If the shapes differ (a programming error, not a data error).
    pub fn union(&self, other: &Self) -> Self {
        assert_eq!(
            (self.nrows, self.ncols),
            (other.nrows, other.ncols),
            "pattern shapes differ"
        );
        let mut row_ptr = Vec::with_capacity(self.nrows + 1);
        row_ptr.push(0);
        let mut col_idx = Vec::with_capacity(self.nnz().max(other.nnz()));
        for i in 0..self.nrows {
            let (a, b) = (self.row(i), other.row(i));
            let (mut p, mut q) = (0, 0);
            while p < a.len() || q < b.len() {
                let c = match (a.get(p), b.get(q)) {
                    (Some(&x), Some(&y)) if x == y => {
                        p += 1;
                        q += 1;
                        x
                    }
                    (Some(&x), Some(&y)) if x < y => {
                        p += 1;
                        x
                    }
                    (Some(_), Some(&y)) => {
                        q += 1;
                        y
                    }
                    (Some(&x), None) => {
                        p += 1;
                        x
                    }
                    (None, Some(&y)) => {
                        q += 1;
                        y
                    }
                    (None, None) => unreachable!(),
                };
                col_idx.push(c);
            }
            row_ptr.push(col_idx.len());
        }
        Self {
            nrows: self.nrows,
            ncols: self.ncols,
            row_ptr,
            col_idx,
        }
    }

    /// The pattern of a block matrix whose block `(r, c)` has pattern `blocks[r][c]` (or is zero
    /// where `None`). Every block of block-row `r` must have the same number of rows, and of
    /// block-column `c` the same number of columns; `block_rows` and `block_cols` give them.
    pub fn block(
        block_rows: &[usize],
        block_cols: &[usize],
        blocks: &[Vec<Option<&SparsityPattern>>],
    ) -> Option<Self> {
        let ncols: usize = block_cols.iter().sum();
        let col_off: Vec<usize> = block_cols
            .iter()
            .scan(0, |s, &n| Some(std::mem::replace(s, *s + n)))
            .collect();
        let mut rows = Vec::new();
        for (r, &nr) in block_rows.iter().enumerate() {
            for i in 0..nr {
                let mut row = Vec::new();
                for (c, blk) in blocks.get(r)?.iter().enumerate() {
                    if let Some(p) = blk {
                        if p.nrows != nr || p.ncols != *block_cols.get(c)? {
                            return None;
                        }
                        row.extend(p.row(i).iter().map(|&j| j + col_off[c]));
                    }
                }
                rows.push(row);
            }
        }
        Self::from_rows(ncols, rows)
    }

    /// The symbolic structure as `faer` wants it, for sparse LU of a matrix with this pattern.
    pub fn to_faer(&self) -> SymbolicSparseRowMat<usize> {
        SymbolicSparseRowMat::new_checked(
            self.nrows,
            self.ncols,
            self.row_ptr.clone(),
            None,
            self.col_idx.clone(),
        )
    }
}

/// A CSR matrix: a [`SparsityPattern`] with one value per stored entry.
#[derive(Clone, Debug, PartialEq)]
pub struct CsrMatrix {
    pattern: std::sync::Arc<SparsityPattern>,
    values: Vec<f64>,
}

impl CsrMatrix {
    /// A matrix on `pattern` with the given values (one per stored entry).
    ///
    /// # Panics
    /// If `values.len() != pattern.nnz()`.
    pub fn new(pattern: std::sync::Arc<SparsityPattern>, values: Vec<f64>) -> Self {
        assert_eq!(values.len(), pattern.nnz(), "one value per stored entry");
        Self { pattern, values }
    }
    /// The structure.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The shared structure (cheap to clone).
    pub fn pattern_arc(&self) -> &std::sync::Arc<SparsityPattern> {
        &self.pattern
    }
    /// The stored values, row by row.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// The stored values, mutable.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.pattern.nrows
    }
    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.pattern.ncols
    }
    /// The entry `(i, j)`, zero where it is not stored.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.pattern.find(i, j).map_or(0.0, |k| self.values[k])
    }
    /// Row `i` as (columns, values).
    pub fn row(&self, i: usize) -> (&[usize], &[f64]) {
        let r = self.pattern.row_range(i);
        (&self.pattern.col_idx[r.clone()], &self.values[r])
    }

    /// The matrix with only the entries `(i, j, a_ij)` that `keep` accepts stored (the others
    /// become structural zeros): the same shape, a smaller pattern.
    ///
    /// ```
    /// use msph::sparse::{CsrMatrix, SparsityPattern};
    /// use std::sync::Arc;
    /// let p = SparsityPattern::from_rows(3, vec![vec![0, 1, 2], vec![1]]).unwrap();
    /// let a = CsrMatrix::new(Arc::new(p), vec![1.0, 1e-20, 2.0, 3.0]);
    /// let b = a.retain(|_, j, _| j != 2);
    /// assert_eq!(b.row(0), (&[0usize, 1][..], &[1.0, 1e-20][..]));
    /// assert_eq!(b.get(1, 1), 3.0);
    /// ```
    pub fn retain(&self, keep: impl Fn(usize, usize, f64) -> bool) -> CsrMatrix {
        let mut rows = Vec::with_capacity(self.nrows());
        let mut values = Vec::new();
        for i in 0..self.nrows() {
            let (cols, w) = self.row(i);
            let mut row = Vec::with_capacity(cols.len());
            for (&j, &v) in cols.iter().zip(w) {
                if keep(i, j, v) {
                    row.push(j);
                    values.push(v);
                }
            }
            rows.push(row);
        }
        let pattern = SparsityPattern::from_rows(self.ncols(), rows)
            .expect("a subset of sorted, in-range rows");
        CsrMatrix::new(std::sync::Arc::new(pattern), values)
    }

    /// The matrix without the entries of at most `rel` times the largest magnitude in their
    /// row: the round-off weights of the neighbours at the edge of a kernel's support (an
    /// MSPH stencil's neighbour at `q = support` has `w = 0`, and its weight is zero or
    /// `~1e-16` of the row), which would otherwise widen every product of the operator (a
    /// hyperviscosity `L^T L`, a Jacobian's bandwidth) for nothing. `rel = 1e-12` changes
    /// the operator by at most that fraction of each row.
    ///
    /// ```
    /// use msph::sparse::{CsrMatrix, SparsityPattern};
    /// use std::sync::Arc;
    /// let p = SparsityPattern::from_rows(4, vec![vec![0, 1, 2, 3]]).unwrap();
    /// let a = CsrMatrix::new(Arc::new(p), vec![-3e-16, 1.0, -2.0, 1.0]).pruned(1e-12);
    /// assert_eq!(a.row(0), (&[1usize, 2, 3][..], &[1.0, -2.0, 1.0][..]));
    /// ```
    pub fn pruned(&self, rel: f64) -> CsrMatrix {
        let row_max: Vec<f64> = (0..self.nrows())
            .map(|i| self.row(i).1.iter().fold(0.0f64, |m, w| m.max(w.abs())))
            .collect();
        self.retain(|i, _, w| w.abs() > rel * row_max[i])
    }

    /// `y = A x`.
    ///
    /// # Panics
    /// If the lengths do not match the shape (a programming error on the hot path; use
    /// [`Self::try_mul_vec_into`] for a typed error instead).
    pub fn mul_vec_into(&self, x: &[f64], y: &mut [f64]) {
        if let Err(e) = self.check_shape(x.len(), y.len()) {
            panic!("CsrMatrix::mul_vec_into: {e}");
        }
        let p = &*self.pattern;
        for (i, yi) in y.iter_mut().enumerate() {
            let r = p.row_ptr[i]..p.row_ptr[i + 1];
            *yi = p.col_idx[r.clone()]
                .iter()
                .zip(&self.values[r])
                .map(|(&j, &w)| w * x[j])
                .sum();
        }
    }

    /// `y = A x`, with a typed error instead of a panic on a length mismatch.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`] if `x.len() != ncols` or `y.len() != nrows`.
    pub fn try_mul_vec_into(&self, x: &[f64], y: &mut [f64]) -> Result<(), MsphError> {
        self.check_shape(x.len(), y.len())?;
        self.mul_vec_into(x, y);
        Ok(())
    }

    fn check_shape(&self, x_len: usize, y_len: usize) -> Result<(), MsphError> {
        if x_len != self.ncols() {
            return Err(MsphError::LengthMismatch {
                what: "mat-vec: the input vector against the matrix's columns",
                expected: self.ncols(),
                found: x_len,
            });
        }
        if y_len != self.nrows() {
            return Err(MsphError::LengthMismatch {
                what: "mat-vec: the output vector against the matrix's rows",
                expected: self.nrows(),
                found: y_len,
            });
        }
        Ok(())
    }

    /// `A x` as a new vector.
    ///
    /// # Panics
    /// If `x.len()` is not the number of columns (see [`Self::try_mul_vec_into`]).
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.nrows()];
        self.mul_vec_into(x, &mut y);
        y
    }

    /// The matrix as a `faer` sparse row matrix (copies the structure and values).
    pub fn to_faer(&self) -> SparseRowMat<usize, f64> {
        SparseRowMat::new(self.pattern.to_faer(), self.values.clone())
    }

    /// The dense matrix, row-major (for tests and small problems).
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; self.ncols()]; self.nrows()];
        for (i, row) in d.iter_mut().enumerate() {
            let (c, v) = self.row(i);
            for (&j, &w) in c.iter().zip(v) {
                row[j] = w;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrong_length_is_a_typed_error_or_a_named_panic() {
        let p = SparsityPattern::from_rows(3, vec![vec![0, 2], vec![1]]).unwrap();
        let a = CsrMatrix::new(std::sync::Arc::new(p), vec![1.0, 2.0, 3.0]);
        let mut y = vec![0.0; 2];
        let e = a.try_mul_vec_into(&[1.0, 1.0], &mut y).unwrap_err();
        assert!(
            matches!(
                e,
                MsphError::LengthMismatch {
                    expected: 3,
                    found: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = a.try_mul_vec_into(&[1.0; 3], &mut [0.0; 3]).unwrap_err();
        assert!(
            matches!(
                e,
                MsphError::LengthMismatch {
                    expected: 2,
                    found: 3,
                    ..
                }
            ),
            "{e}"
        );
        a.try_mul_vec_into(&[1.0, 1.0, 1.0], &mut y).unwrap();
        assert_eq!(y, vec![3.0, 3.0]);
        let panic = std::panic::catch_unwind(|| a.mul_vec(&[1.0])).unwrap_err();
        let msg = panic.downcast_ref::<String>().unwrap();
        assert!(
            msg.contains("input vector") && msg.contains("expected 3"),
            "{msg}"
        );
    }

    #[test]
    fn union_and_find() {
        let a = SparsityPattern::from_rows(4, vec![vec![0, 2], vec![3], vec![]]).unwrap();
        let b = SparsityPattern::from_rows(4, vec![vec![1, 2], vec![], vec![0]]).unwrap();
        let u = a.union(&b);
        assert_eq!(u.row(0), &[0, 1, 2]);
        assert_eq!(u.row(1), &[3]);
        assert_eq!(u.row(2), &[0]);
        assert_eq!(u.find(0, 1), Some(1));
        assert_eq!(u.find(1, 0), None);
    }

    #[test]
    fn rejects_bad_structure() {
        assert!(SparsityPattern::new(1, 3, vec![0, 2], vec![2, 1]).is_none());
        assert!(SparsityPattern::new(1, 3, vec![0, 1], vec![3]).is_none());
        assert!(SparsityPattern::new(2, 3, vec![0, 1], vec![0]).is_none());
    }

    #[test]
    fn block_pattern() {
        let i2 = SparsityPattern::identity(2);
        let d2 = SparsityPattern::dense(2);
        let p = SparsityPattern::block(
            &[2, 2],
            &[2, 2],
            &[vec![Some(&i2), Some(&d2)], vec![None, Some(&i2)]],
        )
        .unwrap();
        assert_eq!(p.row(0), &[0, 2, 3]);
        assert_eq!(p.row(3), &[3]);
    }

    #[test]
    fn matvec() {
        let p =
            std::sync::Arc::new(SparsityPattern::from_rows(3, vec![vec![0, 1], vec![2]]).unwrap());
        let a = CsrMatrix::new(p, vec![1.0, 2.0, 3.0]);
        assert_eq!(a.mul_vec(&[1.0, 1.0, 2.0]), vec![3.0, 6.0]);
    }
}
