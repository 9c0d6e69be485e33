//! The matrix-free iterative audit of [`audit_fn`](super::audit_fn): restarted Arnoldi on
//! `A` for the rightmost eigenvalue, Lanczos on the symmetric part for the numerical abscissa.

use super::arnoldi::{normalise, orthogonalise, start_vector, thick_restart, Params};
use super::rightmost::{rightmost_eigenvalues, spectral_radius};
use super::{Apply, AuditOptions, AuditReport};
use crate::error::Result;
use crate::sparse::CsrMatrix;
use faer::{c64, Mat, Side};

/// Thick-restart Arnoldi on `A` for the rightmost eigenvalue: (re, im, residual
/// `||A x - lambda x||` relative to the radius estimate, radius estimate). The Ritz value of
/// largest real part lies in the field of values of `A`, which for a far-from-normal `A`
/// reaches far right of the spectrum: until its residual is small it is no eigenvalue, and the
/// residual says so (module docs of [`super`]).
fn arnoldi_rightmost(
    n: usize,
    apply: Apply<'_>,
    opts: &AuditOptions,
) -> Result<(f64, f64, f64, f64)> {
    let p = Params {
        nev: 4,
        m: opts.krylov_dim,
        tol: opts.tol,
        max_restarts: opts.max_restarts,
    };
    let out = thick_restart(n, &mut *apply, start_vector(n), p, &|z: c64| z.re)?;
    let best = &out.pairs[0];
    let (mut ar, mut ai) = (vec![0.0; n], vec![0.0; n]);
    apply(&best.re, &mut ar);
    apply(&best.im, &mut ai);
    let (l, mut s) = (best.theta, 0.0);
    for i in 0..n {
        let r = ar[i] - l.re * best.re[i] + l.im * best.im[i];
        let q = ai[i] - l.re * best.im[i] - l.im * best.re[i];
        s += r * r + q * q;
    }
    let radius = out.largest.max(f64::MIN_POSITIVE);
    Ok((l.re, l.im, s.sqrt() / radius, radius))
}

/// Restarted Lanczos (full reorthogonalisation) for the largest eigenvalue of the symmetric
/// map `sym`: (value, residual, largest |Ritz value|).
pub(crate) fn lanczos_largest(
    n: usize,
    sym: &mut dyn FnMut(&[f64], &mut [f64]),
    opts: &AuditOptions,
) -> (f64, f64, f64) {
    let m = opts.krylov_dim.clamp(2, n.max(2)).min(n);
    let mut x = start_vector(n);
    let mut best = (f64::NAN, f64::INFINITY, 0.0f64);
    for _ in 0..opts.max_restarts.max(1) {
        let mut v: Vec<Vec<f64>> = vec![x.clone()];
        let mut t = Mat::<f64>::zeros(m, m);
        let mut k_end = m;
        let mut beta_end = 0.0;
        for k in 0..m {
            let mut y = vec![0.0; n];
            sym(&v[k], &mut y);
            let c = orthogonalise(&v, &mut y);
            t[(k, k)] = c[k];
            let beta = normalise(&mut y);
            beta_end = beta;
            if k + 1 == m || beta <= 1e-14 * c[k].abs().max(1e-300) {
                k_end = k + 1;
                break;
            }
            t[(k + 1, k)] = beta;
            t[(k, k + 1)] = beta;
            v.push(y);
        }
        let tk = Mat::<f64>::from_fn(k_end, k_end, |i, j| t[(i, j)]);
        let Ok(eig) = tk.self_adjoint_eigen(Side::Lower) else {
            break;
        };
        let (s, u) = (eig.S(), eig.U());
        let top = k_end - 1;
        let radius = (0..k_end).map(|i| s[i].abs()).fold(best.2, f64::max);
        let res = beta_end.abs() * u[(k_end - 1, top)].abs() / radius.max(f64::MIN_POSITIVE);
        best = (s[top], res, radius);
        if res <= opts.tol {
            break;
        }
        x = vec![0.0; n];
        for (i, vi) in v.iter().enumerate().take(k_end) {
            let c = u[(i, top)];
            x.iter_mut().zip(vi).for_each(|(a, b)| *a += c * b);
        }
        if normalise(&mut x) == 0.0 {
            x = start_vector(n);
        }
    }
    best
}

/// The numerical abscissa in the energy norm by Lanczos on the symmetric part of `W^{1/2} A
/// W^{-1/2}`: (value, residual relative to the largest Ritz value modulus); `NaN` without the
/// transpose.
fn numerical_abscissa(
    n: usize,
    apply: Apply<'_>,
    transpose: Option<Apply<'_>>,
    w: &[f64],
    opts: &AuditOptions,
) -> (f64, f64) {
    let Some(tr) = transpose else {
        return (f64::NAN, f64::NAN);
    };
    let sq: Vec<f64> = w.iter().map(|x| x.sqrt()).collect();
    let (mut t1, mut t2, mut t3) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut sym = |x: &[f64], y: &mut [f64]| {
        // y = (B + B^T) x / 2 with B = W^{1/2} A W^{-1/2}.
        for i in 0..n {
            t1[i] = x[i] / sq[i];
        }
        apply(&t1, &mut t2);
        for i in 0..n {
            t1[i] = x[i] * sq[i];
        }
        tr(&t1, &mut t3);
        for i in 0..n {
            y[i] = 0.5 * (sq[i] * t2[i] + t3[i] / sq[i]);
        }
    };
    let (omega, res, _) = lanczos_largest(n, &mut sym, opts);
    (omega, res)
}

/// The matrix-free audit: Arnoldi on `A` for the spectral abscissa and radius (module docs of
/// [`super`]: reliable only where the rightmost eigenvalue is also far out in modulus), Lanczos
/// for the numerical abscissa.
pub(crate) fn iterative_audit(
    n: usize,
    apply: Apply<'_>,
    transpose: Option<Apply<'_>>,
    w: &[f64],
    opts: &AuditOptions,
) -> AuditReport {
    let (alpha, imag, sres, radius) =
        arnoldi_rightmost(n, &mut *apply, opts).unwrap_or((f64::NAN, f64::NAN, f64::INFINITY, 0.0));
    let (omega, nres) = numerical_abscissa(n, apply, transpose, w, opts);
    AuditReport {
        size: n,
        dense: false,
        spectral_abscissa: alpha,
        rightmost_imag: imag,
        spectral_radius: radius,
        numerical_abscissa: omega,
        spectral_residual: sres,
        numerical_residual: nres,
        abscissa_bound: sres * radius,
        converged: sres <= opts.tol && (omega.is_nan() || nres <= opts.tol),
    }
}

/// The audit of a sparse matrix: the spectral abscissa by shift-invert Arnoldi with its error
/// bound ([`rightmost_eigenvalues`]) and the radius by Arnoldi ([`spectral_radius`]), both on
/// `W^{1/2} A W^{-1/2}` (the energy coordinates), the numerical abscissa by Lanczos.
///
/// # Errors
/// Those of [`rightmost_eigenvalues`].
pub(crate) fn sparse_audit(a: &CsrMatrix, w: &[f64], opts: &AuditOptions) -> Result<AuditReport> {
    let n = a.nrows();
    // The eigenvalues of B = W^{1/2} A W^{-1/2} are A's; in the energy coordinates the operator
    // is as near normal as the energy makes it (skew-symmetric for a conserving pair), so its
    // eigenvalues are well conditioned and the field of values hugs the spectrum.
    let mut b = a.clone();
    if w.iter().any(|&x| x != 1.0) {
        for i in 0..n {
            let range = a.pattern().row_range(i);
            let cols = a.pattern().row(i);
            for (v, &j) in b.values_mut()[range].iter_mut().zip(cols) {
                *v *= (w[i] / w[j]).sqrt();
            }
        }
    }
    let ro = &opts.rightmost;
    let right = rightmost_eigenvalues(&b, ro)?;
    let radius = spectral_radius(&b, ro)?;
    let at = crate::derived::transpose(a);
    let (omega, nres) = numerical_abscissa(
        n,
        &mut |x: &[f64], y: &mut [f64]| a.mul_vec_into(x, y),
        Some(&mut |x: &[f64], y: &mut [f64]| at.mul_vec_into(x, y)),
        w,
        opts,
    );
    let rho = radius.spectral_radius.max(f64::MIN_POSITIVE);
    Ok(AuditReport {
        size: n,
        dense: false,
        spectral_abscissa: right.spectral_abscissa,
        rightmost_imag: right.rightmost_imag,
        spectral_radius: radius.spectral_radius,
        numerical_abscissa: omega,
        spectral_residual: right.abscissa_bound / rho,
        numerical_residual: nres,
        abscissa_bound: right.abscissa_bound,
        converged: right.certified() && radius.converged && nres <= opts.tol,
    })
}
