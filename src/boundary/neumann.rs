//! Neumann rows: the normal derivative `n . grad u` at boundary particles, from the rows of
//! the gradient operator.

use super::BoundaryFlags;
use crate::error::{check_len, MsphError, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// The `n x n` normal-derivative operator at the particles with `at[i]`: row `i` is
/// `sum_a n_a(i) G_a(i, .)`, with `n(i)` the outward unit normal of particle `i` and `G_a` the
/// gradient's component matrices (`Derivative::D(a)`); the other rows are empty. Applied to a
/// field `u`, it gives `du/dn` at those particles, to the order of the gradient's stencils
/// there (one-sided at a boundary: `O(h^2)` at Taylor order 2).
///
/// # Errors
/// [`MsphError::LengthMismatch`] for `gradient` not of `D` matrices of one `n x n` shape
/// (`n = flags.len()`) or `at` not one per particle; [`MsphError::BadBoundary`] naming a
/// particle with `at[i]` that is not flagged on the boundary (it has no normal).
pub fn normal_derivative<const D: usize>(
    gradient: &[CsrMatrix],
    flags: &BoundaryFlags<D>,
    at: &[bool],
) -> Result<CsrMatrix> {
    let n = flags.len();
    check_inputs::<D>(n, gradient, at)?;
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        rows.push(if at[i] {
            normal_row(gradient, flags, i)?
        } else {
            Vec::new()
        });
    }
    Ok(from_rows(n, rows))
}

/// The operator of a problem with Neumann conditions at the particles with `at[i]`: row `i`
/// of `scale L` where `!at[i]` (the PDE) and the normal derivative of
/// [`normal_derivative`] where `at[i]` (the boundary condition `du/dn = h`). The problem
/// `scale L u = f` inside, `du/dn = h` at `at`, is `M u = r` with `r_i = f_i` or `h_i`; a
/// Dirichlet part of the boundary is then eliminated from `M` as from any operator
/// ([`Dirichlet`](super::Dirichlet)). With Neumann conditions on the whole boundary of a
/// Poisson problem, `M` is singular (constants): fix a value, or add a reaction term.
///
/// # Errors
/// As [`normal_derivative`], and [`MsphError::LengthMismatch`] for `l` not `n x n`.
pub fn neumann_rows<const D: usize>(
    l: &CsrMatrix,
    gradient: &[CsrMatrix],
    flags: &BoundaryFlags<D>,
    at: &[bool],
    scale: f64,
) -> Result<CsrMatrix> {
    let n = flags.len();
    check_inputs::<D>(n, gradient, at)?;
    check_len("operator rows (one per particle)", n, l.nrows())?;
    check_len("operator columns (one per particle)", n, l.ncols())?;
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        rows.push(if at[i] {
            normal_row(gradient, flags, i)?
        } else {
            let (c, v) = l.row(i);
            c.iter().zip(v).map(|(&j, &w)| (j, scale * w)).collect()
        });
    }
    Ok(from_rows(n, rows))
}

fn check_inputs<const D: usize>(n: usize, gradient: &[CsrMatrix], at: &[bool]) -> Result<()> {
    check_len("gradient components (one per axis)", D, gradient.len())?;
    for g in gradient {
        check_len("gradient rows (one per particle)", n, g.nrows())?;
        check_len("gradient columns (one per particle)", n, g.ncols())?;
    }
    check_len("Neumann mask (one per particle)", n, at.len())
}

/// `sum_a n_a G_a(i, .)`, merged by column.
fn normal_row<const D: usize>(
    gradient: &[CsrMatrix],
    flags: &BoundaryFlags<D>,
    i: usize,
) -> Result<Vec<(usize, f64)>> {
    let normal = flags.normal(i).ok_or_else(|| MsphError::BadBoundary {
        particle: i,
        why: "a Neumann condition is asked of an interior particle (it has no normal)".into(),
        fix: "flag it as a boundary particle with its outward normal, or leave it out of the Neumann mask",
    })?;
    let mut row: Vec<(usize, f64)> = Vec::new();
    for (g, &na) in gradient.iter().zip(&normal) {
        let (c, v) = g.row(i);
        row.extend(c.iter().zip(v).map(|(&j, &w)| (j, na * w)));
    }
    row.sort_by_key(|e| e.0);
    let mut merged: Vec<(usize, f64)> = Vec::with_capacity(row.len());
    for (j, w) in row {
        match merged.last_mut() {
            Some(last) if last.0 == j => last.1 += w,
            _ => merged.push((j, w)),
        }
    }
    Ok(merged)
}

fn from_rows(n: usize, rows: Vec<Vec<(usize, f64)>>) -> CsrMatrix {
    let values = rows.iter().flatten().map(|e| e.1).collect();
    let pattern =
        SparsityPattern::from_rows(n, rows.iter().map(|r| r.iter().map(|e| e.0).collect()))
            .expect("columns in range");
    CsrMatrix::new(Arc::new(pattern), values)
}
