//! A direct solve of `A x = b` on the crate's [`CsrMatrix`]: faer's sparse LU with partial
//! pivoting and a fill-reducing column ordering (COLAMD), factored once and applied to any
//! number of right-hand sides.
//!
//! Where the Krylov solvers of [`crate::krylov`] need an operator whose spectrum they can
//! handle, a sparse LU solves any nonsingular system, at the price of the fill-in: on the
//! operators' patterns its memory grows like `n^1.2` to `n^1.4` in 2D and `n^1.8` in 3D (tens of
//! thousands of unknowns in 3D, a few million in 2D, on a workstation).
//!
//! The factorisation is checked three ways, each a typed [`SolveError`] naming what failed:
//! the input (square, finite values, no row or column without a nonzero value), faer's
//! structural test (an elimination step with no pivot candidate), and a probe solve
//! `A x = A 1` after the factorisation, which catches exactly zero pivots (a numerically
//! singular matrix gives a non-finite `x`) and measures the accuracy of the factors:
//! [`SparseLu::probe_error`] is `max_i |x_i - 1|`, about `eps cond(A)`.
//!
//! ```
//! use msph::solve::SparseLu;
//! use msph::sparse::{CsrMatrix, SparsityPattern};
//! use std::sync::Arc;
//!
//! // -u'' = 1 on 50 interior points of (0, 1), u = 0 at the ends: u = x (1 - x) / 2.
//! let n: usize = 50;
//! let dx = 1.0 / (n + 1) as f64;
//! let rows = (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect::<Vec<_>>());
//! let p = Arc::new(SparsityPattern::from_rows(n, rows).unwrap());
//! let mut v = Vec::new();
//! for i in 0..n {
//!     for &j in p.row(i) {
//!         v.push(if j == i { 2.0 } else { -1.0 } / (dx * dx));
//!     }
//! }
//! let lu = SparseLu::factor(&CsrMatrix::new(p, v))?;
//! let u = lu.solve(&vec![1.0; n])?;
//! for (i, ui) in u.iter().enumerate() {
//!     let x = (i + 1) as f64 * dx;
//!     // Second differences are exact on quadratics: only round-off remains.
//!     assert!((ui - x * (1.0 - x) / 2.0).abs() < 1e-12);
//! }
//! # Ok::<(), msph::solve::SolveError>(())
//! ```

use crate::sparse::CsrMatrix;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::linalg::LuError;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use thiserror::Error;

/// Why a direct solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The matrix is not square.
    #[error("the matrix is {rows} x {cols}; a direct solve needs a square matrix")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A vector of the wrong length.
    #[error("{what}: expected length {expected}, found {found}")]
    LengthMismatch {
        /// Which vector.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A stored value is NaN or infinite.
    #[error("entry ({row}, {col}) is {value}, not finite; the matrix cannot be factored")]
    NonFinite {
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// The value.
        value: f64,
    },
    /// A row has no nonzero value: the matrix is singular (a Dirichlet row left empty, an
    /// isolated particle).
    #[error("row {row} has no nonzero entry: the matrix is singular; give the unknown an equation (a boundary condition, or a row of the operator)")]
    ZeroRow {
        /// The row.
        row: usize,
    },
    /// A column has no nonzero value: unknown `col` enters no equation.
    #[error("column {col} has no nonzero entry: unknown {col} enters no equation, the matrix is singular; remove it or couple it to its neighbours")]
    ZeroColumn {
        /// The column.
        col: usize,
    },
    /// The elimination found no pivot candidate at a step: the matrix is structurally
    /// singular (its pattern has no perfect matching).
    #[error("elimination step {step} of {size} found no nonzero pivot (the pattern is structurally singular): some set of unknowns couples to fewer equations than its size")]
    StructurallySingular {
        /// The step (in the fill-reducing column order).
        step: usize,
        /// The number of unknowns.
        size: usize,
    },
    /// A pivot of the factorisation is exactly zero: the probe solve `A x = A 1` gave a
    /// non-finite value at `unknown`.
    #[error("the factorisation has a zero pivot: the probe solve gives {value} at unknown {unknown}; the matrix is numerically singular (a null space: a pure Neumann problem needs its mean fixed, a Dirichlet problem its boundary rows eliminated)")]
    Singular {
        /// The first unknown whose probe value is not finite.
        unknown: usize,
        /// That value.
        value: f64,
    },
    /// faer failed for another reason (out of memory, index overflow).
    #[error("sparse LU: {0}")]
    Faer(String),
}

/// The sparse LU factors of a square [`CsrMatrix`] (see the module docs): factor once with
/// [`SparseLu::factor`], then [`SparseLu::solve`] for each right-hand side.
#[derive(Clone, Debug)]
pub struct SparseLu {
    lu: Lu<usize, f64>,
    n: usize,
    probe_error: f64,
}

impl SparseLu {
    /// Factors `a`: the symbolic analysis (ordering and elimination structure), the numeric
    /// factorisation, and the probe solve of the module docs.
    ///
    /// The CSR arrays of `A` are handed to faer as the CSC matrix `A^T` (the same arrays), and
    /// the solves use its transpose, so the matrix is not copied.
    ///
    /// # Errors
    /// [`SolveError::NotSquare`], [`SolveError::NonFinite`], [`SolveError::ZeroRow`],
    /// [`SolveError::ZeroColumn`], [`SolveError::StructurallySingular`],
    /// [`SolveError::Singular`] or [`SolveError::Faer`].
    pub fn factor(a: &CsrMatrix) -> Result<Self, SolveError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(SolveError::NotSquare {
                rows: n,
                cols: a.ncols(),
            });
        }
        check_entries(a)?;
        let p = a.pattern();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, p.row_ptr(), None, p.col_idx());
        let symbolic = SymbolicLu::try_new(sym).map_err(|e| SolveError::Faer(format!("{e:?}")))?;
        let mat = SparseColMatRef::new(sym, a.values());
        let lu = Lu::try_new_with_symbolic(symbolic, mat).map_err(|e| match e {
            LuError::SymbolicSingular { index } => SolveError::StructurallySingular {
                step: index,
                size: n,
            },
            LuError::Generic(e) => SolveError::Faer(format!("{e:?}")),
        })?;
        let mut lu = Self {
            lu,
            n,
            probe_error: 0.0,
        };
        let mut x = a.mul_vec(&vec![1.0; n]);
        lu.solve_in_place(&mut x)?;
        let mut err = 0.0f64;
        for (i, &xi) in x.iter().enumerate() {
            if !xi.is_finite() {
                return Err(SolveError::Singular {
                    unknown: i,
                    value: xi,
                });
            }
            err = err.max((xi - 1.0).abs());
        }
        lu.probe_error = err;
        Ok(lu)
    }

    /// The number of unknowns.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the system has no unknowns.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// `max_i |x_i - 1|` for the probe solve `A x = A 1` done by [`SparseLu::factor`]: the
    /// accuracy of the factors, about `eps cond(A)` (relative to a solution of size one).
    pub fn probe_error(&self) -> f64 {
        self.probe_error
    }

    /// The solution of `A x = b`.
    ///
    /// # Errors
    /// [`SolveError::LengthMismatch`] if `b` is not of the matrix's size.
    pub fn solve(&self, b: &[f64]) -> Result<Vec<f64>, SolveError> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x)?;
        Ok(x)
    }

    /// Solves `A x = b` in place: `b` holds the right-hand side on entry, `x` on return.
    ///
    /// # Errors
    /// [`SolveError::LengthMismatch`] if `b` is not of the matrix's size.
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), SolveError> {
        use faer::linalg::solvers::Solve;
        if b.len() != self.n {
            return Err(SolveError::LengthMismatch {
                what: "right-hand side",
                expected: self.n,
                found: b.len(),
            });
        }
        let rhs = faer::MatMut::from_column_major_slice_mut(b, self.n, 1);
        self.lu.solve_transpose_in_place(rhs);
        Ok(())
    }
}

/// Finite values, and a nonzero value in every row and every column.
fn check_entries(a: &CsrMatrix) -> Result<(), SolveError> {
    let n = a.nrows();
    let mut col_seen = vec![false; n];
    for i in 0..n {
        let (cols, vals) = a.row(i);
        let mut any = false;
        for (&j, &v) in cols.iter().zip(vals) {
            if !v.is_finite() {
                return Err(SolveError::NonFinite {
                    row: i,
                    col: j,
                    value: v,
                });
            }
            if v != 0.0 {
                any = true;
                col_seen[j] = true;
            }
        }
        if !any {
            return Err(SolveError::ZeroRow { row: i });
        }
    }
    match col_seen.iter().position(|&s| !s) {
        Some(col) => Err(SolveError::ZeroColumn { col }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::SparsityPattern;
    use std::sync::Arc;

    fn matrix(n: usize, rows: Vec<Vec<(usize, f64)>>) -> CsrMatrix {
        let p = SparsityPattern::from_rows(n, rows.iter().map(|r| r.iter().map(|e| e.0).collect()))
            .unwrap();
        let v = rows.iter().flatten().map(|e| e.1).collect();
        CsrMatrix::new(Arc::new(p), v)
    }

    /// A nonsymmetric 2D convection-diffusion matrix: the LU solve meets the residual of
    /// round-off (1e-12 relative, against a condition number of about 1e2).
    #[test]
    fn solves_a_nonsymmetric_system() {
        let m = 20;
        let n = m * m;
        let rows = (0..n)
            .map(|i| {
                let (ix, iy) = (i % m, i / m);
                let mut r = vec![(i, 4.5)];
                if ix > 0 {
                    r.push((i - 1, -1.5));
                }
                if ix + 1 < m {
                    r.push((i + 1, -1.0));
                }
                if iy > 0 {
                    r.push((i - m, -1.0));
                }
                if iy + 1 < m {
                    r.push((i + m, -0.5));
                }
                r.sort_by_key(|e| e.0);
                r
            })
            .collect();
        let a = matrix(n, rows);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let lu = SparseLu::factor(&a).unwrap();
        assert!(lu.probe_error() < 1e-12, "{}", lu.probe_error());
        let x = lu.solve(&b).unwrap();
        let r = a.mul_vec(&x);
        let res = r
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(res < 1e-12, "{res}");
        assert!(matches!(
            lu.solve(&[1.0; 3]),
            Err(SolveError::LengthMismatch {
                expected: 400,
                found: 3,
                ..
            })
        ));
    }

    #[test]
    fn singular_matrices_are_named() {
        // A zero row.
        let a = matrix(3, vec![vec![(0, 1.0)], vec![(1, 0.0)], vec![(2, 1.0)]]);
        assert_eq!(
            SparseLu::factor(&a).unwrap_err(),
            SolveError::ZeroRow { row: 1 }
        );
        // A zero column.
        let a = matrix(
            3,
            vec![vec![(0, 1.0), (1, 2.0)], vec![(1, 1.0)], vec![(1, 3.0)]],
        );
        assert_eq!(
            SparseLu::factor(&a).unwrap_err(),
            SolveError::ZeroColumn { col: 2 }
        );
        // Rows 1 and 2 both only couple to column 2: structurally singular.
        let a = matrix(
            3,
            vec![
                vec![(0, 1.0), (1, 1.0), (2, 1.0)],
                vec![(2, 1.0)],
                vec![(2, 2.0)],
            ],
        );
        assert!(matches!(
            SparseLu::factor(&a).unwrap_err(),
            SolveError::StructurallySingular { size: 3, .. } | SolveError::Singular { .. }
        ));
        // Numerically singular: two equal rows on a full pattern.
        let a = matrix(2, vec![vec![(0, 1.0), (1, 2.0)], vec![(0, 1.0), (1, 2.0)]]);
        assert!(matches!(
            SparseLu::factor(&a).unwrap_err(),
            SolveError::Singular { .. } | SolveError::StructurallySingular { .. }
        ));
        let a = matrix(2, vec![vec![(0, f64::NAN)], vec![(1, 1.0)]]);
        assert!(matches!(
            SparseLu::factor(&a).unwrap_err(),
            SolveError::NonFinite { row: 0, col: 0, .. }
        ));
    }
}
