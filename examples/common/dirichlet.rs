//! Dirichlet boundary particles by elimination.

use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// The rows and columns of the unknown (not held) particles of an operator `L`, and the
/// coupling to the held ones: for interior rows `i`, `sum_j L_ij u_j = (L_II u_I)_i + c_i` with
/// `c_i = sum_{j held} L_ij g_j`.
pub struct Restricted {
    /// `L_II` on the unknowns, in the order of `unknowns`.
    pub matrix: CsrMatrix,
    /// `c = L_IB g_B`, one per unknown.
    pub coupling: Vec<f64>,
    /// The particle index of each unknown.
    pub unknowns: Vec<usize>,
}

/// Restricts the `n x n` operator `l` to the particles with `held[i] == false`, with the held
/// values `g` (read at held particles only) moved to the coupling vector. `scale` multiplies the
/// matrix and the coupling (e.g. -1 for `-Laplacian`, or a diffusivity).
pub fn restrict(l: &CsrMatrix, held: &[bool], g: &[f64], scale: f64) -> Restricted {
    let n = l.nrows();
    let mut index = vec![usize::MAX; n];
    let mut unknowns = Vec::new();
    for i in 0..n {
        if !held[i] {
            index[i] = unknowns.len();
            unknowns.push(i);
        }
    }
    let mut row_ptr = Vec::with_capacity(unknowns.len() + 1);
    row_ptr.push(0);
    let mut col_idx = Vec::new();
    let mut values = Vec::new();
    let mut coupling = Vec::with_capacity(unknowns.len());
    for &i in &unknowns {
        let (cols, vals) = l.row(i);
        let mut c = 0.0;
        for (&j, &w) in cols.iter().zip(vals) {
            if held[j] {
                c += w * g[j];
            } else {
                // Columns stay sorted: `index` is increasing on the unknowns.
                col_idx.push(index[j]);
                values.push(scale * w);
            }
        }
        coupling.push(scale * c);
        row_ptr.push(col_idx.len());
    }
    let m = unknowns.len();
    let pattern =
        SparsityPattern::new(m, m, row_ptr, col_idx).expect("restricted rows stay sorted");
    Restricted {
        matrix: CsrMatrix::new(Arc::new(pattern), values),
        coupling,
        unknowns,
    }
}
