//! Operators derived from the moment-built ones ([`crate::operators`]): the energy-consistent
//! adjoint of a first derivative, and scale-selective dissipation.
//!
//! Both act on CSR weight matrices over a point set (or two) with a diagonal mass (quadrature)
//! `M = diag(m)`, the inner product `<f, g>_M = sum_i m_i f_i g_i` in which a semi-discrete
//! energy is measured.
//!
//! ## The energy-consistent adjoint pair
//! A first-order system `u' = D_s s`, `s' = D_u u` (an elastic or acoustic wave) conserves
//! `<u, u>_M + <s, s>_M` when `M D_u = -(M D_s)^T`, the discrete integration by parts
//! (summation by parts). Collocated moment-built derivatives do not satisfy it on a graded or
//! scattered cloud, and their pair can grow. [`negative_adjoint`] builds
//! `D_u = -M^{-1} (P D_s)^T M` from a given `D_s` (`P` keeps the rows of the unknowns that
//! evolve; rows of held values are dropped, so their columns do not appear in `D_u`): the pair
//! is then skew-adjoint in the energy inner product (no growth, no transient growth).
//! The transpose of a consistent derivative is not consistent where the spacing grades
//! unevenly; [`Consistency::ZeroRowSum`] adds the diagonal term that makes `D_u 1 = 0` in
//! every row whose `D_s` stencil reaches no held point, which restores consistency to the
//! order of the grading's jumps at the price of a diagonal, local non-skew part.
//! [`affine_offset`] gives the offset that makes a known field (the held boundary values'
//! continuation, e.g. a homogeneous solution) exact.
//!
//! Between two point sets (a staggered pair: `s` on the sources, `u` on the targets, `D_s`
//! rectangular as [`crate::operators::OperatorBuilder::targets`] builds it),
//! [`negative_adjoint_between`] gives `D_u = -M_s^{-1} (P D_s)^T M_t` with each set's own cells,
//! and the same conservation of `<u, u>_{M_t} + <s, s>_{M_s}`; its consistency correction
//! spreads each row sum over an interpolation of the targets to the sources.
//!
//! ## Scale-selective dissipation
//! [`hyperviscosity`] builds `Q = -eps M^{-1} (L^q)^T M H^(4q-1) L^q` from a moment-built
//! Laplacian `L`, `H = diag(h)`: the hyperviscosity `-eps h^(2p-1) Delta^p` of order
//! `2p = 4q` (order 4 for `q = 1`: `-eps h^3 Delta^2`). In the mass inner product
//! `<f, Q f>_M = -eps sum_i m_i h_i^(4q-1) ((L^q f)_i)^2 <= 0` for every `f` and every `L`,
//! whatever its own symmetry: the term can only remove energy. On a smooth field of
//! wavelength `lambda` its rate is `eps h^(4q-1) (2 pi / lambda)^(4q)`, which vanishes as
//! `h^(4q-1)` under refinement (faster than the error of an order-2 scheme for every `q >= 1`);
//! on the odd-even mode of a uniform spacing `Delta`, where the collocated first derivative
//! is blind, `L` is of order `-c_L / Delta^2` (`c_L = 4` for three points; about 0.8 for the
//! Gaussian MSPH Laplacian at `h = 1.5 Delta`), and the rate is
//! `eps h^(4q-1) (c_L / Delta^2)^(2q)`, i.e. `eps / h` times a constant of the stencil.
//! For a wave of speed `c`, `eps = eps_0 c` with `eps_0` a dimensionless strength.

use crate::error::{check_len, MsphError, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// Whether [`negative_adjoint`] corrects the rows of the adjoint so that it differentiates a
/// constant exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Consistency {
    /// The plain negative adjoint: exactly skew-adjoint pair, but not consistent where the
    /// spacing grades unevenly.
    None,
    /// Adds `-sum_j (D_u)_ij` to the diagonal of every row `i` whose `D_s` stencil reaches no
    /// held point, so that `D_u 1 = 0` there (module docs).
    #[default]
    ZeroRowSum,
}

fn check_positive(name: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().find(|&&m| !(m > 0.0 && m.is_finite())) {
        Some(&value) => Err(MsphError::BadParameter {
            name,
            value,
            why: "every entry must be positive and finite",
        }),
        None => Ok(()),
    }
}

/// The negative adjoint `D_u = -M^{-1} (P D_s)^T M` of the square derivative `ds` in the mass
/// inner product `M = diag(mass)` (module docs, Eq. `M D_u = -(M P D_s)^T`), with `P` the rows
/// of `ds` whose point is not `held`: row `j` of `ds` contributes `-w_ji m_j / m_i` to entry
/// `(i, j)` of `D_u` only if `held[j]` is false. With [`Consistency::ZeroRowSum`] the rows whose
/// `ds` stencil reaches no held point get the diagonal term that makes their row sum zero.
///
/// The pair (`ds` on the evolving rows, `D_u`) is then exactly skew-adjoint in `<., .>_M`
/// (with [`Consistency::None`]) or up to a diagonal term (with [`Consistency::ZeroRowSum`]).
/// The held values enter through an affine part, [`affine_offset`].
///
/// # Errors
/// A non-square `ds`, `mass` or `held` of the wrong length, or a mass that is not positive.
///
/// # Example
/// ```
/// use msph::derived::{negative_adjoint, Consistency};
/// use msph::sparse::{CsrMatrix, SparsityPattern};
/// use std::sync::Arc;
/// // Central differences on 4 points of spacing 1 (one-sided at the ends).
/// let rows = vec![vec![0, 1], vec![0, 2], vec![1, 3], vec![2, 3]];
/// let p = Arc::new(SparsityPattern::from_rows(4, rows).unwrap());
/// let ds = CsrMatrix::new(p, vec![-1.0, 1.0, -0.5, 0.5, -0.5, 0.5, -1.0, 1.0]);
/// let held = [true, false, false, true];
/// let du = negative_adjoint(&ds, &[0.5, 1.0, 1.0, 0.5], &held, Consistency::None).unwrap();
/// // M D_u = -(M P D_s)^T: entry (1, 2) is -(D_s)_21 m_2 / m_1 = 0.5.
/// assert_eq!(du.get(1, 2), 0.5);
/// assert_eq!(du.get(0, 1), 0.5 * 1.0 / 0.5);
/// ```
pub fn negative_adjoint(
    ds: &CsrMatrix,
    mass: &[f64],
    held: &[bool],
    consistency: Consistency,
) -> Result<CsrMatrix> {
    let n = ds.nrows();
    check_len("adjoint: columns of the derivative", n, ds.ncols())?;
    check_len("adjoint: masses (one per point)", n, mass.len())?;
    check_len("adjoint: held flags (one per point)", n, held.len())?;
    check_positive("adjoint: mass", mass)?;
    let mut rows = transposed_rows(ds, mass, mass, held);
    if consistency == Consistency::ZeroRowSum {
        for (i, row) in rows.iter_mut().enumerate() {
            if !ds.pattern().row(i).iter().any(|&j| held[j]) {
                let d: f64 = row.iter().map(|e| e.1).sum();
                add_to(row, i, -d);
            }
        }
    }
    Ok(from_sorted_rows(n, rows))
}

/// The negative adjoint of a rectangular derivative between two point sets: `ds` maps a field
/// on the *sources* (its columns, cells `source_mass`) to its derivative on the *targets* (its
/// rows, cells `target_mass`), as [`crate::operators::OperatorBuilder::targets`] builds it;
/// the result maps a field on the targets back to the sources,
///
/// `D_u = -M_s^{-1} (P D_s)^T M_t`, i.e. `M_s D_u = -(M_t P D_s)^T`,
///
/// `P` the targets that are not `held` (row `j` of `ds` contributes `-w_ji m_t,j / m_s,i` to
/// entry `(i, j)` only if `held[j]` is false). A staggered pair (`u` on the targets, `s` on the
/// sources, `u' = D_s s`, `s' = D_u u`) then conserves `<u, u>_{M_t} + <s, s>_{M_s}` exactly:
/// the summation-by-parts rule of the module docs between two sets. With
/// `source_mass == target_mass` and `ds` square this is [`negative_adjoint`] with
/// [`Consistency::None`].
///
/// `interpolation` (sources x targets, each non-empty row summing to one: values on the targets
/// interpolated to the sources) restores consistency as [`Consistency::ZeroRowSum`] does for a
/// square pair: each row `i` that has an interpolation row and lost no entry to a held target
/// gets `-d_i I_i`, `d_i = sum_j (D_u)_ij`, so that `D_u 1 = 0` there (the correction is the
/// row sum times the interpolated field, the rectangular form of the square case's diagonal).
/// Leave a row of `interpolation` empty where a constant is not a field of the problem (next to
/// a mirror plane where the field is odd). `None`: the plain adjoint.
///
/// # Errors
/// Masses or held flags of the wrong length, masses that are not positive, or an
/// interpolation of another shape.
///
/// # Example
/// ```
/// use msph::derived::negative_adjoint_between;
/// use msph::sparse::{CsrMatrix, SparsityPattern};
/// use std::sync::Arc;
/// // Sources s at 0, 1, 2 (cells 0.5, 1, 0.5), targets u at the midpoints 0.5, 1.5 (cells 1):
/// // the staggered difference (s_{j+1} - s_j) / 1.
/// let p = Arc::new(SparsityPattern::from_rows(3, vec![vec![0, 1], vec![1, 2]]).unwrap());
/// let ds = CsrMatrix::new(p, vec![-1.0, 1.0, -1.0, 1.0]);
/// let du = negative_adjoint_between(&ds, &[0.5, 1.0, 0.5], &[1.0, 1.0], &[false, false], None)
///     .unwrap();
/// assert_eq!((du.nrows(), du.ncols()), (3, 2));
/// // At the middle source: (u_1 - u_0) / 1, the staggered difference back.
/// assert_eq!((du.get(1, 0), du.get(1, 1)), (-1.0, 1.0));
/// ```
pub fn negative_adjoint_between(
    ds: &CsrMatrix,
    source_mass: &[f64],
    target_mass: &[f64],
    held: &[bool],
    interpolation: Option<&CsrMatrix>,
) -> Result<CsrMatrix> {
    let (nt, ns) = (ds.nrows(), ds.ncols());
    check_len(
        "adjoint: source masses (one per column)",
        ns,
        source_mass.len(),
    )?;
    check_len(
        "adjoint: target masses (one per row)",
        nt,
        target_mass.len(),
    )?;
    check_len("adjoint: held flags (one per target)", nt, held.len())?;
    check_positive("adjoint: source mass", source_mass)?;
    check_positive("adjoint: target mass", target_mass)?;
    let mut rows = transposed_rows(ds, source_mass, target_mass, held);
    if let Some(interp) = interpolation {
        check_len(
            "adjoint: interpolation rows (one per source)",
            ns,
            interp.nrows(),
        )?;
        check_len(
            "adjoint: interpolation columns (one per target)",
            nt,
            interp.ncols(),
        )?;
        // The sources that lost an entry to a held target.
        let mut touched = vec![false; ns];
        for j in (0..nt).filter(|&j| held[j]) {
            for &i in ds.pattern().row(j) {
                touched[i] = true;
            }
        }
        for (i, row) in rows.iter_mut().enumerate().filter(|(i, _)| !touched[*i]) {
            let d: f64 = row.iter().map(|e| e.1).sum();
            let (cols, w) = interp.row(i);
            for (&k, &wk) in cols.iter().zip(w) {
                add_to(row, k, -d * wk);
            }
        }
    }
    Ok(from_sorted_rows(nt, rows))
}

/// The rows of `-M_s^{-1} (P D)^T M_t` (module docs), each sorted by column: row `i` (a column
/// of `d`) holds `(j, -d_ji m_t,j / m_s,i)` for the rows `j` of `d` that are not held.
fn transposed_rows(
    d: &CsrMatrix,
    source_mass: &[f64],
    target_mass: &[f64],
    held: &[bool],
) -> Vec<Vec<(usize, f64)>> {
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); d.ncols()];
    for j in (0..d.nrows()).filter(|&j| !held[j]) {
        let (cols, w) = d.row(j);
        for (&i, &wji) in cols.iter().zip(w) {
            rows[i].push((j, -wji * target_mass[j] / source_mass[i]));
        }
    }
    for row in rows.iter_mut() {
        row.sort_by_key(|e| e.0);
    }
    rows
}

/// Adds `x` to entry `col` of the sorted row `row`, inserting it if absent.
fn add_to(row: &mut Vec<(usize, f64)>, col: usize, x: f64) {
    match row.binary_search_by_key(&col, |e| e.0) {
        Ok(k) => row[k].1 += x,
        Err(k) => row.insert(k, (col, x)),
    }
}

/// The offset `b = g' - A g` that makes the affine operator `f -> A f + b` exact on the field
/// `exact` (values `g` at the points) with derivative `derivative` (`g'`): for an operator whose
/// held values have no column (as [`negative_adjoint`]'s), the offset carries them.
///
/// # Errors
/// Lengths that do not match the matrix.
pub fn affine_offset(a: &CsrMatrix, exact: &[f64], derivative: &[f64]) -> Result<Vec<f64>> {
    check_len(
        "offset: exact field (one per column)",
        a.ncols(),
        exact.len(),
    )?;
    check_len(
        "offset: derivative (one per row)",
        a.nrows(),
        derivative.len(),
    )?;
    let ag = a.mul_vec(exact);
    Ok(derivative.iter().zip(ag).map(|(d, x)| d - x).collect())
}

/// The transpose of a CSR matrix.
pub fn transpose(a: &CsrMatrix) -> CsrMatrix {
    let (nr, nc) = (a.nrows(), a.ncols());
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nc];
    for i in 0..nr {
        let (cols, w) = a.row(i);
        for (&j, &v) in cols.iter().zip(w) {
            rows[j].push((i, v));
        }
    }
    from_sorted_rows(nr, rows)
}

/// The product `a b` of two CSR matrices (`a.ncols() == b.nrows()`).
///
/// # Errors
/// Inner dimensions that differ.
pub fn product(a: &CsrMatrix, b: &CsrMatrix) -> Result<CsrMatrix> {
    check_len("product: rows of the right factor", a.ncols(), b.nrows())?;
    let nc = b.ncols();
    let mut acc = vec![0.0; nc];
    let mut mark = vec![usize::MAX; nc];
    let mut rows = Vec::with_capacity(a.nrows());
    for i in 0..a.nrows() {
        let mut cols_i = Vec::new();
        let (ca, wa) = a.row(i);
        for (&k, &x) in ca.iter().zip(wa) {
            let (cb, wb) = b.row(k);
            for (&j, &y) in cb.iter().zip(wb) {
                if mark[j] != i {
                    mark[j] = i;
                    acc[j] = 0.0;
                    cols_i.push(j);
                }
                acc[j] += x * y;
            }
        }
        cols_i.sort_unstable();
        rows.push(cols_i.into_iter().map(|j| (j, acc[j])).collect());
    }
    Ok(from_sorted_rows(nc, rows))
}

fn from_sorted_rows(ncols: usize, rows: Vec<Vec<(usize, f64)>>) -> CsrMatrix {
    let mut row_ptr = Vec::with_capacity(rows.len() + 1);
    row_ptr.push(0);
    let mut col_idx = Vec::new();
    let mut values = Vec::new();
    for row in &rows {
        for &(j, v) in row {
            col_idx.push(j);
            values.push(v);
        }
        row_ptr.push(col_idx.len());
    }
    let pattern = SparsityPattern::new(rows.len(), ncols, row_ptr, col_idx)
        .expect("rows built sorted and unique");
    CsrMatrix::new(Arc::new(pattern), values)
}

/// The hyperviscosity `Q = -eps M^{-1} (L^q)^T M H^(2p-1) L^q` of order `2p = 4q` (module
/// docs): `order` is `2p` (4, 8, 12, ...), `lap` a square Laplacian (with the parities of the
/// field it will act on folded in), `mass` the diagonal mass, `h` the length scale per point
/// (the smoothing lengths, or the spacing), `eps` the strength (for a wave of speed `c`,
/// `eps_0 c`). `Q` approximates `-eps h^(2p-1) Delta^p` on smooth fields and satisfies
/// `<f, Q f>_M <= 0` for every `f` (the dissipation rate is
/// [`dissipation_rate`]).
///
/// With mirror planes, `mass` holds the cells of the domain (half cells for the points on a
/// plane) and `Q` is then the restriction of the extended cloud's hyperviscosity to fields of
/// the given parity. Its consistency up to the plane needs `lap` built with the full mirrored
/// cells of the points on the plane in the kernel sums (they have no ghost of their own): with
/// half cells there, `M^-1 L^T M` is not a Laplacian next to the plane and `Q` errs at `O(h)`
/// in those rows instead of `O(h^3)`.
///
/// # Errors
/// An order that is not a positive multiple of 4, a negative or non-finite `eps`, lengths that
/// do not match, or masses or lengths that are not positive.
///
/// # Example
/// ```
/// use msph::cloud::{smoothing_lengths_1d, volumes_1d, Cloud};
/// use msph::derived::{dissipation_rate, hyperviscosity};
/// use msph::kernel::GaussianPolynomial;
/// use msph::neighbours::{MirrorPlane, Parity};
/// use msph::operators::{Derivative, OperatorBuilder};
/// let x: Vec<f64> = (0..41).map(|i| i as f64 / 40.0).collect();
/// let (h, m) = (smoothing_lengths_1d(&x, 1.5).unwrap(), volumes_1d(&x, 0.0, 1.0).unwrap());
/// // The points on the planes: full mirrored cells in the kernel sums, half cells in `mass`.
/// let mut full = m.clone();
/// full[0] *= 2.0;
/// full[40] *= 2.0;
/// let cloud = Cloud::new(x.iter().map(|&v| [v]).collect(), full, h.clone()).unwrap();
/// let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
///     .mirror(MirrorPlane::new(0, 0.0))
///     .mirror(MirrorPlane::new(0, 1.0))
///     .request(Derivative::D2(0, 0))
///     .build()
///     .unwrap();
/// let lap = ops.operator(Derivative::D2(0, 0), &[Parity::Even, Parity::Even]).unwrap();
/// let q = hyperviscosity(&lap.matrix, &m, &h, 4, 1.0).unwrap();
/// // The odd-even mode loses energy much faster than a smooth one.
/// let odd_even: Vec<f64> = (0..41).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
/// let smooth: Vec<f64> = x.iter().map(|v| (std::f64::consts::PI * v).cos()).collect();
/// let r_oe = dissipation_rate(&q, &m, &odd_even).unwrap();
/// let r_s = dissipation_rate(&q, &m, &smooth).unwrap();
/// assert!(r_oe < 0.0 && r_s <= 0.0 && r_oe < 1e4 * r_s);
/// ```
pub fn hyperviscosity(
    lap: &CsrMatrix,
    mass: &[f64],
    h: &[f64],
    order: usize,
    eps: f64,
) -> Result<CsrMatrix> {
    let n = lap.nrows();
    if order == 0 || !order.is_multiple_of(4) {
        return Err(MsphError::BadParameter {
            name: "hyperviscosity order",
            value: order as f64,
            why: "must be 4, 8, 12, ... (the form -M^-1 (L^q)^T M H L^q, negative semidefinite for every L)",
        });
    }
    if !(eps >= 0.0 && eps.is_finite()) {
        return Err(MsphError::BadParameter {
            name: "hyperviscosity strength",
            value: eps,
            why: "must be finite and not negative",
        });
    }
    check_len("hyperviscosity: columns of the Laplacian", n, lap.ncols())?;
    check_len("hyperviscosity: masses (one per point)", n, mass.len())?;
    check_len("hyperviscosity: lengths (one per point)", n, h.len())?;
    check_positive("hyperviscosity: mass", mass)?;
    check_positive("hyperviscosity: length h", h)?;
    let q = order / 4;
    let mut b = lap.clone();
    for _ in 1..q {
        b = product(&b, lap)?;
    }
    // (M^{-1} B^T) diag(eps M H^(order-1)) B, negated.
    let power = (order - 1) as i32;
    let mut bt = transpose(&b);
    for i in 0..n {
        let (range, row_mass) = (bt.pattern().row_range(i), mass[i]);
        let cols: Vec<usize> = bt.pattern().row(i).to_vec();
        let vals = &mut bt.values_mut()[range];
        for (v, &k) in vals.iter_mut().zip(&cols) {
            *v *= -eps * mass[k] * h[k].powi(power) / row_mass;
        }
    }
    product(&bt, &b)
}

/// The rate `<f, Q f>_M` at which the dissipation `q` changes the energy `<f, f>_M / 2` of the
/// field `f` (not positive for [`hyperviscosity`]'s operators).
///
/// # Errors
/// Lengths that do not match.
pub fn dissipation_rate(q: &CsrMatrix, mass: &[f64], f: &[f64]) -> Result<f64> {
    check_len(
        "dissipation rate: field (one per column)",
        q.ncols(),
        f.len(),
    )?;
    check_len(
        "dissipation rate: masses (one per row)",
        q.nrows(),
        mass.len(),
    )?;
    let qf = q.mul_vec(f);
    Ok(qf
        .iter()
        .zip(f)
        .zip(mass)
        .map(|((a, b), m)| a * b * m)
        .sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csr(ncols: usize, rows: Vec<Vec<(usize, f64)>>) -> CsrMatrix {
        from_sorted_rows(ncols, rows)
    }

    /// A staggered pair on a graded line: sources (s) at `x`, targets (u) at the midpoints and
    /// at the last source (held). Summation by parts `M_s D_u = -(M_t P D_s)^T` holds entry by
    /// entry to round-off (1e-15 relative: one product and one quotient per entry); with the
    /// interpolation the corrected rows differentiate a constant to round-off, the others keep
    /// the plain adjoint; with equal masses and the identity the square call is reproduced.
    #[test]
    fn rectangular_adjoint_is_summation_by_parts() {
        let x = [0.0, 0.1, 0.25, 0.45, 0.7, 1.0];
        let mut z: Vec<f64> = x.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        z.push(1.0);
        let (ns, nt) = (x.len(), z.len());
        // Two-point staggered differences, one-sided at the held target.
        let mut rows = Vec::new();
        for j in 0..nt - 1 {
            let d = 1.0 / (x[j + 1] - x[j]);
            rows.push(vec![(j, -d), (j + 1, d)]);
        }
        rows.push(vec![(ns - 2, -2.0), (ns - 1, 2.0)]);
        let ds = csr(ns, rows);
        let ms: Vec<f64> = (0..ns).map(|i| 0.1 + 0.05 * i as f64).collect();
        let mt: Vec<f64> = (0..nt).map(|j| 0.2 - 0.01 * j as f64).collect();
        let mut held = vec![false; nt];
        held[nt - 1] = true;
        let du = negative_adjoint_between(&ds, &ms, &mt, &held, None).unwrap();
        assert_eq!((du.nrows(), du.ncols()), (ns, nt));
        for i in 0..ns {
            for j in 0..nt {
                let want = if held[j] { 0.0 } else { -ds.get(j, i) * mt[j] };
                let got = ms[i] * du.get(i, j);
                assert!(
                    (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                    "({i}, {j})"
                );
            }
        }
        // Linear interpolation of the targets to the sources 1..=3 (4 lost an entry to the
        // held target; 0 has no interpolation row).
        let interp = csr(
            nt,
            (0..ns)
                .map(|i| match i {
                    1..=3 => {
                        let w = (x[i] - z[i - 1]) / (z[i] - z[i - 1]);
                        vec![(i - 1, 1.0 - w), (i, w)]
                    }
                    _ => vec![],
                })
                .collect(),
        );
        let dc = negative_adjoint_between(&ds, &ms, &mt, &held, Some(&interp)).unwrap();
        let ones = dc.mul_vec(&vec![1.0; nt]);
        let plain = du.mul_vec(&vec![1.0; nt]);
        for i in 0..ns {
            if (1..=3).contains(&i) {
                assert!(ones[i].abs() < 1e-12 * plain[i].abs().max(1.0), "row {i}");
            } else {
                assert_eq!(ones[i], plain[i], "row {i} is left alone");
            }
        }
        // The square call: the same masses, the identity as interpolation.
        let sq = csr(
            4,
            vec![
                vec![(0, -1.0), (1, 1.0)],
                vec![(0, -0.5), (2, 0.5)],
                vec![(1, -0.5), (3, 0.5)],
                vec![(2, -1.0), (3, 1.0)],
            ],
        );
        let m = [0.5, 1.0, 1.5, 0.5];
        let h4 = [true, false, false, false];
        let eye = csr(4, (0..4).map(|i| vec![(i, 1.0)]).collect());
        let a = negative_adjoint(&sq, &m, &h4, Consistency::ZeroRowSum).unwrap();
        let b = negative_adjoint_between(&sq, &m, &m, &h4, Some(&eye)).unwrap();
        assert_eq!(a.values(), b.values());
        assert_eq!(a.pattern().row(3), b.pattern().row(3));
        assert!(negative_adjoint_between(&ds, &ms[1..], &mt, &held, None).is_err());
        assert!(negative_adjoint_between(&ds, &ms, &mt, &held[1..], None).is_err());
    }
}
