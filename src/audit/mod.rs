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
//! eigenvalue decompositions, `O(n^3)`: about a second for `n = 1000`, two minutes for 4000).
//! Large sparse ones ([`audit`] above [`AuditOptions::dense_limit`]) go by the sparse LU:
//! the spectral abscissa by shift-invert Arnoldi on the balanced operator in the energy
//! coordinates, with an error bound and a certificate ([`rightmost_eigenvalues`], module
//! [`rightmost_eigenvalues`]'s docs), the spectral radius by Arnoldi on the operator
//! ([`spectral_radius`]), the numerical abscissa by Lanczos on the symmetric part (extremal
//! eigenvalue of a symmetric operator: reliable). A closure ([`audit_fn`]) has no LU: its
//! spectral abscissa comes from thick-restart Arnoldi on `A` itself, wanting the largest real
//! part, which is reliable only where the rightmost eigenvalue is also far out in modulus.
//!
//! Why Arnoldi on `A` is not enough (the earlier iterative audit of CSR matrices): its Ritz
//! values lie in the field of values `{x^H A x : |x| = 1}`, whose right edge is the numerical
//! abscissa `omega`, and converge first to the eigenvalues of largest modulus. The rightmost
//! eigenvalue of a stiff operator (a Laplacian's `-2 pi^2` against a radius of `1e4`-`1e7`, an
//! elastic pair's eigenvalues on the imaginary axis) is deep inside in modulus, and the Ritz
//! value of largest real part is, until convergence, a point of the field of values between the
//! spectrum and `omega`. For the shear band's elastic operator at 2000 particles (4000
//! unknowns; velocity and stress unknowns on cells from `1e-6` to `1e-2`) `omega` is `4.5e9`
//! against a radius of `8.9e8` and a spectral abscissa of 0 (the dense solve in the energy
//! coordinates): Arnoldi on `A` reported a spectral abscissa of `+6.3e6`, a growing mode that
//! is not there (residual `0.1` of the radius, flagged as not converged, but a caller of
//! [`AuditReport::has_growing_mode`] saw a growing mode). Shift-invert puts the eigenvalues
//! nearest the shift outermost; in the energy coordinates (the audit's weights) the field of
//! values hugs the spectrum, and the sparse path finds `3.6e-14` (bound `3e-8`, the radius
//! `8.9e8`) in half a second. Given the plain matrix without weights, balancing alone does
//! not reach that conditioning there: the result is flagged as not converged.
//!
//! Each iterative number carries its residual and whether it met the tolerance
//! ([`AuditReport`]); where only the numerical abscissa converged, `omega_W <= 0` still proves
//! stability.

mod arnoldi;
mod balance;
mod iterative;
mod lu;
mod rightmost;

pub use rightmost::{
    rightmost_eigenvalues, spectral_radius, RadiusReport, RightmostOptions, RightmostReport,
    RitzEstimate,
};

use crate::error::{check_len, MsphError, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use faer::{Mat, Side};
use iterative::{iterative_audit, sparse_audit};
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
    /// The options of the sparse path's spectral abscissa and radius ([`audit`] of a matrix
    /// above the dense limit: [`rightmost_eigenvalues`], [`spectral_radius`]).
    pub rightmost: RightmostOptions,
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
            rightmost: RightmostOptions::default(),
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
    /// The error bound on the spectral abscissa (0 when dense; for a sparse matrix on the
    /// iterative path the first-order bound `kappa r` of [`RightmostReport::abscissa_bound`];
    /// for a closure the Ritz residual, a bound only for a normal operator).
    pub abscissa_bound: f64,
    /// Whether every computed number met the tolerance (for a sparse matrix on the iterative
    /// path: the spectral abscissa also certified, [`RightmostReport::certified`]).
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
    if !is_dense(opts, n) {
        return sparse_audit(a, &weights(opts, n)?, opts);
    }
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
    if is_dense(opts, n) {
        dense_audit(n, apply, &w)
    } else {
        Ok(iterative_audit(n, apply, transpose, &w, opts))
    }
}

fn is_dense(opts: &AuditOptions, n: usize) -> bool {
    match opts.mode {
        AuditMode::Dense => true,
        AuditMode::Iterative => false,
        AuditMode::Auto => n <= opts.dense_limit,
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
        abscissa_bound: 0.0,
        converged: true,
    })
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
