//! The rightmost eigenvalues and the spectral radius of a large sparse operator, with error
//! bounds: [`rightmost_eigenvalues`] and [`spectral_radius`].
//!
//! **Rightmost eigenvalues by shift-invert.** With a real shift `sigma` and the sparse LU of
//! `A - sigma I`, thick-restart Arnoldi runs on `S = (A - sigma I)^{-1}`, whose eigenvalues
//! `theta = 1 / (lambda - sigma)` are largest in modulus for the `lambda` nearest `sigma`:
//! the `k` converged ones are the eigenvalues in the disk `|lambda - sigma| <= R` (`R` the
//! distance of the farthest of them). The Cayley transform `C = (A - sigma I)^{-1} (A - tau
//! I) = I + (sigma - tau) S` has the same Krylov spaces as `S` (a shift and a scaling of one
//! operator), so it finds nothing `S` does not: its merit is the map `|mu| > 1 <=> Re lambda >
//! (sigma + tau) / 2` of a half-plane, but it sends every far eigenvalue to `mu ~ 1`, where
//! the many eigenvalues of a discrete Laplacian (radius `~1e4`-`1e7` against an abscissa of
//! `~-20`) crowd together and Arnoldi converges slowly; shift-invert sends them to `theta ~ 0`.
//! The half-plane is certified instead from the field of values (Bendixson): every eigenvalue
//! lies in the box `Re lambda <= omega = lambda_max((A + A^T) / 2)`, `|Im lambda| <= nu =
//! ||(A - A^T) / 2||_2`, both by Lanczos (symmetric problems: reliable). If the disk covers the
//! box's part right of `x* = sigma - sqrt(R^2 - nu^2)` (so `R^2 >= (omega - sigma)^2 + nu^2`),
//! every eigenvalue with `Re lambda > x*` is among the `k` found, and the largest real part
//! found, when it is at least `x*`, is the spectral abscissa ([`RightmostReport::certified_above`]).
//! The default shift is `sigma_1 = omega + 0.05 |omega|` (right of every eigenvalue); that
//! first pass runs to a loose tolerance (`1e-4`), and a second pass at `sigma_2 = alpha_1 +
//! 0.05 |alpha_1|`, just right of the rightmost eigenvalue found, where that eigenvalue is
//! nearest by far and converges in a few restarts, computes the eigenvalues to the full
//! tolerance with their left vectors. A given shift ([`RightmostOptions::shift`]) makes one
//! pass.
//!
//! **Balancing.** Both functions first replace `A` by `D A D^{-1}` (`D` diagonal, powers of
//! two, Osborne's balancing; [`RightmostOptions::balance`]): the same eigenvalues, exactly.
//! An operator whose unknowns have very different scales (the stress and velocity of an
//! elastic pair, on cells from `1e-6` to `1e-2`) is far from normal as it stands: its field of
//! values reaches orders of magnitude right of its spectrum, Ritz values wander there, and the
//! eigenvalues are ill conditioned; balanced, it is close to its energy coordinates. The
//! vectors, residuals, conditions and the Bendixson box below are those of the balanced matrix.
//!
//! **The error bound.** Each reported `lambda^` comes with its unit right vector `x` and the
//! residual `r = ||A x - lambda^ x||_2`, computed with `A` itself (not the Krylov estimate):
//! `lambda^` is an exact eigenvalue of `A + E` with `E = -r x^H / ||x||^2`, `||E||_2 = r`
//! (backward error). By first-order perturbation theory (Wilkinson), the eigenvalue `lambda`
//! of `A` it approximates satisfies `|lambda - lambda^| <= kappa r + O(r^2)`, with `kappa =
//! ||y|| ||x|| / |y^H x|` the condition number of the eigenvalue (`y` the left eigenvector,
//! computed by the same iteration on `S^T` with the same LU). For a normal `A`, `kappa = 1` and
//! Bauer-Fike makes `|lambda - lambda^| <= r` exact; in general Bauer-Fike gives `kappa(V) r`
//! with the eigenvector matrix's condition, of which `kappa` is the local, attainable part.
//! [`RitzEstimate::bound`] is `kappa r`.
//!
//! What no Krylov method can promise: an eigenvector with no component in the start vector is
//! not found (a deterministic start with every component nonzero, and round-off, make this
//! practically impossible, not provably so).
//!
//! **The spectral radius** by the same thick-restart Arnoldi on `A` itself, wanting the largest
//! modulus: exterior and well separated in modulus for the operators audited here, it converges
//! in a few restarts; its bound is the same `kappa r` (without the left vectors: `r` is the
//! bound for a normal `A`).

use super::arnoldi::{start_vector, thick_restart, Params};
use super::balance::balance;
use super::iterative::lanczos_largest;
use super::lu::ShiftedLu;
use super::AuditOptions;
use crate::error::{check_len, MsphError, Result};
use crate::sparse::CsrMatrix;
use faer::c64;

/// Options of [`rightmost_eigenvalues`] and [`spectral_radius`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RightmostOptions {
    /// The eigenvalues wanted nearest the shift (default 12; a conjugate pair counts two).
    pub count: usize,
    /// The largest Krylov basis (default 48).
    pub krylov_dim: usize,
    /// The restarts (default 300).
    pub max_restarts: usize,
    /// The Ritz residual tolerance relative to the largest Ritz value modulus (default 1e-10).
    pub tol: f64,
    /// The shift `sigma` of a single pass (`None`: two passes, `sigma_1 = omega + 0.05
    /// |omega|` and `sigma_2` right of the rightmost eigenvalue found, module docs).
    pub shift: Option<f64>,
    /// Whether to compute the left eigenvectors for the condition numbers (default true; about
    /// doubles the solves; without them `kappa` is taken as 1, the normal case).
    pub condition: bool,
    /// Whether to balance the matrix first (default true): the iteration then runs on `D A
    /// D^{-1}`, `D` a diagonal of powers of two equalising row and column norms (Osborne,
    /// as LAPACK's `dgebal`): the same eigenvalues, nearer normal (module docs).
    pub balance: bool,
}

impl Default for RightmostOptions {
    fn default() -> Self {
        Self {
            count: 12,
            krylov_dim: 48,
            max_restarts: 300,
            tol: 1e-10,
            shift: None,
            condition: true,
            balance: true,
        }
    }
}

impl RightmostOptions {
    /// The same options with the shift `sigma`.
    pub fn shift(mut self, sigma: f64) -> Self {
        self.shift = Some(sigma);
        self
    }
    /// The same options wanting `count` eigenvalues.
    pub fn count(mut self, count: usize) -> Self {
        self.count = count;
        self
    }
}

/// One computed eigenvalue `lambda^ = re + i im` with its error bound (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RitzEstimate {
    /// The real part.
    pub re: f64,
    /// The imaginary part (`>= 0`: of a conjugate pair, the member above the axis).
    pub im: f64,
    /// The residual `||A x - lambda^ x||_2` of the unit right vector `x`.
    pub residual: f64,
    /// The eigenvalue's condition `kappa = ||y|| ||x|| / |y^H x|` (1 without left vectors).
    pub condition: f64,
    /// The first-order error bound `kappa * residual` on `|lambda - lambda^|`.
    pub bound: f64,
}

/// What [`rightmost_eigenvalues`] found.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RightmostReport {
    /// The number of unknowns.
    pub size: usize,
    /// The shift `sigma_1` of the first pass, whose disk [`Self::covered_radius`] is.
    pub shift: f64,
    /// The shift `sigma_2` of the refining pass (`sigma_1` where the shift was given).
    pub refined_shift: f64,
    /// The eigenvalues found nearest the shifts (both passes, each once), largest real part
    /// first.
    pub eigenvalues: Vec<RitzEstimate>,
    /// The largest real part found (the spectral abscissa when [`Self::certified`]).
    pub spectral_abscissa: f64,
    /// The imaginary part of that eigenvalue.
    pub rightmost_imag: f64,
    /// The error bound on the spectral abscissa: that eigenvalue's [`RitzEstimate::bound`].
    pub abscissa_bound: f64,
    /// `R`: every eigenvalue with `|lambda - sigma| < R` is listed (0 if not converged).
    pub covered_radius: f64,
    /// `omega = lambda_max((A + A^T) / 2)`: no eigenvalue has a larger real part.
    pub numerical_abscissa: f64,
    /// `nu = ||(A - A^T) / 2||_2`: no eigenvalue has a larger imaginary part in modulus (`NaN`
    /// where it was not needed: a first estimate already too large for the certificate).
    pub imag_bound: f64,
    /// `x*`: every eigenvalue with a real part above it is listed (`None` where the disk of
    /// radius [`Self::covered_radius`] does not reach across the Bendixson box; more
    /// [`RightmostOptions::count`] helps).
    pub certified_above: Option<f64>,
    /// Whether every wanted Ritz pair met the tolerance.
    pub converged: bool,
    /// The solves with `A - sigma I` and its transpose.
    pub solves: usize,
    /// The Arnoldi restarts (both passes).
    pub restarts: usize,
}

impl RightmostReport {
    /// Whether the spectral abscissa is certified: converged, and the rightmost eigenvalue
    /// found lies right of [`Self::certified_above`].
    pub fn certified(&self) -> bool {
        self.converged
            && self
                .certified_above
                .is_some_and(|x| self.spectral_abscissa >= x)
    }
    /// The upper bound `max(alpha^ + bound, x*)` of the spectral abscissa (certified, or the
    /// Bendixson bound `omega` where no `x*` is known).
    pub fn abscissa_upper_bound(&self) -> f64 {
        let x = self.certified_above.unwrap_or(self.numerical_abscissa);
        (self.spectral_abscissa + self.abscissa_bound).max(x)
    }
}

/// The spectral radius of [`spectral_radius`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RadiusReport {
    /// The largest eigenvalue modulus found.
    pub spectral_radius: f64,
    /// That eigenvalue, with its residual (`condition` 1: no left vector).
    pub eigenvalue: RitzEstimate,
    /// Whether the Ritz pairs met the tolerance.
    pub converged: bool,
    /// The products with `A`.
    pub matvecs: usize,
}

fn check_square(a: &CsrMatrix) -> Result<usize> {
    let n = a.nrows();
    check_len("audit: columns of the operator", n, a.ncols())?;
    if n == 0 {
        return Err(MsphError::BadParameter {
            name: "audit: unknowns",
            value: 0.0,
            why: "the operator is empty",
        });
    }
    Ok(n)
}

/// `||A x - lambda x||_2` for `x = re + i im`.
fn residual(a: &CsrMatrix, lambda: c64, re: &[f64], im: &[f64]) -> f64 {
    let (ar, ai) = (a.mul_vec(re), a.mul_vec(im));
    let mut s = 0.0;
    for i in 0..re.len() {
        let r = ar[i] - lambda.re * re[i] + lambda.im * im[i];
        let q = ai[i] - lambda.re * im[i] - lambda.im * re[i];
        s += r * r + q * q;
    }
    s.sqrt()
}

/// The spectral radius `max |lambda|` of `a` by thick-restart Arnoldi on `a` (module docs).
///
/// # Errors
/// A non-square or empty matrix, or non-finite entries.
pub fn spectral_radius(a: &CsrMatrix, opts: &RightmostOptions) -> Result<RadiusReport> {
    let n = check_square(a)?;
    let balanced = opts.balance.then(|| balance(a));
    let a = balanced.as_ref().unwrap_or(a);
    let p = Params {
        nev: 2,
        m: opts.krylov_dim.min(24),
        tol: 1e-8,
        max_restarts: opts.max_restarts,
    };
    let mut op = |x: &[f64], y: &mut [f64]| a.mul_vec_into(x, y);
    let out = thick_restart(n, &mut op, start_vector(n), p, &|z: c64| z.norm())?;
    let best = &out.pairs[0];
    let r = residual(a, best.theta, &best.re, &best.im);
    Ok(RadiusReport {
        spectral_radius: best.theta.norm(),
        eigenvalue: RitzEstimate {
            re: best.theta.re,
            im: best.theta.im,
            residual: r,
            condition: 1.0,
            bound: r,
        },
        converged: out.converged,
        matvecs: out.applications,
    })
}

/// Lanczos options for the Bendixson box: a short basis (full reorthogonalisation costs `m^2
/// n` a restart) and a tolerance that only the certificate's margin needs.
fn box_options() -> AuditOptions {
    AuditOptions {
        krylov_dim: 30,
        max_restarts: 30,
        tol: 1e-6,
        ..AuditOptions::default()
    }
}

/// `omega = lambda_max((A + A^T) / 2)` by Lanczos, raised by its Ritz residual.
fn numerical_abscissa(a: &CsrMatrix, at: &CsrMatrix) -> f64 {
    let n = a.nrows();
    let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
    let mut sym = |x: &[f64], y: &mut [f64]| {
        a.mul_vec_into(x, &mut t1);
        at.mul_vec_into(x, &mut t2);
        for i in 0..n {
            y[i] = 0.5 * (t1[i] + t2[i]);
        }
    };
    let (omega, res, scale) = lanczos_largest(n, &mut sym, &box_options());
    omega + res * scale
}

/// `nu = ||(A - A^T) / 2||_2` by Lanczos on `K^T K = -K^2` (`K = (A - A^T) / 2`), raised by
/// its Ritz residual; `None` once a first short run shows `nu > limit` (Ritz values of a
/// symmetric matrix lie below its largest eigenvalue, so that is a proof).
fn imag_bound(a: &CsrMatrix, at: &CsrMatrix, limit: f64) -> Option<f64> {
    let n = a.nrows();
    let (mut t1, mut t2, mut t3, mut t4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut skew = |x: &[f64], y: &mut [f64]| {
        a.mul_vec_into(x, &mut t1);
        at.mul_vec_into(x, &mut t2);
        for i in 0..n {
            t3[i] = 0.5 * (t1[i] - t2[i]);
        }
        a.mul_vec_into(&t3, &mut t1);
        at.mul_vec_into(&t3, &mut t4);
        for i in 0..n {
            y[i] = -0.5 * (t1[i] - t4[i]);
        }
    };
    let quick = AuditOptions {
        max_restarts: 1,
        ..box_options()
    };
    let (nu2, _, _) = lanczos_largest(n, &mut skew, &quick);
    if nu2 > limit * limit {
        return None;
    }
    let (nu2, res, scale) = lanczos_largest(n, &mut skew, &box_options());
    Some((nu2 + res * scale).max(0.0).sqrt())
}

/// The rightmost eigenvalues of a sparse `a`: shift-invert thick-restart Arnoldi on the sparse
/// LU of `a - sigma I`, each eigenvalue with its residual, condition and error bound, and the
/// Bendixson certificate of the spectral abscissa (module docs).
///
/// # Errors
/// A non-square or empty matrix, non-finite entries, or a shift at which the LU fails.
///
/// # Example
/// ```
/// use msph::audit::{rightmost_eigenvalues, RightmostOptions};
/// use msph::sparse::{CsrMatrix, SparsityPattern};
/// use std::sync::Arc;
/// // The 1D Dirichlet Laplacian (u_{i-1} - 2 u_i + u_{i+1}) / h^2 on 999 interior points:
/// // eigenvalues -(4 / h^2) sin^2(k pi h / 2), the rightmost -pi^2 (1 + O(h^2)).
/// let n: usize = 999;
/// let h = 1.0 / (n + 1) as f64;
/// let rows: Vec<Vec<usize>> = (0..n)
///     .map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect())
///     .collect();
/// let values: Vec<f64> = rows
///     .iter()
///     .enumerate()
///     .flat_map(|(i, r)| r.iter().map(move |&j| if i == j { -2.0 } else { 1.0 }))
///     .map(|v| v / (h * h))
///     .collect();
/// let a = CsrMatrix::new(Arc::new(SparsityPattern::from_rows(n, rows).unwrap()), values);
/// let r = rightmost_eigenvalues(&a, &RightmostOptions::default()).unwrap();
/// let exact = -4.0 / (h * h) * (std::f64::consts::PI * h / 2.0).sin().powi(2);
/// // Within the bound, plus the round-off of `exact` and of the residual (`eps ||A||`).
/// let slack = 1e-15 * 4.0 / (h * h);
/// assert!((r.spectral_abscissa - exact).abs() <= r.abscissa_bound + slack);
/// assert!(r.abscissa_bound < 1e-6 && r.abscissa_upper_bound() < 0.0);
/// println!("certified: {}", r.certified());
/// ```
pub fn rightmost_eigenvalues(a: &CsrMatrix, opts: &RightmostOptions) -> Result<RightmostReport> {
    let n = check_square(a)?;
    let balanced = opts.balance.then(|| balance(a));
    let a = balanced.as_ref().unwrap_or(a);
    let at = crate::derived::transpose(a);
    let omega = numerical_abscissa(a, &at);
    let norm_inf = (0..n)
        .map(|i| a.row(i).1.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let margin = |x: f64| 0.05 * x.abs().max(1e-6 * norm_inf);
    let p = Params {
        nev: opts.count,
        m: opts.krylov_dim.max(opts.count + 8),
        tol: opts.tol,
        max_restarts: opts.max_restarts,
    };
    // Pass 1 at sigma_1: which eigenvalues lie nearest (the disk it covers), to a loose
    // tolerance unless the shift is given; pass 2 at sigma_2 just right of the rightmost found,
    // where it is the nearest by far and converges fast, with the left vectors.
    let given = opts.shift.is_some();
    let sigma1 = opts.shift.unwrap_or(omega + margin(omega));
    let loose = Params {
        tol: opts.tol.max(1e-4),
        ..p
    };
    let first = pass(
        a,
        sigma1,
        if given { p } else { loose },
        opts.condition && given,
    )?;
    let (second, sigma) = if given {
        (None, sigma1)
    } else {
        let alpha1 = first.eigenvalues[0].re;
        let sigma2 = alpha1 + margin(alpha1);
        (Some(pass(a, sigma2, p, opts.condition)?), sigma2)
    };
    let last = second.as_ref().unwrap_or(&first);
    let mut eigenvalues = last.eigenvalues.clone();
    for e in &first.eigenvalues {
        // A first-pass value is kept only where no refined one lies within their bounds.
        if eigenvalues
            .iter()
            .all(|f| (f.re - e.re).hypot(f.im - e.im) > e.bound + f.bound + 1e-6 * e.re.hypot(e.im))
        {
            eigenvalues.push(*e);
        }
    }
    eigenvalues.sort_by(|x, y| y.re.total_cmp(&x.re));
    let converged = first.converged && last.converged;
    let covered_radius = if first.converged { first.radius } else { 0.0 };
    // The disk covers the box right of x* when R^2 >= (omega - sigma_1)^2 + nu^2.
    let room = covered_radius.powi(2) - (omega - sigma1).powi(2);
    let nu = if converged && room > 0.0 {
        imag_bound(a, &at, room.sqrt())
    } else {
        None
    };
    let certified_above = nu
        .filter(|nu| nu * nu <= room)
        .map(|nu| sigma1 - (covered_radius.powi(2) - nu * nu).sqrt());
    let top = eigenvalues[0];
    Ok(RightmostReport {
        size: n,
        shift: sigma1,
        refined_shift: sigma,
        spectral_abscissa: top.re,
        rightmost_imag: top.im,
        abscissa_bound: top.bound,
        eigenvalues,
        covered_radius,
        numerical_abscissa: omega,
        imag_bound: nu.unwrap_or(f64::NAN),
        certified_above,
        converged,
        solves: first.solves + second.as_ref().map_or(0, |s| s.solves),
        restarts: first.restarts + second.as_ref().map_or(0, |s| s.restarts),
    })
}

/// One shift-invert pass.
struct Pass {
    eigenvalues: Vec<RitzEstimate>,
    /// The distance from the shift to the farthest wanted Ritz value.
    radius: f64,
    converged: bool,
    solves: usize,
    restarts: usize,
}

/// Thick-restart Arnoldi on `(a - sigma I)^{-1}` (and, with `condition`, on its transpose),
/// the Ritz values mapped back by `lambda = sigma + 1 / theta` with their residuals in `a`.
fn pass(a: &CsrMatrix, sigma: f64, p: Params, condition: bool) -> Result<Pass> {
    let n = a.nrows();
    let lu = ShiftedLu::new(a, sigma)?;
    let mut solve = |x: &[f64], y: &mut [f64]| {
        y.copy_from_slice(x);
        lu.solve(y);
    };
    let right = thick_restart(n, &mut solve, start_vector(n), p, &|z: c64| z.norm())?;
    let left = if condition {
        let mut solve_t = |x: &[f64], y: &mut [f64]| {
            y.copy_from_slice(x);
            lu.solve_transpose(y);
        };
        Some(thick_restart(
            n,
            &mut solve_t,
            start_vector(n),
            p,
            &|z: c64| z.norm(),
        )?)
    } else {
        None
    };
    let to_lambda = |t: c64| c64::new(sigma, 0.0) + c64::new(1.0, 0.0) / t;
    let mut eigenvalues: Vec<RitzEstimate> = right
        .pairs
        .iter()
        .map(|q| {
            let lambda = to_lambda(q.theta);
            let r = residual(a, lambda, &q.re, &q.im);
            let kappa = left
                .as_ref()
                .map_or(1.0, |l| self::condition(lambda, sigma, q, l, &to_lambda));
            RitzEstimate {
                re: lambda.re,
                im: lambda.im.abs(),
                residual: r,
                condition: kappa,
                bound: kappa * r,
            }
        })
        .collect();
    // A Ritz value whose residual in `a` is above the precision its pass reached (the
    // tolerance relative to |theta|, mapped back) is no eigenvalue yet: dropped, unless
    // nothing else is left.
    let accept = |e: &RitzEstimate| {
        let lambda = c64::new(e.re, e.im);
        e.residual <= 10.0 * p.tol * (lambda.norm() + (lambda - sigma).norm())
    };
    if eigenvalues.iter().any(accept) {
        eigenvalues.retain(accept);
    }
    eigenvalues.sort_by(|x, y| y.re.total_cmp(&x.re));
    let smallest = right
        .pairs
        .iter()
        .map(|q| q.theta.norm())
        .fold(f64::INFINITY, f64::min);
    Ok(Pass {
        eigenvalues,
        radius: 1.0 / smallest,
        converged: right.converged && left.as_ref().is_none_or(|l| l.converged),
        solves: right.applications + left.as_ref().map_or(0, |l| l.applications),
        restarts: right.restarts + left.as_ref().map_or(0, |l| l.restarts),
    })
}

/// `kappa = 1 / |w^T x|` for the unit right vector of `q` and the unit left vector of the
/// left pair nearest `lambda` (`A^T w = lambda w`, so `w^T x` is `y^H x` with `y = conj(w)`);
/// infinite where no left pair lies within `1e-6 (|lambda| + |lambda - sigma|)` of it (the
/// precision of `theta` relative to its size, mapped back; a defective eigenvalue, whose left
/// and right vectors are orthogonal, gives an infinite or huge `kappa` too).
fn condition(
    lambda: c64,
    sigma: f64,
    q: &super::arnoldi::Ritz,
    left: &super::arnoldi::Outcome,
    to_lambda: &dyn Fn(c64) -> c64,
) -> f64 {
    let near = left
        .pairs
        .iter()
        .map(|l| ((to_lambda(l.theta) - lambda).norm(), l))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match near {
        Some((d, l)) if d <= 1e-6 * (lambda.norm() + (lambda - sigma).norm()) => {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..q.re.len() {
                re += l.re[i] * q.re[i] - l.im[i] * q.im[i];
                im += l.re[i] * q.im[i] + l.im[i] * q.re[i];
            }
            1.0 / re.hypot(im).max(f64::MIN_POSITIVE)
        }
        _ => f64::INFINITY,
    }
}
