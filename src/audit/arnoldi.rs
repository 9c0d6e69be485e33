//! Thick-restart Arnoldi for a few eigenvalues of a real linear map `T` (Wu and Simon's thick
//! restart, in the Krylov-Schur form of Stewart, 2001).
//!
//! After `m` steps, `T V_m = V_m H_m + beta v_{m+1} e_m^T` with `V_m` orthonormal. The
//! eigenpairs `(theta, y)` of the `m x m` matrix `H_m` give Ritz pairs `(theta, V_m y)` whose
//! residual is `||T V_m y - theta V_m y|| = beta |e_m^T y|` (for `||y|| = 1`). A restart keeps
//! the `k` wanted Ritz vectors: with `Y` an orthonormal real basis of their span (real and
//! imaginary parts of the complex ones), `H_m Y = Y S` (the span is invariant under `H_m`), so
//! `T (V_m Y) = (V_m Y) S + v_{m+1} (beta e_m^T Y)`: a Krylov decomposition of size `k`, which
//! Arnoldi extends from `v_{m+1}` to size `m` again. The projected matrix is then no longer
//! Hessenberg (its row `k` is full in the first `k` columns), which changes nothing above.

use crate::error::{MsphError, Result};
use faer::{c64, Mat};

/// The dot product.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Scales `x` to unit norm (left alone if zero); returns the norm it had.
pub(crate) fn normalise(x: &mut [f64]) -> f64 {
    let nrm = dot(x, x).sqrt();
    if nrm > 0.0 {
        x.iter_mut().for_each(|v| *v /= nrm);
    }
    nrm
}

/// Orthogonalises `x` against the columns `basis` twice (classical Gram-Schmidt with
/// reorthogonalisation), returning the coefficients of the first pass plus the second.
pub(crate) fn orthogonalise(basis: &[Vec<f64>], x: &mut [f64]) -> Vec<f64> {
    let mut c = vec![0.0; basis.len()];
    for _ in 0..2 {
        for (k, b) in basis.iter().enumerate() {
            let d = dot(b, x);
            c[k] += d;
            x.iter_mut().zip(b).for_each(|(v, bv)| *v -= d * bv);
        }
    }
    c
}

/// A deterministic start vector with every component nonzero.
pub(crate) fn start_vector(n: usize) -> Vec<f64> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut x: Vec<f64> = (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    normalise(&mut x);
    x
}

/// The iteration's parameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Params {
    /// The wanted eigenvalues (a complex pair counts two).
    pub nev: usize,
    /// The largest basis.
    pub m: usize,
    /// The Ritz residual tolerance, relative to the largest Ritz value modulus.
    pub tol: f64,
    /// The restarts.
    pub max_restarts: usize,
}

/// A Ritz pair: `T (re + i im) ~ theta (re + i im)`, `||re + i im|| = 1`. Of a complex
/// conjugate pair only the member with `theta.im > 0` is kept.
#[derive(Clone, Debug)]
pub(crate) struct Ritz {
    pub theta: c64,
    pub re: Vec<f64>,
    pub im: Vec<f64>,
}

/// What the iteration found: the wanted Ritz pairs, best score first.
#[derive(Clone, Debug)]
pub(crate) struct Outcome {
    pub pairs: Vec<Ritz>,
    /// Whether every wanted pair met the tolerance (or the space became invariant).
    pub converged: bool,
    /// The applications of `T`.
    pub applications: usize,
    /// The restarts done.
    pub restarts: usize,
    /// The largest Ritz value modulus of the last projection (a lower bound of the spectral
    /// radius of `T`, and the scale of the tolerance).
    pub largest: f64,
}

fn evd_failed() -> MsphError {
    MsphError::BadParameter {
        name: "audit: projected eigenvalue solve",
        value: f64::NAN,
        why: "did not converge (non-finite entries in the operator?)",
    }
}

/// The eigenpairs of the projected matrix, best `score` first (conjugate pairs adjacent, the
/// one with positive imaginary part first), as (value, unit eigenvector).
fn ranked(hk: &Mat<f64>, score: &dyn Fn(c64) -> f64) -> Result<Vec<(c64, Vec<c64>)>> {
    let k = hk.nrows();
    let eig = hk.eigen().map_err(|_| evd_failed())?;
    let (s, u) = (eig.S(), eig.U());
    let mut out: Vec<(c64, Vec<c64>)> = (0..k)
        .map(|i| {
            let mut y: Vec<c64> = (0..k).map(|r| u[(r, i)]).collect();
            let nrm = y.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            y.iter_mut().for_each(|z| *z /= nrm.max(f64::MIN_POSITIVE));
            (s[i], y)
        })
        .collect();
    if out
        .iter()
        .any(|(t, _)| !(t.re.is_finite() && t.im.is_finite()))
    {
        return Err(evd_failed());
    }
    out.sort_by(|a, b| {
        (score(b.0), b.0.im)
            .partial_cmp(&(score(a.0), a.0.im))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(out)
}

/// An orthonormal real basis (as `m x k` columns) of the span of the first `keep` ranked
/// eigenvectors, taking a conjugate pair whole (its real and imaginary parts).
fn restart_basis(ranked: &[(c64, Vec<c64>)], keep: usize, m: usize) -> Vec<Vec<f64>> {
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (theta, y) in ranked {
        if cols.len() >= keep {
            break;
        }
        if theta.im < 0.0 {
            continue; // its conjugate's real and imaginary parts span it
        }
        let mut re: Vec<f64> = y.iter().map(|z| z.re).collect();
        let mut im: Vec<f64> = y.iter().map(|z| z.im).collect();
        for x in [&mut re, &mut im] {
            orthogonalise(&cols, x);
            if normalise(x) > 1e-10 && cols.len() < m {
                cols.push(x.clone());
            }
            if theta.im == 0.0 {
                break;
            }
        }
    }
    cols
}

/// Thick-restart Arnoldi on `op` (`y = T x`) from `start`, for the `p.nev` eigenvalues of
/// largest `score`.
///
/// # Errors
/// A projected eigenvalue solve that failed (non-finite values from `op`).
pub(crate) fn thick_restart(
    n: usize,
    op: &mut dyn FnMut(&[f64], &mut [f64]),
    start: Vec<f64>,
    p: Params,
    score: &dyn Fn(c64) -> f64,
) -> Result<Outcome> {
    let m = p.m.clamp(2, n.max(2)).min(n.max(1));
    let nev = p.nev.clamp(1, m);
    let mut v: Vec<Vec<f64>> = vec![start];
    normalise(&mut v[0]);
    let mut h = Mat::<f64>::zeros(m + 1, m);
    let (mut k, mut applications, mut restarts) = (0, 0, 0);
    loop {
        let mut size = m;
        let mut invariant = false;
        for j in k..m {
            let mut w = vec![0.0; n];
            op(&v[j], &mut w);
            applications += 1;
            let c = orthogonalise(&v[..=j], &mut w);
            let cmax = c.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for (i, ci) in c.iter().enumerate() {
                h[(i, j)] = *ci;
            }
            let beta = normalise(&mut w);
            h[(j + 1, j)] = beta;
            v.push(w);
            if beta <= 1e-13 * cmax || j + 1 == n {
                (size, invariant) = (j + 1, true);
                break;
            }
        }
        let hk = Mat::<f64>::from_fn(size, size, |i, j| h[(i, j)]);
        let beta = if invariant { 0.0 } else { h[(size, size - 1)] };
        let ranked = ranked(&hk, score)?;
        let scale = ranked.iter().map(|(t, _)| t.norm()).fold(0.0, f64::max);
        let estimate = |y: &[c64]| beta.abs() * y[size - 1].norm();
        let wanted = nev.min(size);
        let converged = ranked[..wanted]
            .iter()
            .all(|(_, y)| estimate(y) <= p.tol * scale);
        if converged || invariant || restarts >= p.max_restarts {
            let pairs = ranked[..wanted]
                .iter()
                .filter(|(t, _)| t.im >= 0.0)
                .map(|(theta, y)| {
                    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
                    for (vi, z) in v.iter().zip(y) {
                        for ((r, i), b) in re.iter_mut().zip(im.iter_mut()).zip(vi) {
                            *r += z.re * b;
                            *i += z.im * b;
                        }
                    }
                    Ritz {
                        theta: *theta,
                        re,
                        im,
                    }
                })
                .collect();
            return Ok(Outcome {
                pairs,
                converged: converged || invariant,
                applications,
                restarts,
                largest: scale,
            });
        }
        // Keep the wanted pairs and half of the rest (at least one slot left to expand).
        let keep = (nev + (size - nev) / 2).min(size - 1);
        let y = restart_basis(&ranked, keep, size - 1);
        k = y.len();
        let mut w: Vec<Vec<f64>> = vec![vec![0.0; n]; k];
        for (wc, yc) in w.iter_mut().zip(&y) {
            for (vi, &c) in v.iter().zip(yc) {
                wc.iter_mut().zip(vi).for_each(|(a, b)| *a += c * b);
            }
        }
        // The new projected matrix: Y^T H Y, and the row beta e_m^T Y.
        let hy: Vec<Vec<f64>> = y
            .iter()
            .map(|yb| {
                (0..size)
                    .map(|i| (0..size).map(|j| hk[(i, j)] * yb[j]).sum())
                    .collect()
            })
            .collect();
        let mut hn = Mat::<f64>::zeros(m + 1, m);
        for (a, ya) in y.iter().enumerate() {
            for (b, hyb) in hy.iter().enumerate() {
                hn[(a, b)] = dot(ya, hyb);
            }
            hn[(k, a)] = beta * ya[size - 1];
        }
        h = hn;
        w.push(v.swap_remove(size));
        v = w;
        restarts += 1;
    }
}
