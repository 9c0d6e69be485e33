//! Compressed sparse row (CSR) storage shared by the operators and the integrator.
//!
//! An MSPH operator is a weight matrix `W` such that the estimate of a derivative of a field `f`
//! at every particle is the sparse product `W f` (Eq. 2.10 solved through Eq. 2.5). The same
//! [`SparsityPattern`] is the sparsity pattern of the Jacobian of any right-hand side built from
//! these operators, which is how the integrator learns which columns it may colour together.

//!
//! # The scalar of the values
//! [`CsrMatrix<T>`] stores its values in `T`, `f64` (the default: `CsrMatrix` is
//! `CsrMatrix<f64>`) or `f32` ([`Scalar`]). The operators are always solved in `f64`; storing
//! their weights in `f32` ([`CsrMatrix::to_scalar`], [`crate::operators::Operators::to_scalar`])
//! halves the values' memory (the column indices stay `usize`, 8 bytes an entry), and each
//! stored weight is the `f64` weight rounded to nearest, a relative error of at most
//! `u = 2^-24` (half of `f32::EPSILON`). A product `sum_j w_ij f_j` then moves by at most
//! `u sum_j |w_ij f_j|` before its own summation error: a floor `eps_f32 sum_j |w_ij f_j|` per
//! row under which no operator order's truncation error can be seen.
//!
//! The trade of the two mat-vecs of an `f32` matrix:
//! - [`CsrMatrix::mul_vec_into`] (`f64` vectors, each weight widened exactly, the sum in
//!   `f64`): the result differs from the `f64` matrix's by the weights' rounding alone, at most
//!   `u sum_j |w_ij f_j|` plus `f64` round-off; the vectors' traffic is unchanged.
//! - [`CsrMatrix::mul_vec_into_scalar`] (`f32` vectors, the sum in `f32`): half the vectors'
//!   traffic too, and the field's own rounding and an `f32` summation added, at most
//!   `gamma_{n+2} sum_j |w_ij f_j|` with `gamma_k = k u / (1 - k u)` for a row of `n` entries.
//!
//! ```
//! use msph::sparse::{CsrMatrix, SparsityPattern};
//! use std::sync::Arc;
//!
//! let p = Arc::new(SparsityPattern::from_rows(2, vec![vec![0, 1]]).unwrap());
//! let a = CsrMatrix::new(p, vec![0.1, 1.0 / 3.0]);
//! let a32: CsrMatrix<f32> = a.to_scalar()?;
//! // Each stored weight is the f64 weight rounded to nearest.
//! assert_eq!(a32.values(), &[0.1f32, 1.0 / 3.0]);
//! // f64 vectors, the sum in f64: within u (|0.1| + |1/3|) of the f64 product.
//! let (y64, y32) = (a.mul_vec(&[1.0, 1.0]), a32.mul_vec(&[1.0, 1.0]));
//! assert!((y32[0] - y64[0]).abs() <= 0.5 * f64::from(f32::EPSILON) * (0.1 + 1.0 / 3.0));
//! // f32 vectors, the sum in f32.
//! let mut z = [0.0f32];
//! a32.mul_vec_into_scalar(&[1.0, 1.0], &mut z);
//! assert!((f64::from(z[0]) - y64[0]).abs() <= 3.0 * f64::from(f32::EPSILON) * (0.1 + 1.0 / 3.0));
//! # Ok::<(), msph::MsphError>(())
//! ```

use crate::error::MsphError;
use faer::sparse::{SparseRowMat, SymbolicSparseRowMat};
use std::sync::Arc;

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The scalar a [`CsrMatrix`] stores its values in: `f64` or `f32` (a sealed trait over
/// [`num_traits::Float`]). The operators are solved in `f64` and stored in either.
pub trait Scalar:
    num_traits::Float
    + std::fmt::Debug
    + std::fmt::Display
    + Default
    + Send
    + Sync
    + 'static
    + sealed::Sealed
{
    /// The type's name, `"f32"` or `"f64"` (for tables and messages).
    const NAME: &'static str;
    /// `v` rounded to the nearest value of the type (ties to even; the identity for `f64`).
    /// A finite `v` beyond the type's range gives an infinity: the checked conversions
    /// ([`CsrMatrix::to_scalar`]) reject it.
    fn from_f64_nearest(v: f64) -> Self;
    /// The value as an `f64` (exact for both types).
    fn into_f64(self) -> f64;
}

impl Scalar for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn from_f64_nearest(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn into_f64(self) -> f64 {
        self
    }
}

impl Scalar for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn from_f64_nearest(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn into_f64(self) -> f64 {
        f64::from(self)
    }
}

/// `values` rounded to `S` ([`Scalar::from_f64_nearest`]), or the position of the first finite
/// value that `S` cannot hold (it would round to an infinity).
pub(crate) fn round_values<T: Scalar, S: Scalar>(values: &[T]) -> Result<Vec<S>, (usize, f64)> {
    let out: Vec<S> = values
        .iter()
        .map(|&v| S::from_f64_nearest(v.into_f64()))
        .collect();
    match values
        .iter()
        .zip(&out)
        .position(|(v, o)| v.is_finite() && !o.is_finite())
    {
        Some(k) => Err((k, values[k].into_f64())),
        None => Ok(out),
    }
}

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

    /// The error for a value at position `k` of a value array on this pattern that `S` cannot
    /// hold: its row and column named.
    pub(crate) fn out_of_range<S: Scalar>(&self, k: usize, value: f64) -> MsphError {
        let row = self.row_ptr.partition_point(|&p| p <= k) - 1;
        MsphError::WeightOutOfRange {
            row,
            column: self.col_idx[k],
            value,
            scalar: S::NAME,
        }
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

/// A CSR matrix: a [`SparsityPattern`] with one value per stored entry, in the scalar `T`
/// (`f64` unless named: see [the module's section on the scalar](self#the-scalar-of-the-values)).
#[derive(Clone, Debug, PartialEq)]
pub struct CsrMatrix<T = f64> {
    pattern: Arc<SparsityPattern>,
    values: Vec<T>,
}

impl CsrMatrix {
    /// A matrix on `pattern` with the given values (one per stored entry).
    ///
    /// # Panics
    /// If `values.len() != pattern.nnz()`.
    pub fn new(pattern: Arc<SparsityPattern>, values: Vec<f64>) -> Self {
        Self::from_values(pattern, values)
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

    /// The matrix as a `faer` sparse row matrix (copies the structure and values).
    pub fn to_faer(&self) -> SparseRowMat<usize, f64> {
        SparseRowMat::new(self.pattern.to_faer(), self.values.clone())
    }
}

impl<T: Scalar> CsrMatrix<T> {
    /// A matrix on `pattern` with values in any [`Scalar`] (one per stored entry); for `f64`,
    /// [`CsrMatrix::new`] is the same.
    ///
    /// # Panics
    /// If `values.len() != pattern.nnz()`.
    pub fn from_values(pattern: Arc<SparsityPattern>, values: Vec<T>) -> Self {
        assert_eq!(values.len(), pattern.nnz(), "one value per stored entry");
        Self { pattern, values }
    }
    /// The structure.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The shared structure (cheap to clone).
    pub fn pattern_arc(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }
    /// The stored values, row by row.
    pub fn values(&self) -> &[T] {
        &self.values
    }
    /// The stored values, mutable.
    pub fn values_mut(&mut self) -> &mut [T] {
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
    pub fn get(&self, i: usize, j: usize) -> T {
        self.pattern
            .find(i, j)
            .map_or(T::zero(), |k| self.values[k])
    }
    /// Row `i` as (columns, values).
    pub fn row(&self, i: usize) -> (&[usize], &[T]) {
        let r = self.pattern.row_range(i);
        (&self.pattern.col_idx[r.clone()], &self.values[r])
    }

    /// The same matrix with its values in `S`, each rounded to nearest
    /// ([`Scalar::from_f64_nearest`]: exact from `f32` to `f64`, a relative change of at most
    /// `2^-24` from `f64` to `f32`); the pattern is shared, not copied.
    ///
    /// ```
    /// use msph::sparse::{CsrMatrix, SparsityPattern};
    /// use std::sync::Arc;
    /// let p = Arc::new(SparsityPattern::from_rows(2, vec![vec![0, 1], vec![1]]).unwrap());
    /// let a = CsrMatrix::new(p.clone(), vec![1.0 / 3.0, -2.0, 1e-50]);
    /// let a32 = a.to_scalar::<f32>()?;
    /// assert_eq!(a32.values(), &[(1.0f64 / 3.0) as f32, -2.0, 0.0]);
    /// // Back to f64: exact.
    /// assert_eq!(a32.to_scalar::<f64>()?.values()[1], -2.0);
    /// // A weight f32 cannot hold is an error naming its entry, not an infinity.
    /// let big = CsrMatrix::new(p, vec![1.0, 1e300, 1.0]);
    /// assert!(big.to_scalar::<f32>().unwrap_err().to_string().contains("row 0 (the particle or target), column 1"));
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// [`MsphError::WeightOutOfRange`] for a finite value beyond the range of `S` (more than
    /// about `3.4e38` in magnitude for `f32`), naming its row and column.
    pub fn to_scalar<S: Scalar>(&self) -> Result<CsrMatrix<S>, MsphError> {
        match round_values::<T, S>(&self.values) {
            Ok(values) => Ok(CsrMatrix::from_values(self.pattern.clone(), values)),
            Err((k, value)) => Err(self.pattern.out_of_range::<S>(k, value)),
        }
    }

    /// The bytes of the stored values (the pattern, shared between the outputs of one build,
    /// not counted: [`SparsityPattern::nnz`] `usize` column indices and `nrows + 1` row
    /// pointers).
    pub fn value_bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<T>()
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
    pub fn retain(&self, keep: impl Fn(usize, usize, T) -> bool) -> CsrMatrix<T> {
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
        CsrMatrix::from_values(Arc::new(pattern), values)
    }

    /// `y = A x` for `f64` vectors, the sum in `f64` (each value widened exactly: for an `f32`
    /// matrix the result is the `f64` product of the rounded weights).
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
                .map(|(&j, &w)| w.into_f64() * x[j])
                .sum();
        }
    }

    /// `y = A x` with the vectors in the matrix's own scalar and the sum in it: for an `f32`
    /// matrix, `f32` vectors (half the traffic of `f64` ones) and an `f32` sum, at most
    /// `gamma_n sum_j |a_ij x_j|` from the exact product of the stored values for a row of `n`
    /// entries (`gamma_n = n u / (1 - n u)`, `u = 2^-24`); for `f64`, [`Self::mul_vec_into`].
    ///
    /// # Panics
    /// If the lengths do not match the shape.
    pub fn mul_vec_into_scalar(&self, x: &[T], y: &mut [T]) {
        if let Err(e) = self.check_shape(x.len(), y.len()) {
            panic!("CsrMatrix::mul_vec_into_scalar: {e}");
        }
        let p = &*self.pattern;
        for (i, yi) in y.iter_mut().enumerate() {
            let r = p.row_ptr[i]..p.row_ptr[i + 1];
            *yi = p.col_idx[r.clone()]
                .iter()
                .zip(&self.values[r])
                .fold(T::zero(), |s, (&j, &w)| s + w * x[j]);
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

    /// `A x` as a new vector (`f64`, the sum in `f64`).
    ///
    /// # Panics
    /// If `x.len()` is not the number of columns (see [`Self::try_mul_vec_into`]).
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.nrows()];
        self.mul_vec_into(x, &mut y);
        y
    }

    /// The dense matrix, row-major (for tests and small problems).
    pub fn to_dense(&self) -> Vec<Vec<T>> {
        let mut d = vec![vec![T::zero(); self.ncols()]; self.nrows()];
        for (i, row) in d.iter_mut().enumerate() {
            let (c, v) = self.row(i);
            for (&j, &w) in c.iter().zip(v) {
                row[j] = w;
            }
        }
        d
    }
}

impl TryFrom<&CsrMatrix> for CsrMatrix<f32> {
    type Error = MsphError;
    /// [`CsrMatrix::to_scalar`]`::<f32>`.
    fn try_from(a: &CsrMatrix) -> Result<Self, MsphError> {
        a.to_scalar()
    }
}

impl From<&CsrMatrix<f32>> for CsrMatrix {
    /// The same matrix in `f64` (exact).
    fn from(a: &CsrMatrix<f32>) -> Self {
        let values = a.values.iter().map(|&v| f64::from(v)).collect();
        CsrMatrix::new(a.pattern.clone(), values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrong_length_is_a_typed_error_or_a_named_panic() {
        let p = SparsityPattern::from_rows(3, vec![vec![0, 2], vec![1]]).unwrap();
        let a = CsrMatrix::new(Arc::new(p), vec![1.0, 2.0, 3.0]);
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

    /// Rows of 1 to 60 entries, values spread over eight decades with both signs, and an
    /// input vector of mixed signs (a deterministic generator).
    fn scattered_matrix() -> (CsrMatrix, Vec<f64>) {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let ncols = 200;
        let mut rows = Vec::new();
        for i in 0..300 {
            let len = 1 + i % 60;
            rows.push((0..len).map(|_| (next() * ncols as f64) as usize).collect());
        }
        let p = SparsityPattern::from_rows(ncols, rows).unwrap();
        let v = (0..p.nnz())
            .map(|_| (next() - 0.5) * 10f64.powf(8.0 * next() - 4.0))
            .collect();
        let x = (0..ncols).map(|_| 2.0 * next() - 1.0).collect();
        (CsrMatrix::new(Arc::new(p), v), x)
    }

    #[test]
    fn f32_values_are_the_f64_values_rounded_and_back_is_exact() {
        let (a, _) = scattered_matrix();
        let a32 = a.to_scalar::<f32>().unwrap();
        assert!(Arc::ptr_eq(a.pattern_arc(), a32.pattern_arc()));
        for (&v, &w) in a.values().iter().zip(a32.values()) {
            assert_eq!(w, v as f32);
            // Round to nearest: no other f32 is closer.
            let (lo, hi) = (f64::from(w.next_down()), f64::from(w.next_up()));
            let d = (f64::from(w) - v).abs();
            assert!(d <= (lo - v).abs() && d <= (hi - v).abs());
        }
        let back = CsrMatrix::from(&a32);
        assert_eq!(back, a32.to_scalar::<f64>().unwrap());
        assert_eq!(back.to_scalar::<f32>().unwrap(), a32);
        assert_eq!(CsrMatrix::<f32>::try_from(&a).unwrap(), a32);
        assert_eq!(a32.value_bytes() * 2, a.value_bytes());
    }

    #[test]
    fn a_weight_beyond_f32_names_its_row_and_column() {
        // Row 1 is empty: the entry at position 2 belongs to row 2, column 3.
        let p = SparsityPattern::from_rows(4, vec![vec![0, 1], vec![], vec![3]]).unwrap();
        let a = CsrMatrix::new(Arc::new(p), vec![1.0, 2.0, -1e39]);
        let e = a.to_scalar::<f32>().unwrap_err();
        assert_eq!(
            e,
            MsphError::WeightOutOfRange {
                row: 2,
                column: 3,
                value: -1e39,
                scalar: "f32"
            }
        );
        assert!(e.to_string().contains("keep the weights in f64"), "{e}");
        // The largest finite f32 and the subnormals are held (the latter to nearest).
        let p = SparsityPattern::from_rows(2, vec![vec![0, 1]]).unwrap();
        let a = CsrMatrix::new(Arc::new(p), vec![f64::from(f32::MAX), 1e-45]);
        assert_eq!(a.to_scalar::<f32>().unwrap().values(), &[f32::MAX, 1e-45]);
    }

    /// `gamma_k = k u / (1 - k u)`, the bound of a `k`-term sum's relative round-off.
    fn gamma(k: usize, u: f64) -> f64 {
        k as f64 * u / (1.0 - k as f64 * u)
    }

    #[test]
    fn f32_matvecs_are_within_their_stated_bounds() {
        let (a, x) = scattered_matrix();
        let a32 = a.to_scalar::<f32>().unwrap();
        let (u32_, u64_) = (0.5 * f64::from(f32::EPSILON), 0.5 * f64::EPSILON);
        let y64 = a.mul_vec(&x);
        let y32 = a32.mul_vec(&x);
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let mut z = vec![0.0f32; a.nrows()];
        a32.mul_vec_into_scalar(&x32, &mut z);
        let (mut worst_weights, mut worst_f32) = (0.0f64, 0.0f64);
        for i in 0..a.nrows() {
            let (c, w) = a.row(i);
            let n = c.len();
            let s: f64 = c.iter().zip(w).map(|(&j, &wj)| (wj * x[j]).abs()).sum();
            // f64 vectors: the weights' rounding, u S, plus the two f64 sums' round-off.
            let bound = u32_ * s + 3.0 * gamma(n, u64_) * s;
            let d = (y32[i] - y64[i]).abs();
            assert!(d <= bound, "row {i}: {d:e} > {bound:e}");
            worst_weights = worst_weights.max(d / (u32_ * s));
            // f32 vectors and an f32 sum: gamma_{n+2} S, plus the reference's f64 round-off.
            let bound = gamma(n + 2, u32_) * s + 2.0 * gamma(n, u64_) * s;
            let d = (f64::from(z[i]) - y64[i]).abs();
            assert!(d <= bound, "row {i}: {d:e} > {bound:e}");
            worst_f32 = worst_f32.max(d / (u32_ * s));
        }
        // The bounds are not vacuous: the rounding is seen, at a fair part of them.
        assert!(worst_weights > 0.1, "{worst_weights}");
        assert!(worst_f32 > 1.0, "{worst_f32}");
        // For f64 values the two mat-vecs agree (up to the sign of a zero).
        let mut z64 = vec![0.0; a.nrows()];
        a.mul_vec_into_scalar(&x, &mut z64);
        assert_eq!(z64, y64);
    }

    #[test]
    fn matvec() {
        let p = Arc::new(SparsityPattern::from_rows(3, vec![vec![0, 1], vec![2]]).unwrap());
        let a = CsrMatrix::new(p, vec![1.0, 2.0, 3.0]);
        assert_eq!(a.mul_vec(&[1.0, 1.0, 2.0]), vec![3.0, 6.0]);
    }
}
