//! The stability audit of a linear or linearised semi-discrete operator `u' = A u`.
//!
//! Two numbers tell whether and how fast a semi-discretisation can grow:
//! - the **spectral abscissa** `alpha(A) = max Re lambda(A)`: a mode with `Re lambda > 0` grows
//!   like `e^(Re lambda t)` for ever;
//! - the **numerical abscissa** in an energy norm `||u||_W^2 = sum_i w_i u_i^2` (diagonal
//!   weights: masses, volumes, the energy's coefficients), the instantaneous growth rate
//!   `omega_W(A) = max_u (d/dt ||u||_W) / ||u||_W = lambda_max((B + B^T) / 2)`,
//!   `B = W^{1/2} A W^{-1/2}` (the logarithmic norm). `alpha <= omega_W`, and
//!   `||e^(A t)||_W <= e^(omega_W t)`: `omega_W <= 0` proves that the energy never grows, while
//!   `alpha <= 0 < omega_W` allows transient growth of a far-from-normal operator.
//!
//! The operator is given as a CSR matrix ([`audit`], with [`assemble_blocks`] for systems of
//! several fields) or as a closure `x -> A x` ([`audit_fn`], with the transpose if the numerical
//! abscissa is wanted from the iterative path). Small systems are solved densely (faer's
//! eigenvalue decompositions, `O(n^3)`: about a second for `n = 1000`); large ones iteratively:
//! the numerical abscissa by Lanczos on the symmetric part (extremal eigenvalue of a symmetric
//! operator: reliable), the spectral abscissa by restarted Arnoldi on `A`, which finds the
//! rightmost eigenvalue when it is exterior to the spectrum but can converge slowly or stall
//! when it lies inside a long spectrum on the imaginary axis (a wave operator). Each iterative
//! number carries its residual and whether it met the tolerance ([`AuditReport`]); where only
//! the numerical abscissa converged, `omega_W <= 0` still proves stability.

use crate::error::{check_len, MsphError, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use faer::{Mat, Side};
use std::sync::Arc;

/// How [`audit`] computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum AuditMode {
    /// Dense up to [`AuditOptions::dense_limit`] unknowns, iterative above.
    #[default]
    Auto,
    /// Dense eigenvalue decompositions.
    Dense,
    /// Arnoldi and Lanczos.
    Iterative,
}

/// Options of the audit.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct AuditOptions {
    /// The energy weights `w_i > 0` (`None`: all one).
    pub weights: Option<Vec<f64>>,
    /// Dense, iterative, or chosen by size (default).
    pub mode: AuditMode,
    /// The largest system [`AuditMode::Auto`] solves densely (default 1500).
    pub dense_limit: usize,
    /// The Krylov subspace dimension of the iterative path (default 80).
    pub krylov_dim: usize,
    /// The restarts of the iterative path (default 60).
    pub max_restarts: usize,
    /// The iterative path's tolerance: eigen-residual relative to the spectral radius estimate
    /// (default 1e-8).
    pub tol: f64,
}

impl Default for AuditOptions {
    fn default() -> Self {
        Self {
            weights: None,
            mode: AuditMode::Auto,
            dense_limit: 1500,
            krylov_dim: 80,
            max_restarts: 60,
            tol: 1e-8,
        }
    }
}

impl AuditOptions {
    /// The default options with the energy weights `w`.
    pub fn with_weights(w: Vec<f64>) -> Self {
        Self {
            weights: Some(w),
            ..Self::default()
        }
    }
    /// The same options with the mode `mode`.
    pub fn mode(mut self, mode: AuditMode) -> Self {
        self.mode = mode;
        self
    }
}

/// What the audit found.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct AuditReport {
    /// The number of unknowns.
    pub size: usize,
    /// Whether the dense path computed the numbers (exact up to round-off).
    pub dense: bool,
    /// The spectral abscissa `max Re lambda` (`NaN` where the iterative path cannot compute it,
    /// e.g. a closure without transpose does not stop it, but a failed Arnoldi does).
    pub spectral_abscissa: f64,
    /// The imaginary part of the rightmost eigenvalue.
    pub rightmost_imag: f64,
    /// The spectral radius (dense), or the largest Ritz value modulus seen (iterative: a lower
    /// bound).
    pub spectral_radius: f64,
    /// The numerical abscissa in the energy norm (`NaN` if it was not computed: a closure
    /// without its transpose on the iterative path).
    pub numerical_abscissa: f64,
    /// The iterative spectral abscissa's eigen-residual relative to the radius (0 when dense).
    pub spectral_residual: f64,
    /// The iterative numerical abscissa's eigen-residual relative to the symmetric part's
    /// largest Ritz value modulus (0 when dense).
    pub numerical_residual: f64,
    /// Whether every computed number met the tolerance.
    pub converged: bool,
}

impl AuditReport {
    /// Whether a mode grows: a spectral abscissa above `rel_tol` times the spectral radius.
    /// The round-off of a dense solve of a non-normal matrix is about `eps ||A|| kappa_V`, so
    /// `rel_tol` of `1e-8` leaves room for an eigenvector condition of about `1e7`.
    pub fn has_growing_mode(&self, rel_tol: f64) -> bool {
        self.spectral_abscissa > rel_tol * self.spectral_radius
    }
    /// Whether the energy cannot grow: a numerical abscissa of at most `rel_tol` times the
    /// spectral radius.
    pub fn energy_stable(&self, rel_tol: f64) -> bool {
        self.numerical_abscissa <= rel_tol * self.spectral_radius
    }
    /// The amplification `e^(alpha t)` of the worst mode over the time `t`.
    pub fn growth_over(&self, t: f64) -> f64 {
        (self.spectral_abscissa.max(0.0) * t).exp()
    }
}

/// One block of a block operator for [`assemble_blocks`]: `scale * matrix` placed at block row
/// `row`, block column `col`.
#[derive(Clone, Copy, Debug)]
pub struct Block<'a> {
    /// The block row (field of the equation).
    pub row: usize,
    /// The block column (field it acts on).
    pub col: usize,
    /// The factor.
    pub scale: f64,
    /// The block.
    pub matrix: &'a CsrMatrix,
}

/// The CSR matrix of a block operator: fields of sizes `sizes`, unknowns ordered field by
/// field, blocks summed where they overlap.
///
/// # Errors
/// A block index beyond `sizes.len()` or a block whose shape is not its fields' sizes.
pub fn assemble_blocks(sizes: &[usize], blocks: &[Block<'_>]) -> Result<CsrMatrix> {
    let start: Vec<usize> = std::iter::once(0)
        .chain(sizes.iter().scan(0, |s, &n| {
            *s += n;
            Some(*s)
        }))
        .collect();
    let total = start[sizes.len()];
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); total];
    for b in blocks {
        if b.row >= sizes.len() || b.col >= sizes.len() {
            return Err(MsphError::BadParameter {
                name: "block index",
                value: b.row.max(b.col) as f64,
                why: "must be below the number of fields",
            });
        }
        check_len("block rows", sizes[b.row], b.matrix.nrows())?;
        check_len("block columns", sizes[b.col], b.matrix.ncols())?;
        for i in 0..b.matrix.nrows() {
            let (c, w) = b.matrix.row(i);
            let r = &mut rows[start[b.row] + i];
            r.extend(
                c.iter()
                    .zip(w)
                    .map(|(&j, &v)| (start[b.col] + j, b.scale * v)),
            );
        }
    }
    let mut row_ptr = vec![0];
    let (mut col_idx, mut values) = (Vec::new(), Vec::new());
    for mut r in rows {
        r.sort_by_key(|e| e.0);
        for (j, v) in r {
            if col_idx.len() > *row_ptr.last().expect("non-empty") && col_idx.last() == Some(&j) {
                *values.last_mut().expect("pushed") += v;
            } else {
                col_idx.push(j);
                values.push(v);
            }
        }
        row_ptr.push(col_idx.len());
    }
    let pattern =
        SparsityPattern::new(total, total, row_ptr, col_idx).expect("rows sorted and unique");
    Ok(CsrMatrix::new(Arc::new(pattern), values))
}

fn weights(opts: &AuditOptions, n: usize) -> Result<Vec<f64>> {
    match &opts.weights {
        None => Ok(vec![1.0; n]),
        Some(w) => {
            check_len("audit: energy weights (one per unknown)", n, w.len())?;
            match w.iter().find(|&&x| !(x > 0.0 && x.is_finite())) {
                Some(&value) => Err(MsphError::BadParameter {
                    name: "audit: energy weight",
                    value,
                    why: "every weight must be positive and finite",
                }),
                None => Ok(w.clone()),
            }
        }
    }
}

/// The audit of `u' = a u` (module docs).
///
/// # Errors
/// A non-square matrix, bad weights, or a dense eigenvalue solve that did not converge.
///
/// # Example
/// ```
/// use msph::audit::{audit, AuditOptions};
/// use msph::sparse::{CsrMatrix, SparsityPattern};
/// use std::sync::Arc;
/// // u' = [[0, 1], [-4, 0]] u: eigenvalues +-2i, energy u0^2 + u1^2 / 4 conserved.
/// let p = Arc::new(SparsityPattern::from_rows(2, vec![vec![1], vec![0]]).unwrap());
/// let a = CsrMatrix::new(p, vec![1.0, -4.0]);
/// let plain = audit(&a, &AuditOptions::default()).unwrap();
/// assert!(plain.spectral_abscissa.abs() < 1e-12 && plain.numerical_abscissa > 1.0);
/// let energy = audit(&a, &AuditOptions::with_weights(vec![1.0, 0.25])).unwrap();
/// assert!(energy.numerical_abscissa.abs() < 1e-12);
/// ```
pub fn audit(a: &CsrMatrix, opts: &AuditOptions) -> Result<AuditReport> {
    let n = a.nrows();
    check_len("audit: columns of the operator", n, a.ncols())?;
    let at = crate::derived::transpose(a);
    audit_fn(
        n,
        &mut |x: &[f64], y: &mut [f64]| a.mul_vec_into(x, y),
        Some(&mut |x: &[f64], y: &mut [f64]| at.mul_vec_into(x, y)),
        opts,
    )
}

/// A map `x -> y` on vectors of one length, for [`audit_fn`].
pub type Apply<'a> = &'a mut dyn FnMut(&[f64], &mut [f64]);

/// The audit of `u' = A u` with `A` given by `apply` (`y = A x`) and, optionally, `transpose`
/// (`y = A^T x`; the iterative numerical abscissa needs it, the dense path does not).
///
/// # Errors
/// Bad weights or a dense eigenvalue solve that did not converge.
pub fn audit_fn(
    n: usize,
    apply: Apply<'_>,
    transpose: Option<Apply<'_>>,
    opts: &AuditOptions,
) -> Result<AuditReport> {
    let w = weights(opts, n)?;
    let dense = match opts.mode {
        AuditMode::Dense => true,
        AuditMode::Iterative => false,
        AuditMode::Auto => n <= opts.dense_limit,
    };
    if dense {
        dense_audit(n, apply, &w)
    } else {
        Ok(iterative_audit(n, apply, transpose, &w, opts))
    }
}

fn evd_failed() -> MsphError {
    MsphError::BadParameter {
        name: "audit: dense eigenvalue solve",
        value: f64::NAN,
        why: "did not converge (non-finite entries in the operator?)",
    }
}

fn dense_audit(n: usize, apply: Apply<'_>, w: &[f64]) -> Result<AuditReport> {
    let mut a = Mat::<f64>::zeros(n, n);
    let (mut e, mut col) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        e[j] = 1.0;
        apply(&e, &mut col);
        e[j] = 0.0;
        for i in 0..n {
            a[(i, j)] = col[i];
        }
    }
    let ev = a.eigenvalues().map_err(|_| evd_failed())?;
    let (mut alpha, mut imag, mut radius) = (f64::NEG_INFINITY, 0.0, 0.0f64);
    for z in &ev {
        if z.re > alpha {
            (alpha, imag) = (z.re, z.im);
        }
        radius = radius.max(z.re.hypot(z.im));
    }
    let sq: Vec<f64> = w.iter().map(|x| x.sqrt()).collect();
    let mut h = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            let bij = sq[i] * a[(i, j)] / sq[j];
            let bji = sq[j] * a[(j, i)] / sq[i];
            h[(i, j)] = 0.5 * (bij + bji);
        }
    }
    let sym = h
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| evd_failed())?;
    Ok(AuditReport {
        size: n,
        dense: true,
        spectral_abscissa: alpha,
        rightmost_imag: imag,
        spectral_radius: radius,
        numerical_abscissa: sym.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        spectral_residual: 0.0,
        numerical_residual: 0.0,
        converged: true,
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn normalise(x: &mut [f64]) -> f64 {
    let nrm = dot(x, x).sqrt();
    if nrm > 0.0 {
        x.iter_mut().for_each(|v| *v /= nrm);
    }
    nrm
}

/// Orthogonalises `x` against the columns `basis` twice (classical Gram-Schmidt with
/// reorthogonalisation), returning the coefficients of the first pass plus the second.
fn orthogonalise(basis: &[Vec<f64>], x: &mut [f64]) -> Vec<f64> {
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
fn start_vector(n: usize) -> Vec<f64> {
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

/// Restarted Arnoldi for the rightmost eigenvalue: (re, im, residual relative to the radius
/// estimate, radius estimate).
fn arnoldi_rightmost(
    n: usize,
    apply: Apply<'_>,
    opts: &AuditOptions,
) -> Result<(f64, f64, f64, f64)> {
    let m = opts.krylov_dim.clamp(2, n.max(2)).min(n);
    let mut x = start_vector(n);
    let mut best = (f64::NAN, f64::NAN, f64::INFINITY, 0.0f64);
    for _ in 0..opts.max_restarts.max(1) {
        let mut v: Vec<Vec<f64>> = vec![x.clone()];
        let mut hm = Mat::<f64>::zeros(m + 1, m);
        let mut k_end = m;
        for k in 0..m {
            let mut y = vec![0.0; n];
            apply(&v[k], &mut y);
            let c = orthogonalise(&v, &mut y);
            for (i, ci) in c.iter().enumerate() {
                hm[(i, k)] = *ci;
            }
            let beta = normalise(&mut y);
            hm[(k + 1, k)] = beta;
            if beta <= 1e-14 * c.iter().map(|v| v.abs()).fold(0.0, f64::max) {
                k_end = k + 1;
                break;
            }
            v.push(y);
        }
        let hk = Mat::<f64>::from_fn(k_end, k_end, |i, j| hm[(i, j)]);
        let eig = hk.eigen().map_err(|_| evd_failed())?;
        let (s, u) = (eig.S(), eig.U());
        let mut pick = 0;
        let mut radius = 0.0f64;
        for i in 0..k_end {
            let z = s[i];
            radius = radius.max(z.re.hypot(z.im));
            if z.re > s[pick].re {
                pick = i;
            }
        }
        let theta = s[pick];
        let beta = if k_end < hm.nrows() {
            hm[(k_end, k_end - 1)]
        } else {
            0.0
        };
        let last = u[(k_end - 1, pick)];
        let ynorm: f64 = (0..k_end)
            .map(|i| u[(i, pick)].re.powi(2) + u[(i, pick)].im.powi(2))
            .sum::<f64>()
            .sqrt();
        let res = beta.abs() * last.re.hypot(last.im) / ynorm.max(f64::MIN_POSITIVE);
        let radius = radius.max(best.3);
        best = (
            theta.re,
            theta.im,
            res / radius.max(f64::MIN_POSITIVE),
            radius,
        );
        if best.2 <= opts.tol {
            break;
        }
        // Restart from the real and imaginary parts of the Ritz vector.
        x = vec![0.0; n];
        for (i, vi) in v.iter().enumerate().take(k_end) {
            let c = u[(i, pick)].re + u[(i, pick)].im;
            x.iter_mut().zip(vi).for_each(|(a, b)| *a += c * b);
        }
        if normalise(&mut x) == 0.0 {
            x = start_vector(n);
        }
    }
    Ok(best)
}

/// Restarted Lanczos (full reorthogonalisation) for the largest eigenvalue of the symmetric
/// map `sym`: (value, residual, largest |Ritz value|).
fn lanczos_largest(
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

fn iterative_audit(
    n: usize,
    apply: Apply<'_>,
    transpose: Option<Apply<'_>>,
    w: &[f64],
    opts: &AuditOptions,
) -> AuditReport {
    let (alpha, imag, sres, radius) =
        arnoldi_rightmost(n, &mut *apply, opts).unwrap_or((f64::NAN, f64::NAN, f64::INFINITY, 0.0));
    let (omega, nres, sym_radius) = match transpose {
        Some(tr) => {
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
            lanczos_largest(n, &mut sym, opts)
        }
        None => (f64::NAN, f64::NAN, 0.0),
    };
    // Residuals are relative to each problem's own radius estimate.
    let _ = sym_radius;
    AuditReport {
        size: n,
        dense: false,
        spectral_abscissa: alpha,
        rightmost_imag: imag,
        spectral_radius: radius,
        numerical_abscissa: omega,
        spectral_residual: sres,
        numerical_residual: nres,
        converged: sres <= opts.tol && (omega.is_nan() || nres <= opts.tol),
    }
}

/// The eigenvalues `(re, im)` of `a` by a dense solve (`O(n^3)`), for a look at where they lie
/// (e.g. against an integrator's stability region, [`largest_bdf_order`]).
///
/// # Errors
/// A non-square matrix or an eigenvalue solve that did not converge.
pub fn eigenvalues(a: &CsrMatrix) -> Result<Vec<(f64, f64)>> {
    let n = a.nrows();
    check_len("eigenvalues: columns of the operator", n, a.ncols())?;
    let mut m = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        let (c, w) = a.row(i);
        for (&j, &v) in c.iter().zip(w) {
            m[(i, j)] += v;
        }
    }
    let ev = m.eigenvalues().map_err(|_| evd_failed())?;
    Ok(ev.iter().map(|z| (z.re, z.im)).collect())
}

/// The angles `alpha_k` (degrees) of A(alpha)-stability of the BDF methods of orders 1 to 6:
/// BDF-k is stable for every step on the eigenvalues in the sector `|arg(-lambda)| <= alpha_k`
/// (Hairer and Wanner, Solving ODEs II, Table V.2.3): 90, 90, 86.03, 73.35, 51.84, 17.84.
pub const BDF_STABILITY_ANGLE_DEG: [f64; 6] = [90.0, 90.0, 86.03, 73.35, 51.84, 17.84];

/// The angle `|arg(-lambda)|` in degrees (0 on the negative real axis, 90 on the imaginary
/// axis, above 90 for a growing eigenvalue).
pub fn angle_deg(re: f64, im: f64) -> f64 {
    im.abs().atan2(-re).to_degrees()
}

/// The largest BDF order (0 to 6) whose A(alpha) sector ([`BDF_STABILITY_ANGLE_DEG`]) holds
/// every eigenvalue of modulus at least `min_modulus` (smaller ones are resolved by the
/// accuracy of a step of about `1 / min_modulus`, where each BDF method's region contains a
/// neighbourhood of the origin's left half). A real part up to `1e-8` of the spectral radius
/// counts as zero (the round-off of a dense solve, [`AuditReport::has_growing_mode`]); a larger
/// positive one gives 0. Eigenvalues on the imaginary axis (an undamped wave) allow order 2
/// only.
pub fn largest_bdf_order(eigs: &[(f64, f64)], min_modulus: f64) -> usize {
    let radius = eigs.iter().map(|(r, i)| r.hypot(*i)).fold(0.0, f64::max);
    let worst = eigs
        .iter()
        .filter(|(re, im)| re.hypot(*im) >= min_modulus)
        .map(|&(re, im)| {
            if re > 1e-8 * radius {
                f64::INFINITY
            } else {
                angle_deg(re.min(0.0), im)
            }
        })
        .fold(0.0, f64::max);
    BDF_STABILITY_ANGLE_DEG
        .iter()
        .take_while(|&&a| worst <= a)
        .count()
}
