//! The pattern of [`ShearBand`](super::ShearBand)'s Jacobian (module docs of [`super`],
//! "Jacobian") and the positions in it of the operators' entries and of the particle-local
//! couplings of [`LOCAL`], built once by [`ShearBand::from_parts`](super::ShearBand::from_parts).

use super::{Fields, ShearOperators, LOCAL, S, THETA, V};
use msph::sparse::{CsrMatrix, SparsityPattern};

/// The indices into [`LOCAL`] of the couplings between two fields that are both unknowns.
pub(super) fn local_couplings(fields: Fields) -> Vec<usize> {
    (0..LOCAL.len())
        .filter(|&k| fields.has(LOCAL[k].0) && fields.has(LOCAL[k].1))
        .collect()
}

/// The Jacobian's pattern on the `n` particles in the interleaved layout of `fields` (module
/// docs, "Jacobian"): per particle the `local` couplings, then `D_s` in the (v, s) block,
/// `D_v` in (s, v), the Laplacian in (theta, theta) and the dissipation in (v, v) and (s, s),
/// each row sorted and without repeats.
pub(super) fn jacobian_pattern(
    ops: &ShearOperators,
    fields: Fields,
    local: &[usize],
    n: usize,
) -> SparsityPattern {
    let nc = fields.per_particle();
    let at = |i: usize, c: usize| fields.at(i, c);
    let mut rows: Vec<Vec<usize>> = vec![Vec::new(); nc * n];
    for i in 0..n {
        for &k in local {
            let (r, c) = LOCAL[k];
            rows[at(i, r)].push(at(i, c));
        }
        for &j in ops.ds.matrix.pattern().row(i) {
            rows[at(i, V)].push(at(j, S));
        }
        for &j in ops.dv.matrix.pattern().row(i) {
            rows[at(i, S)].push(at(j, V));
        }
        if let Some(lap) = &ops.lap {
            for &j in lap.matrix.pattern().row(i) {
                rows[at(i, THETA)].push(at(j, THETA));
            }
        }
        if let Some(d) = &ops.dissipation {
            rows[at(i, V)].extend(d.v.pattern().row(i).iter().map(|&j| at(j, V)));
            rows[at(i, S)].extend(d.s.pattern().row(i).iter().map(|&j| at(j, S)));
        }
    }
    for r in rows.iter_mut() {
        r.sort_unstable();
        r.dedup();
    }
    SparsityPattern::from_rows(nc * n, rows)
        .expect("column indices are below the unknowns by construction")
}

/// The positions in `pattern` of the entries of the particle operator `op` placed in the
/// block (field `rc`, field `cc`), in the order of `op`'s entries (row by row).
pub(super) fn operator_positions(
    pattern: &SparsityPattern,
    fields: Fields,
    op: &CsrMatrix,
    rc: usize,
    cc: usize,
) -> Vec<usize> {
    let p = op.pattern();
    (0..op.nrows())
        .flat_map(|i| p.row(i).iter().map(move |&j| (i, j)))
        .map(|(i, j)| {
            pattern
                .find(fields.at(i, rc), fields.at(j, cc))
                .expect("entry in the pattern")
        })
        .collect()
}

/// The positions in `pattern` of the `local` couplings, particle by particle, in the order of
/// `local`.
pub(super) fn local_positions(
    pattern: &SparsityPattern,
    fields: Fields,
    local: &[usize],
    n: usize,
) -> Vec<usize> {
    (0..n)
        .flat_map(|i| local.iter().map(move |&k| (i, LOCAL[k])))
        .map(|(i, (r, c))| {
            pattern
                .find(fields.at(i, r), fields.at(i, c))
                .expect("entry in the pattern")
        })
        .collect()
}
