//! Diagonal balancing of a sparse matrix (Osborne's iteration as Parlett and Reinsch, 1969,
//! and LAPACK's `dgebal` do it): `B = D A D^{-1}` with `D` diagonal of powers of two, so that
//! every row and its column have about the same off-diagonal 1-norm.
//!
//! `B` has exactly `A`'s eigenvalues (the powers of two make the scaling exact in floating
//! point), and for an operator whose unknowns have very different scales (stress and velocity,
//! fine and coarse cells) it is far nearer normal: its field of values, where Arnoldi's Ritz
//! values wander before they converge, shrinks towards the spectrum, and its eigenvalues are
//! better conditioned.

use crate::sparse::CsrMatrix;

/// `D A D^{-1}` with Osborne's sweeps until no scale changes (at most 20 sweeps).
pub(crate) fn balance(a: &CsrMatrix) -> CsrMatrix {
    let n = a.nrows();
    let at = crate::derived::transpose(a);
    let mut d = vec![1.0f64; n];
    for _ in 0..20 {
        let mut changed = false;
        for i in 0..n {
            let off = |m: &CsrMatrix, up: bool| -> f64 {
                let (cols, vals) = m.row(i);
                cols.iter()
                    .zip(vals)
                    .filter(|&(&j, _)| j != i)
                    .map(|(&j, v)| v.abs() * if up { d[i] / d[j] } else { d[j] / d[i] })
                    .sum()
            };
            let (r, c) = (off(a, true), off(&at, false));
            if r == 0.0 || c == 0.0 || !(r + c).is_finite() {
                continue;
            }
            // f = 2^k nearest sqrt(c / r): the row scales by f, the column by 1 / f.
            let f = (0.5 * (c / r).log2()).round().exp2();
            if f != 1.0 && r * f + c / f < 0.95 * (r + c) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut b = a.clone();
    for i in 0..n {
        let range = a.pattern().row_range(i);
        let cols = a.pattern().row(i);
        for (v, &j) in b.values_mut()[range].iter_mut().zip(cols) {
            *v *= d[i] / d[j];
        }
    }
    b
}
