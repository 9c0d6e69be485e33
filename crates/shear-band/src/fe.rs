//! The finite element reference discretisation (Sec. 3.2, Eq. 3.23) and the error measure of
//! Eq. 3.24.
//!
//! The paper judges MSPH against a converged finite element (FE) solution on the graded meshes
//! `y_n = ((n - 1) / 200)^p`, `n = 1..201`, `p = 3, 4, 5` ([`fe_mesh`]). Here the FE solution
//! is the *same model* as the MSPH one ([`ShearBand`](crate::model::ShearBand): the same unknowns, local
//! terms, material law, initial and boundary conditions, output and measurements); only the
//! three spatial operators `s -> s_y`, `v -> v_y` and `theta -> theta_yy` differ
//! ([`fe_operators`]).
//!
//! ## The Galerkin formulation
//! Linear elements on the mesh, every field interpolated nodally by the hat functions `phi_i`,
//! the Galerkin weak forms of Eqs. 3.13-3.15 tested with `phi_i`, with the row-sum lumped mass
//! `M_i = (L_{i-1} + L_i) / 2` (`L_e` the element lengths) and nodal quadrature of the
//! nonlinear local terms (`A s`, `A s^2`, Eq. 3.16):
//!
//! - `rho M_i v_i' = -int s phi_i' dy` (the boundary term vanishes: `v` is held at both ends)
//!   `= (s_{i+1} - s_{i-1}) / 2`;
//! - `M_i s_i' = mu (int v_y phi_i dy - M_i (A s)_i)`, `int v_y phi_i = (v_{i+1} - v_{i-1}) / 2`;
//! - `M_i theta_i' = -kappa int theta_y phi_i' dy + M_i (A s^2)_i`, the insulated ends
//!   (`theta_y = 0`) natural.
//!
//! At `y = 0` the symmetry of Eq. 3.20 mirrors the first element (`v` odd, `s` and `theta`
//! even), and at `y = 1` the last (`v` odd about 1, `s` and `theta` even), exactly as the MSPH
//! ghosts do; the resulting end rows are the one-sided half-element forms. On a uniform mesh
//! these are the second-order central differences; on the graded meshes the first derivative
//! stays second-order accurate in the mesh ratio and the second derivative is first order in
//! the local grading `L_i - L_{i-1}`, which for `y = (n/200)^p` is itself `O(1/200^2)`.

use crate::ShearBandError;
use msph::operators::Operator;
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// The FE meshes of Eq. 3.23: `nodes` nodes `y_n = ((n - 1) / (nodes - 1))^p` on `[0, 1]`
/// (the paper: 201 nodes, `p = 3, 4, 5`).
///
/// # Errors
/// [`ShearBandError::BadParameter`] for fewer than 3 nodes or `p < 1`.
pub fn fe_mesh(nodes: usize, p: f64) -> Result<Vec<f64>, ShearBandError> {
    if nodes < 3 {
        return Err(ShearBandError::BadParameter {
            name: "FE nodes",
            value: nodes as f64,
            why: "at least 3 nodes",
        });
    }
    if !(p.is_finite() && p >= 1.0) {
        return Err(ShearBandError::BadParameter {
            name: "FE mesh exponent p",
            value: p,
            why: "must be finite and >= 1",
        });
    }
    let m = (nodes - 1) as f64;
    Ok((0..nodes).map(|n| (n as f64 / m).powf(p)).collect())
}

/// Builds one operator from per-row (column, weight) lists and offsets.
fn operator(n: usize, rows: Vec<Vec<(usize, f64)>>, offset: Vec<f64>) -> Operator {
    let mut row_ptr = vec![0];
    let mut col_idx = Vec::new();
    let mut values = Vec::new();
    for mut r in rows {
        r.sort_by_key(|e| e.0);
        for (c, w) in r {
            col_idx.push(c);
            values.push(w);
        }
        row_ptr.push(col_idx.len());
    }
    let pattern = SparsityPattern::new(n, n, row_ptr, col_idx)
        .expect("FE rows are sorted with distinct columns");
    Operator {
        matrix: CsrMatrix::new(Arc::new(pattern), values),
        offset,
    }
}

/// The Galerkin linear-element operators of the module docs on the sorted mesh `y` (first node
/// at 0, last at 1): `s -> s_y`, `v -> v_y` (with the offset of `v` odd about 1 at `y = 1`) and
/// `theta -> theta_yy`, the three that
/// [`ShearOperators::finite_element`](crate::model::ShearOperators::finite_element) holds.
///
/// # Errors
/// A mesh that is not sorted, strictly increasing, from 0 to 1 ([`crate::layout::validate`]).
pub fn fe_operators(y: &[f64]) -> Result<(Operator, Operator, Operator), ShearBandError> {
    crate::layout::validate(y)?;
    let n = y.len();
    let l: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
    let mut ds = Vec::with_capacity(n);
    let mut dv = Vec::with_capacity(n);
    let mut lap = Vec::with_capacity(n);
    let mut dv_offset = vec![0.0; n];
    for i in 0..n {
        if i == 0 {
            // Mirrored first element: s even (s_y = 0), v odd (v_y = v_1 / L_0),
            // theta even (theta_yy = 2 (theta_1 - theta_0) / L_0^2).
            ds.push(vec![]);
            dv.push(vec![(1, 1.0 / l[0])]);
            let c = 2.0 / (l[0] * l[0]);
            lap.push(vec![(0, -c), (1, c)]);
        } else if i == n - 1 {
            // Mirrored last element: s even, v odd about 1 (v_y = (1 - v_{n-2}) / L),
            // theta even.
            let ll = l[n - 2];
            ds.push(vec![]);
            dv.push(vec![(n - 2, -1.0 / ll)]);
            dv_offset[i] = 1.0 / ll;
            let c = 2.0 / (ll * ll);
            lap.push(vec![(n - 2, c), (n - 1, -c)]);
        } else {
            let (a, b) = (l[i - 1], l[i]);
            let d = 1.0 / (a + b);
            ds.push(vec![(i - 1, -d), (i + 1, d)]);
            dv.push(vec![(i - 1, -d), (i + 1, d)]);
            let m = 2.0 / (a + b);
            lap.push(vec![(i - 1, m / a), (i, -m / a - m / b), (i + 1, m / b)]);
        }
    }
    Ok((
        operator(n, ds, vec![0.0; n]),
        operator(n, dv, dv_offset),
        operator(n, lap, vec![0.0; n]),
    ))
}

/// Linear interpolation of the samples `(x, f)` (`x` sorted ascending) at `xq`, constant beyond
/// the ends.
pub fn interpolate_linear(x: &[f64], f: &[f64], xq: f64) -> f64 {
    let k = x.partition_point(|&xi| xi < xq);
    if k == 0 {
        return f[0];
    }
    if k >= x.len() {
        return f[x.len() - 1];
    }
    let (x0, x1) = (x[k - 1], x[k]);
    let t = (xq - x0) / (x1 - x0);
    f[k - 1] + t * (f[k] - f[k - 1])
}

/// The error measure of Eq. 3.24 at one time: `max_y |eta(y, t)|`,
/// `eta = (s(y, t) - s_ref(y, t)) / s_ref(y, t)`, over the reference points `y_ref`, with the
/// solution `s` given at its own points `y` and interpolated linearly onto `y_ref`. Points where
/// the reference stress vanishes are skipped (eta is undefined there).
pub fn eta_max(y: &[f64], s: &[f64], y_ref: &[f64], s_ref: &[f64]) -> f64 {
    y_ref
        .iter()
        .zip(s_ref)
        .filter(|&(_, &sr)| sr != 0.0)
        .map(|(&yr, &sr)| ((interpolate_linear(y, s, yr) - sr) / sr).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FE operators differentiate what the element space holds: `s_y` exact for linear
    /// fields at interior nodes, `theta_yy` exact for quadratics on a uniform mesh; the end rows
    /// honour the parities. Tolerance: round-off relative to 1/L^2.
    #[test]
    fn operators_are_exact_where_they_should_be() {
        let y = fe_mesh(21, 1.0).unwrap();
        let (ds_op, dv_op, lap_op) = fe_operators(&y).unwrap();
        let lin: Vec<f64> = y.iter().map(|&y| 2.0 + 3.0 * y).collect();
        let ds = ds_op.apply(&lin);
        for i in 1..20 {
            assert!((ds[i] - 3.0).abs() < 1e-12);
        }
        // theta = y^2 is even about 0; about 1 it is not, so check interior and y = 0.
        let q: Vec<f64> = y.iter().map(|&y| y * y).collect();
        let lap = lap_op.apply(&q);
        for i in 0..20 {
            assert!((lap[i] - 2.0).abs() < 1e-9, "{i} {}", lap[i]);
        }
        // v = y satisfies v(0) = 0 (odd) and v(1) = 1: v_y = 1 at both ends.
        let v: Vec<f64> = y.to_vec();
        let dv = dv_op.apply(&v);
        assert!(dv.iter().all(|&d| (d - 1.0).abs() < 1e-12));
    }

    #[test]
    fn graded_mesh_and_eta() {
        let y = fe_mesh(201, 5.0).unwrap();
        assert_eq!(y[0], 0.0);
        assert_eq!(y[200], 1.0);
        assert!((y[1] - 200f64.powi(-5)).abs() < 1e-25);
        let s: Vec<f64> = y.iter().map(|&y| 1.0 + y).collect();
        assert_eq!(eta_max(&y, &s, &y, &s), 0.0);
        let s2: Vec<f64> = s.iter().map(|v| v * 1.01).collect();
        assert!((eta_max(&y, &s2, &y, &s) - 0.01).abs() < 1e-12);
        assert!(fe_mesh(2, 3.0).is_err());
    }
}
