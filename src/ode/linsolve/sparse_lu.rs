//! Sparse LU of a matrix with a fixed pattern, refactorised in place: faer's low-level sparse
//! LU with the symbolic analysis (fill-reducing column ordering, elimination structure) done
//! once, and the numeric factors and the scratch memory of the factorisation and of the
//! solves kept across refactorisations, so that a refactorisation allocates nothing once the
//! first one has sized the factors.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Par};
use std::cell::RefCell;

use crate::sparse::SparsityPattern;

/// A scalar [`SparseLu`] factorises: `f64` or `faer::c64`.
pub trait SparseScalar: faer::traits::ComplexField + Copy + Default + std::fmt::Debug {}
impl SparseScalar for f64 {}
impl SparseScalar for faer::c64 {}

/// Sparse LU of a matrix with a fixed pattern: faer's LU with the symbolic analysis done once.
///
/// The matrix is handed to faer as the CSC matrix `A^T` (same arrays as the CSR of `A`), and
/// `A x = b` is solved as the transposed system `(A^T)^T x = b`, so no conversion is needed.
/// Each [`Self::factor`] overwrites the numeric factors of the previous one in their own
/// storage (`P A^T Q = L U` with partial pivoting by rows).
///
/// Real (`f64`, the default) or complex (`faer::c64`, for the complex iteration matrix of
/// [`Radau`](crate::ode::Radau)).
pub struct SparseLu<T: SparseScalar = f64> {
    pattern: SparsityPattern,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, T>,
    factored: bool,
    values: Vec<T>,
    factor_scratch: MemBuffer,
    solve_scratch: RefCell<MemBuffer>,
}

fn par() -> Par {
    faer::get_global_parallelism()
}

impl<T: SparseScalar> SparseLu<T> {
    /// The symbolic analysis of a square pattern.
    pub fn new(pattern: SparsityPattern) -> Result<Self, String> {
        let n = pattern.nrows();
        let sym =
            SymbolicSparseColMatRef::new_checked(n, n, pattern.row_ptr(), None, pattern.col_idx());
        let symbolic = factorize_symbolic_lu(sym, Default::default())
            .map_err(|e| format!("sparse LU symbolic analysis: {e:?}"))?;
        let nnz = pattern.nnz();
        let (factor_scratch, solve_scratch) = scratch::<T>(&symbolic)?;
        Ok(Self {
            pattern,
            symbolic,
            numeric: NumericLu::new(),
            factored: false,
            values: vec![T::default(); nnz],
            factor_scratch,
            solve_scratch: RefCell::new(solve_scratch),
        })
    }
    /// The pattern of the matrix.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The values (CSR order of [`Self::pattern`]), to be filled before [`Self::factor`].
    pub fn values_mut(&mut self) -> &mut [T] {
        &mut self.values
    }
    /// Numeric factorisation, reusing the symbolic analysis and the factors' storage.
    pub fn factor(&mut self) -> Result<(), String> {
        let n = self.pattern.nrows();
        let sym = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            self.pattern.row_ptr(),
            None,
            self.pattern.col_idx(),
        );
        let mat = SparseColMatRef::new(sym, &self.values);
        self.factored = false;
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                mat,
                par(),
                MemStack::new(&mut self.factor_scratch),
                Default::default(),
            )
            .map_err(|e| format!("sparse LU: {e:?}"))?;
        self.factored = true;
        Ok(())
    }
    /// Solves `A x = b` in place.
    ///
    /// # Panics
    /// Before a successful [`Self::factor`].
    pub fn solve(&self, b: &mut [T]) {
        assert!(self.factored, "factor() before solve()");
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let n = b.len();
        let rhs = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        let mut scratch = self.solve_scratch.borrow_mut();
        lu.solve_transpose_in_place_with_conj(Conj::No, rhs, par(), MemStack::new(&mut scratch));
    }
}

/// The scratch memory of a numeric factorisation and of a one-column solve.
fn scratch<T: SparseScalar>(
    symbolic: &SymbolicLu<usize>,
) -> Result<(MemBuffer, MemBuffer), String> {
    let oom = |_| "sparse LU: out of memory for the scratch space".to_string();
    let f =
        MemBuffer::try_new(symbolic.factorize_numeric_lu_scratch::<T>(par(), Default::default()))
            .map_err(oom)?;
    let s = MemBuffer::try_new(
        symbolic
            .solve_in_place_scratch::<T>(1, par())
            .or(symbolic.solve_transpose_in_place_scratch::<T>(1, par())),
    )
    .map_err(oom)?;
    Ok((f, s))
}

impl<T: SparseScalar> Clone for SparseLu<T> {
    /// The same factors; fresh scratch memory.
    fn clone(&self) -> Self {
        let (factor_scratch, solve_scratch) =
            scratch::<T>(&self.symbolic).expect("the original's scratch fitted in memory");
        Self {
            pattern: self.pattern.clone(),
            symbolic: self.symbolic.clone(),
            numeric: self.numeric.clone(),
            factored: self.factored,
            values: self.values.clone(),
            factor_scratch,
            solve_scratch: RefCell::new(solve_scratch),
        }
    }
}

impl<T: SparseScalar> std::fmt::Debug for SparseLu<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.pattern.nrows())
            .field("nnz", &self.pattern.nnz())
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tridiagonal matrix with diagonal `d` and off-diagonals `-1`, `2` (not symmetric).
    fn fill(lu: &mut SparseLu, d: f64) {
        let p = lu.pattern().clone();
        let v = lu.values_mut();
        for i in 0..p.nrows() {
            for (k, &j) in p.row_range(i).zip(p.row(i)) {
                v[k] = if i == j {
                    d + i as f64 * 0.01
                } else if j < i {
                    -1.0
                } else {
                    2.0
                };
            }
        }
    }

    fn residual(d: f64, x: &[f64], b: &[f64]) -> f64 {
        let n = x.len();
        (0..n)
            .map(|i| {
                let mut r = (d + i as f64 * 0.01) * x[i] - b[i];
                if i > 0 {
                    r -= x[i - 1];
                }
                if i + 1 < n {
                    r += 2.0 * x[i + 1];
                }
                r.abs()
            })
            .fold(0.0, f64::max)
    }

    /// Refactorising in the same storage with other values, and a clone of a factorised LU,
    /// solve their own systems: residuals below 1e-12 (the matrices are diagonally dominant,
    /// condition number below 10, so the solve is accurate to a few ulps).
    #[test]
    fn refactor_in_place_and_clone() {
        let n: usize = 200;
        let rows = (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect());
        let p = SparsityPattern::from_rows(n, rows).unwrap();
        let mut lu = SparseLu::new(p).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        for d in [5.0, 9.0, 4.5] {
            fill(&mut lu, d);
            lu.factor().unwrap();
            let mut x = b.clone();
            lu.solve(&mut x);
            assert!(residual(d, &x, &b) < 1e-12, "d = {d}");
        }
        let copy = lu.clone();
        fill(&mut lu, 7.0);
        lu.factor().unwrap();
        let mut x = b.clone();
        copy.solve(&mut x);
        assert!(residual(4.5, &x, &b) < 1e-12, "the clone keeps its factors");
    }
}
