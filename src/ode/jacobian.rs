//! Finite-difference Jacobians with Curtis-Powell-Reid column grouping.
//!
//! Two columns `j`, `k` of `J = df/dy` may be perturbed in the same right-hand-side evaluation
//! if no row has an entry in both (they are not adjacent in the *column intersection graph*).
//! [`color_columns`] colours that graph greedily (Curtis, Powell and Reid, IMA J. Appl. Math. 13,
//! 1974; Coleman and Moré, SIAM J. Numer. Anal. 20, 1983), so a banded Jacobian with bandwidths
//! `kl`, `ku` needs `kl + ku + 1` evaluations whatever `n` is.
//!
//! The increment for column `j` is CVODE's `σ_j = max(sqrt(u) |y_j|, σ_min / w_j)` with the
//! sign of `y_j` (so a positive quantity stays positive), `u` the unit roundoff, `w_j` the
//! error weight and `σ_min = 1000 u |h| n ||f||` (or 1 if that is zero), which keeps the
//! increment above roundoff for components near zero.

use super::{OdeSystem, RhsError, UROUND};
use crate::sparse::SparsityPattern;

/// A greedy colouring of the columns of `pattern` such that no row has two entries of one
/// colour. Returns the colour of every column and the number of colours.
pub fn color_columns(pattern: &SparsityPattern) -> (Vec<usize>, usize) {
    let (nrows, ncols) = (pattern.nrows(), pattern.ncols());
    // Column -> rows (CSC structure).
    let mut count = vec![0usize; ncols + 1];
    for &j in pattern.col_idx() {
        count[j + 1] += 1;
    }
    for j in 0..ncols {
        count[j + 1] += count[j];
    }
    let mut rows = vec![0usize; pattern.nnz()];
    let mut next = count.clone();
    for i in 0..nrows {
        for &j in pattern.row(i) {
            rows[next[j]] = i;
            next[j] += 1;
        }
    }
    let mut color = vec![usize::MAX; ncols];
    let mut mark: Vec<usize> = Vec::new();
    let mut ncolors = 0;
    for j in 0..ncols {
        // Colours used by columns sharing a row with j.
        for &i in &rows[count[j]..count[j + 1]] {
            for &k in pattern.row(i) {
                let c = color[k];
                if c != usize::MAX {
                    if c >= mark.len() {
                        mark.resize(c + 1, usize::MAX);
                    }
                    mark[c] = j;
                }
            }
        }
        let c = (0..).find(|&c| c >= mark.len() || mark[c] != j).unwrap();
        color[j] = c;
        ncolors = ncolors.max(c + 1);
    }
    (color, ncolors)
}

/// One colour group: the columns it perturbs, each with its (row, value position) pairs.
type Group = Vec<(usize, Vec<(usize, usize)>)>;

/// A finite-difference Jacobian evaluator for a fixed pattern (or dense).
#[derive(Clone, Debug)]
pub struct FdJacobian {
    n: usize,
    /// For each colour: the columns it perturbs, and for each the (row, value position) pairs.
    groups: Vec<Group>,
    ytmp: Vec<f64>,
    ftmp: Vec<f64>,
}

impl FdJacobian {
    /// Prepares the colouring for `pattern` (`None` = dense, one column per evaluation).
    pub fn new(n: usize, pattern: Option<&SparsityPattern>) -> Self {
        let groups = match pattern {
            None => (0..n)
                .map(|j| vec![(j, (0..n).map(|i| (i, i * n + j)).collect())])
                .collect(),
            Some(p) => {
                let (color, nc) = color_columns(p);
                let mut cols: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
                for i in 0..n {
                    for (k, &j) in p.row_range(i).zip(p.row(i)) {
                        cols[j].push((i, k));
                    }
                }
                let mut groups: Vec<Group> = vec![Vec::new(); nc];
                for (j, c) in cols.into_iter().enumerate() {
                    groups[color[j]].push((j, c));
                }
                groups
            }
        };
        Self {
            n,
            groups,
            ytmp: vec![0.0; n],
            ftmp: vec![0.0; n],
        }
    }

    /// Number of right-hand-side evaluations per Jacobian.
    pub fn num_colors(&self) -> usize {
        self.groups.len()
    }

    /// Fills `values` with forward differences around `(t, y)` where `f0 = f(t, y)`, `w` are the
    /// error weights and `h` the step size. Returns the number of rhs calls made.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        f0: &[f64],
        w: &[f64],
        h: f64,
        values: &mut [f64],
    ) -> Result<usize, RhsError> {
        let n = self.n;
        let srur = UROUND.sqrt();
        let fnorm = super::wrms(f0, w);
        let min_inc = if fnorm != 0.0 {
            1000.0 * h.abs() * UROUND * n as f64 * fnorm
        } else {
            1.0
        };
        let mut calls = 0;
        self.ytmp.copy_from_slice(y);
        for group in &self.groups {
            let mut incs = Vec::with_capacity(group.len());
            for (j, _) in group {
                let yj = y[*j];
                let mut inc = (srur * yj.abs()).max(min_inc / w[*j]);
                if yj < 0.0 {
                    inc = -inc;
                }
                // Make the increment exactly representable as a difference.
                let yp = yj + inc;
                inc = yp - yj;
                self.ytmp[*j] = yp;
                incs.push(inc);
            }
            calls += 1;
            let r = sys.rhs(t, &self.ytmp, &mut self.ftmp);
            for (j, _) in group {
                self.ytmp[*j] = y[*j];
            }
            r?;
            for ((_, entries), inc) in group.iter().zip(&incs) {
                let inv = 1.0 / inc;
                for &(i, k) in entries {
                    values[k] = (self.ftmp[i] - f0[i]) * inv;
                }
            }
        }
        Ok(calls)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banded_pattern_needs_bandwidth_colors() {
        let n = 50;
        let rows = (0..n).map(|i: usize| (i.saturating_sub(2)..(i + 3).min(n)).collect::<Vec<_>>());
        let p = SparsityPattern::from_rows(n, rows).unwrap();
        let (color, nc) = color_columns(&p);
        assert_eq!(nc, 5);
        for i in 0..n {
            let mut seen = std::collections::HashSet::new();
            for &j in p.row(i) {
                assert!(
                    seen.insert(color[j]),
                    "row {i} has two columns of colour {}",
                    color[j]
                );
            }
        }
    }
}
