//! Distributed sparse matrices: the owned rows of each rank, with global indices
//! ([`GlobalRows`], what a user hands to PETSc's `MatSetValues` or another solver) or ready for
//! mat-vecs with a halo exchange ([`DistMatrix`]).

use super::{agree, sum_u64, HaloExchange, Result};
use crate::error::MsphError;
use crate::sparse::{CsrMatrix, SparsityPattern};
use mpi::traits::*;
use rayon::prelude::*;
use std::sync::Arc;

/// Rows of a distributed matrix held by one rank, in compressed rows with global indices.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct GlobalRows {
    /// The global index of each row (increasing).
    pub rows: Vec<usize>,
    /// Row `k` holds entries `row_ptr[k]..row_ptr[k + 1]`.
    pub row_ptr: Vec<usize>,
    /// The global column index of each entry (increasing within a row).
    pub cols: Vec<usize>,
    /// The value of each entry.
    pub values: Vec<f64>,
}

impl GlobalRows {
    /// Rows from their parts.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`] for inconsistent lengths, [`MsphError::BadParameter`] for
    /// rows or a row's columns not increasing.
    pub fn new(
        rows: Vec<usize>,
        row_ptr: Vec<usize>,
        cols: Vec<usize>,
        values: Vec<f64>,
    ) -> std::result::Result<Self, MsphError> {
        if row_ptr.len() != rows.len() + 1 || row_ptr[0] != 0 {
            return Err(MsphError::LengthMismatch {
                what: "row pointers (rows + 1, starting at 0)",
                expected: rows.len() + 1,
                found: row_ptr.len(),
            });
        }
        let nnz = *row_ptr.last().expect("nonempty");
        for (what, len) in [("column indices", cols.len()), ("values", values.len())] {
            if len != nnz {
                return Err(MsphError::LengthMismatch {
                    what,
                    expected: nnz,
                    found: len,
                });
            }
        }
        if let Some(w) = rows.windows(2).find(|w| w[0] >= w[1]) {
            return Err(MsphError::BadParameter {
                name: "row index",
                value: w[1] as f64,
                why: "rows must be given in increasing global index",
            });
        }
        for k in 0..rows.len() {
            if row_ptr[k] > row_ptr[k + 1] {
                return Err(MsphError::BadParameter {
                    name: "row pointer",
                    value: row_ptr[k + 1] as f64,
                    why: "row pointers must not decrease",
                });
            }
            if let Some(w) = cols[row_ptr[k]..row_ptr[k + 1]]
                .windows(2)
                .find(|w| w[0] >= w[1])
            {
                return Err(MsphError::BadParameter {
                    name: "column index",
                    value: w[1] as f64,
                    why: "the columns of a row must increase",
                });
            }
        }
        Ok(Self {
            rows,
            row_ptr,
            cols,
            values,
        })
    }

    /// Number of rows held.
    pub fn len(&self) -> usize {
        self.rows.len()
    }
    /// Whether no rows are held.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
    /// The columns and values of the `k`-th row held.
    pub fn row(&self, k: usize) -> (&[usize], &[f64]) {
        let r = self.row_ptr[k]..self.row_ptr[k + 1];
        (&self.cols[r.clone()], &self.values[r])
    }

    /// Dirichlet elimination: the rows and columns of the unknowns (`held(j)` false), scaled by
    /// `scale`, and per remaining row the coupling `scale sum_{j held} a_ij g(j)` to move to the
    /// right-hand side (summed in the row's order). Unknowns keep their global indices.
    pub fn restrict(
        &self,
        held: impl Fn(usize) -> bool,
        g: impl Fn(usize) -> f64,
        scale: f64,
    ) -> (Self, Vec<f64>) {
        let mut out = Self {
            rows: Vec::new(),
            row_ptr: vec![0],
            cols: Vec::new(),
            values: Vec::new(),
        };
        let mut coupling = Vec::new();
        for (k, &i) in self.rows.iter().enumerate() {
            if held(i) {
                continue;
            }
            let (cols, vals) = self.row(k);
            let mut c = 0.0;
            for (&j, &w) in cols.iter().zip(vals) {
                if held(j) {
                    c += w * g(j);
                } else {
                    out.cols.push(j);
                    out.values.push(scale * w);
                }
            }
            out.rows.push(i);
            out.row_ptr.push(out.cols.len());
            coupling.push(scale * c);
        }
        (out, coupling)
    }
}

/// A square distributed matrix: each rank holds the rows it owns over local columns (its owned
/// unknowns, then halo slots filled by a [`HaloExchange`]). A row keeps the order of its
/// global columns, so a mat-vec sums each row as the single-process one does.
#[derive(Clone, Debug)]
pub struct DistMatrix {
    rows: Vec<usize>,
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
    halo: Vec<usize>,
    /// Whether each row uses a halo value.
    border: Vec<bool>,
    plan: HaloExchange,
    n_global: usize,
}

impl DistMatrix {
    /// The matrix of the rows each rank holds (consumed: their arrays are reused) (the rows of all ranks together the unknowns
    /// `0..N`, in any spread), with `owner(j)` the rank owning a column `j` this rank does not.
    /// Collective.
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] naming a column whose owner is unknown or does not own it.
    pub fn new<C: Communicator>(
        comm: &C,
        a: GlobalRows,
        owner: impl Fn(usize) -> Option<usize>,
    ) -> Result<Self> {
        let n = a.rows.len();
        let mut halo: Vec<(usize, usize)> = Vec::new();
        let mut bad = None;
        for &j in &a.cols {
            if a.rows.binary_search(&j).is_err() {
                match owner(j) {
                    Some(r) => halo.push((r, j)),
                    None => {
                        bad.get_or_insert(j);
                    }
                }
            }
        }
        let check = match bad {
            Some(j) => Err(MsphError::BadParameter {
                name: "column (global index)",
                value: j as f64,
                why: "neither owned here nor of a known owner",
            }),
            None => Ok(()),
        };
        agree(comm, "the distributed matrix's columns", check)?;
        halo.sort_unstable();
        halo.dedup();
        let plan = HaloExchange::new(comm, &a.rows, &halo)?;
        let mut by_id: Vec<(usize, usize)> = halo
            .iter()
            .enumerate()
            .map(|(k, &(_, j))| (j, n + k))
            .collect();
        by_id.sort_unstable();
        let GlobalRows {
            rows,
            row_ptr,
            mut cols,
            values,
        } = a;
        // Global columns become local ones in place: the entries are the largest array.
        for j in cols.iter_mut() {
            *j = match rows.binary_search(j) {
                Ok(k) => k,
                Err(_) => by_id[by_id.partition_point(|e| e.0 < *j)].1,
            };
        }
        let border = (0..n)
            .map(|i| cols[row_ptr[i]..row_ptr[i + 1]].iter().any(|&j| j >= n))
            .collect();
        Ok(Self {
            rows,
            row_ptr,
            cols,
            values,
            border,
            halo: halo.iter().map(|e| e.1).collect(),
            plan,
            n_global: sum_u64(comm, n as u64) as usize,
        })
    }

    /// Rows (unknowns) owned here.
    pub fn len(&self) -> usize {
        self.rows.len()
    }
    /// Whether no rows are owned here.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
    /// Rows over all ranks.
    pub fn global_len(&self) -> usize {
        self.n_global
    }
    /// The global index of each owned row (increasing).
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }
    /// The global index of each halo slot.
    pub fn halo(&self) -> &[usize] {
        &self.halo
    }
    /// The exchange before each mat-vec.
    pub fn exchange(&self) -> &HaloExchange {
        &self.plan
    }
    /// Stored entries of the owned rows.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// `y = A x` on the owned rows: `x` and `y` hold the owned unknowns, `work` is resized to
    /// owned plus halo. The rows that use no halo value are computed while the halo exchange is
    /// in flight, the others after it; every row is summed in its stored order either way.
    /// Collective.
    pub fn apply_with<C: Communicator>(
        &self,
        comm: &C,
        x: &[f64],
        y: &mut [f64],
        work: &mut Vec<f64>,
    ) {
        let n = self.rows.len();
        work.resize(n + self.halo.len(), 0.0);
        work[..n].copy_from_slice(x);
        let (own, halo) = work.split_at_mut(n);
        let own: &[f64] = own;
        self.plan
            .exchange_while(comm, own, halo, || self.rows_into(own, y, false));
        self.rows_into(work, y, true);
    }

    /// `y_i = sum_k a_ik w_k` for the rows that use halo values (`border`) or those that do not.
    fn rows_into(&self, w: &[f64], y: &mut [f64], border: bool) {
        const CHUNK: usize = 4096;
        y.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
            for (k, yi) in out.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                if self.border[i] != border {
                    continue;
                }
                let r = self.row_ptr[i]..self.row_ptr[i + 1];
                *yi = self.cols[r.clone()]
                    .iter()
                    .zip(&self.values[r])
                    .map(|(&j, &a)| a * w[j])
                    .sum();
            }
        });
    }

    /// `A x` on the owned rows. Collective.
    pub fn apply<C: Communicator>(&self, comm: &C, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.rows.len()];
        self.apply_with(comm, x, &mut y, &mut Vec::new());
        y
    }

    /// The diagonal block: the owned rows over the owned columns (what a per-rank
    /// preconditioner factorises).
    pub fn diagonal_block(&self) -> CsrMatrix {
        let n = self.rows.len();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let (mut cols, mut vals) = (Vec::new(), Vec::new());
        for i in 0..n {
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                if self.cols[k] < n {
                    cols.push(self.cols[k]);
                    vals.push(self.values[k]);
                }
            }
            row_ptr.push(cols.len());
        }
        // Owned columns increase with the global index, which increases along a row.
        let p = SparsityPattern::new(n, n, row_ptr, cols).expect("owned columns stay sorted");
        CsrMatrix::new(Arc::new(p), vals)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_rows_are_named() {
        let e = GlobalRows::new(vec![3, 1], vec![0, 1, 2], vec![0, 1], vec![1.0, 2.0]);
        assert!(
            matches!(e, Err(MsphError::BadParameter { name: "row index", value, .. }) if value == 1.0)
        );
        let e = GlobalRows::new(vec![1], vec![0, 2], vec![5, 4], vec![1.0, 2.0]);
        assert!(
            matches!(e, Err(MsphError::BadParameter { name: "column index", value, .. }) if value == 4.0)
        );
        let e = GlobalRows::new(vec![1], vec![0, 2], vec![4, 5], vec![1.0]);
        assert!(matches!(e, Err(MsphError::LengthMismatch { .. })));
    }

    #[test]
    fn restriction_moves_held_columns_to_the_coupling() {
        // Rows 1, 2, 4 of a matrix over 0..6; particles 0 and 4 held.
        let a = GlobalRows::new(
            vec![1, 2, 4],
            vec![0, 3, 5, 7],
            vec![0, 1, 2, 2, 4, 3, 4],
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
        )
        .unwrap();
        let held = |j: usize| j == 0 || j == 4;
        let (r, c) = a.restrict(held, |j| 10.0 * j as f64, -1.0);
        assert_eq!(r.rows, vec![1, 2]);
        assert_eq!(r.row(0), (&[1, 2][..], &[-2.0, -3.0][..]));
        assert_eq!(r.row(1), (&[2][..], &[-4.0][..]));
        assert_eq!(c, vec![-0.0, -(5.0 * 40.0)]);
    }
}
