//! One stencil: the moment system of Eq. 2.5 at one centre (a particle or a target point), its
//! weights for the requested outputs, and its quality.
//!
//! Quality. For an output of degree `d` built at Taylor order `p`, the truncation error of the
//! weights `w_j` on a smooth field is bounded by
//! `|sum_j w_j f_j - D f| <= |f|_{p+1} / (p+1)! * sum_j |w_j| |x_j - x_c|^{p+1}`,
//! with `|f|_{p+1}` the largest `(p+1)`-th derivative on the support. The nondimensional factor
//! `q = h^{d - p - 1} sum_j |w_j| |x_j - x_c|^{p+1} = sum_j |h^d w_j| |xi_j|^{p+1}` is of order one
//! on good stencils and large on poor ones (a lopsided cluster, a near-degenerate set), whatever
//! their condition estimate; the stencil's *quality* is the largest over the outputs of `q` divided
//! by its value on a lattice (the centre of a Cartesian lattice of spacing `Delta` with
//! `h = 1.5 Delta`, unit volumes, the same kernel and order). The *moment residual*
//! `max_{beta, k} |sum_j h^d w_kj Theta_beta(xi_j) - c_{k beta}|` checks the solve (exact
//! reproduction of the basis, Eq. 2.10) to round-off; it is computed for the output of highest
//! degree.
//!
//! Moment system. The paper's system (Eq. 2.5) tests the Taylor expansion with the kernel and its
//! derivatives, `Phi_alpha = d^alpha W`. Its least-squares form ([`MomentSystem::LeastSquares`],
//! GMLS) tests it with the kernel times the monomials, `Phi_alpha = W Theta_alpha`: `B` is then
//! the Gram matrix of the basis in the kernel-weighted inner product, and `F` minimises
//! `sum_j W_j V_j (f_j - Theta(j) . F)^2`. Both reproduce the basis exactly (Eq. 2.10). The
//! *first moment*
//! `m = |sum_j W_j V_j xi_j| / sum_j W_j V_j` (the kernel-weighted centroid of the support, in
//! units of h) measures that lopsidedness: zero at an interior lattice point, about 0.56 for a
//! Gaussian at a flat wall.

use super::{Derivative, MomentSystem};
use crate::kernel::Kernel;
use crate::moments::basis::Basis;
use crate::moments::lu::{norm1, DenseLu, StackLu};
use crate::moments::{dot_prefix, kernel_row, rank1_update, system_size, taylor_row};
use crate::neighbours::PairSmoothing;

/// A point of the extended source cloud: position and volume side by side (one cache line per
/// neighbour in the solves).
#[derive(Clone, Copy)]
pub(crate) struct Packed<const D: usize> {
    pub(crate) x: [f64; D],
    pub(crate) v: f64,
}

/// What every stencil of a build shares.
pub(crate) struct Ctx<'a, K: Kernel + ?Sized, const D: usize> {
    pub(crate) kernel: &'a K,
    pub(crate) pair: PairSmoothing,
    pub(crate) requests: &'a [Derivative],
    pub(crate) packed: &'a [Packed<D>],
    pub(crate) h: &'a [f64],
    pub(crate) condition_limit: f64,
    /// `q` of each request on the lattice (NaN: not measured).
    pub(crate) reference: &'a [f64],
    /// The moment system of each stencil.
    pub(crate) system: MomentSystem,
}

impl<K: Kernel + ?Sized, const D: usize> Ctx<'_, K, D> {
    /// Point `j`'s offset from the centre `xc` in units of `hc` (`inv_h = 1 / hc`), and the
    /// pair rule's `lambda = hc / h_ij` (1 for the gather rule): the kernel is `W(lambda |xi|)`.
    #[inline(always)]
    pub(crate) fn scaled_offset(
        &self,
        j: usize,
        xc: &[f64; D],
        hc: f64,
        inv_h: f64,
    ) -> ([f64; D], f64) {
        let x = &self.packed[j].x;
        let mut xi = [0.0; D];
        for a in 0..D {
            xi[a] = (x[a] - xc[a]) * inv_h;
        }
        let lambda = match self.pair {
            PairSmoothing::Gather => 1.0,
            pair => hc / pair.pair(hc, self.h[j]),
        };
        (xi, lambda)
    }
}

/// Per-worker buffers, for systems of at most `N` unknowns.
#[derive(Default)]
pub(crate) struct Scratch<const N: usize> {
    phi_v: Vec<[f64; N]>,
    theta: Vec<[f64; N]>,
    /// `|xi_j|^{p + 1}`, the factor of the truncation bound.
    rho_p1: Vec<f64>,
    /// `|xi_j|^2`, for the third moment of a second-derivative output.
    rho2: Vec<f64>,
    /// The bases of the orders above 2 met so far (orders 0-2 have their unrolled rows).
    bases: Vec<std::sync::Arc<Basis>>,
}

impl<const N: usize> Scratch<N> {
    /// The basis of order `p > 2` in `D` dimensions, built on first use.
    fn basis<const D: usize>(&mut self, p: usize) -> std::sync::Arc<Basis> {
        if let Some(b) = self.bases.iter().find(|b| b.order == p) {
            return b.clone();
        }
        let b = std::sync::Arc::new(Basis::new(D, p));
        self.bases.push(b.clone());
        b
    }
}

/// Why a stencil could not be solved at an order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Failure {
    /// Fewer points than unknowns.
    TooFew { needed: usize },
    /// Singular (a zero pivot) or condition estimate above the limit (infinite if singular).
    IllConditioned { condition: f64 },
}

/// A solved stencil.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Solved {
    pub(crate) condition: f64,
    /// The largest `q / q_lattice` over the outputs solved (NaN without a reference).
    pub(crate) quality: f64,
    pub(crate) residual: f64,
    /// The normalised first moment of the support (see the module's documentation).
    pub(crate) first_moment: f64,
    /// The third moment of the second-derivative output checked (see the module's
    /// documentation; NaN without one).
    pub(crate) third_moment: f64,
    /// Whether the least-squares system was solved.
    pub(crate) least_squares: bool,
}

/// Solves the order-`p` moment system at the centre `xc` with smoothing length `hc` over the
/// points `cols` of the extended cloud, for the requests selected by `which`; the weights of
/// request `k` go to `w[k * cols.len()..(k + 1) * cols.len()]` (others are left alone). The
/// system is the paper's or its least-squares form as `ctx.system` selects for this support.
///
/// The stages: [`assemble`] the moment matrix, [`equilibrate`] its rows, factor it and test its
/// condition, then [`output_weights`] for each selected request. The stages are inlined into
/// this function so that its compiled arithmetic stays that of one body: out of line, the
/// lattice reference (a solve at a constant `h`, folded by the compiler) moved in its last bit,
/// and with it every stencil's quality.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve<K: Kernel + ?Sized, const D: usize, const N: usize>(
    ctx: &Ctx<'_, K, D>,
    xc: &[f64; D],
    hc: f64,
    cols: &[usize],
    p: usize,
    which: impl Fn(usize) -> bool,
    s: &mut Scratch<N>,
    w: &mut [f64],
) -> Result<Solved, Failure> {
    let n = system_size(D, p);
    let nc = cols.len();
    if nc < n {
        return Err(Failure::TooFew { needed: n });
    }
    let least_squares = matches!(ctx.system, MomentSystem::LeastSquares);
    let (mut b, first_moment) = assemble(ctx, xc, hc, cols, p, least_squares, s);
    let rs = equilibrate(&mut b, n);
    let norm = norm1(b.as_flattened(), n, N);
    let lu = DenseLu::new(b, [0; N], n, N).ok_or(Failure::IllConditioned {
        condition: f64::INFINITY,
    })?;
    let condition = norm * lu.inverse_norm1_estimate();
    if !(condition.is_finite() && condition <= ctx.condition_limit) {
        return Err(Failure::IllConditioned { condition });
    }
    let mut quality: f64 = f64::NAN;
    let mut residual: f64 = 0.0;
    let mut third_moment = f64::NAN;
    // The moment residual of one output, of the highest degree (its cost, n_basis products per
    // neighbour, is that of the assembly's rank-one update row).
    let checked = (0..ctx.requests.len())
        .filter(|&k| which(k))
        .max_by_key(|&k| ctx.requests[k].degree());
    for (k, &d) in ctx.requests.iter().enumerate() {
        if !which(k) {
            continue;
        }
        let o = &mut w[k * nc..(k + 1) * nc];
        let (q, r) = output_weights::<D, N>(&lu, &rs, hc, d, p, s, checked == Some(k), o);
        if let Some((r, t3)) = r {
            residual = residual.max(r);
            third_moment = t3;
        }
        quality = worst_quality(quality, q, ctx.reference.get(k));
    }
    refuse_non_finite(w)?;
    Ok(Solved {
        condition,
        quality,
        residual,
        first_moment,
        third_moment,
        least_squares,
    })
}

/// The stencil's quality so far with output `k`'s `q` folded in: the worst ratio to the
/// output's lattice reference (`NaN` until an output with a reference is seen).
pub(super) fn worst_quality(quality: f64, q: f64, reference: Option<&f64>) -> f64 {
    match reference {
        Some(&qref) if quality.is_nan() => q / qref,
        Some(&qref) => quality.max(q / qref),
        None => quality,
    }
}

/// Refuses weights that overflow (volumes near the smallest normal number, whose equilibration
/// factors overflow) rather than return infinities or NaNs.
pub(super) fn refuse_non_finite(w: &[f64]) -> Result<(), Failure> {
    if w.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Failure::IllConditioned {
            condition: f64::INFINITY,
        })
    }
}

/// Assembles the moment matrix `B = sum_j Phi(j) Theta(j)^T V_j` (Eq. 2.5, or its least-squares
/// form when `least_squares` and `p > 0`) in coordinates scaled by `hc`, keeping `Phi(j) V_j`,
/// `Theta(j)` and `|xi_j|^{p + 1}` of every point in `s`. Returns `B` (row-major, `N` columns) and
/// the normalised first moment of the support.
#[inline(always)]
fn assemble<K: Kernel + ?Sized, const D: usize, const N: usize>(
    ctx: &Ctx<'_, K, D>,
    xc: &[f64; D],
    hc: f64,
    cols: &[usize],
    p: usize,
    least_squares: bool,
    s: &mut Scratch<N>,
) -> ([[f64; N]; N], f64) {
    let n = system_size(D, p);
    let inv_h = 1.0 / hc;
    let inv_hd = inv_h.powi(D as i32);
    let mut b = [[0.0; N]; N];
    s.phi_v.clear();
    s.theta.clear();
    s.rho_p1.clear();
    s.rho2.clear();
    let mut phi = [0.0; N];
    let mut theta = [0.0; N];
    // Orders above 2: the general rows of the basis, with the kernel's radial derivatives
    // (the least-squares form needs its values only).
    let general = (p > 2).then(|| s.basis::<D>(p));
    let mut wk = [0.0; 16];
    // The zeroth and first kernel moments, for the first-moment criterion.
    let (mut m0, mut m1) = (0.0, [0.0; D]);
    for &j in cols {
        let pj = &ctx.packed[j];
        let (xi, lambda) = ctx.scaled_offset(j, xc, hc, inv_h);
        match &general {
            None => {
                kernel_row(ctx.kernel, &xi, lambda, p, &mut phi);
                taylor_row(&xi, p, &mut theta);
            }
            Some(basis) => {
                let q = lambda * xi.iter().map(|v| v * v).sum::<f64>().sqrt();
                if least_squares {
                    phi[0] = lambda.powi(D as i32) * ctx.kernel.w(q);
                } else {
                    ctx.kernel.radial_derivatives(q, &mut wk[..=p]);
                    basis.kernel_row(&xi, lambda, &wk[..=p], &mut phi[..n]);
                }
                basis.taylor_row(&xi, &mut theta[..n]);
            }
        }
        let v = pj.v * inv_hd;
        for q in phi[..n].iter_mut() {
            *q *= v;
        }
        m0 += phi[0];
        for (m, x) in m1.iter_mut().zip(&xi) {
            *m += phi[0] * x;
        }
        if !(least_squares && general.is_some()) {
            rank1_update(&mut b, &phi, &theta, n);
        }
        s.phi_v.push(phi);
        s.theta.push(theta);
        let rho2 = xi.iter().map(|x| x * x).sum::<f64>();
        let rho = rho2.sqrt();
        s.rho_p1.push(rho.powi(p as i32 + 1));
        s.rho2.push(rho2);
    }
    let first_moment = m1.iter().map(|m| m * m).sum::<f64>().sqrt() / m0;
    if least_squares && p > 0 {
        // Phi_alpha(j) V_j = W_j V_j Theta_alpha(j): from the kernel values already in hand
        // (Phi_0 = W, Theta_0 = 1, so column 0 is unchanged).
        b = [[0.0; N]; N];
        for (pv, th) in s.phi_v.iter_mut().zip(&s.theta) {
            let wv = pv[0];
            for (q, t) in pv[..n].iter_mut().zip(th) {
                *q = wv * t;
            }
            rank1_update(&mut b, pv, th, n);
        }
    }
    (b, first_moment)
}

/// Equilibrates the rows of the `n x n` matrix `b` (each divided by its largest magnitude, where
/// that is positive and finite) and returns the row scale factors, which also apply to `Phi`.
#[inline(always)]
fn equilibrate<const N: usize>(b: &mut [[f64; N]; N], n: usize) -> [f64; N] {
    let mut rs = [1.0; N];
    for r in 0..n {
        let m = (0..n).map(|c| b[r][c].abs()).fold(0.0, f64::max);
        if m > 0.0 && m.is_finite() {
            rs[r] = 1.0 / m;
            for c in 0..n {
                b[r][c] *= rs[r];
            }
        }
    }
    rs
}

/// The weights of one output `d` into `o` (one per point of the support, in `s`'s order), from
/// the factored, equilibrated moment matrix `lu` with row scales `rs`, at order `p` in dimension
/// `D`. Returns the truncation-bound factor `q = sum_j |h^d w_j| |xi_j|^{p+1}` and, when
/// `check`, the moment residual `max_beta |sum_j h^d w_j Theta_beta(xi_j) - c_beta|` with, for a
/// second derivative at order 2, the third moment `|sum_j h^2 w_j |xi_j|^2 xi_j|` (else NaN).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn output_weights<const D: usize, const N: usize>(
    lu: &StackLu<N>,
    rs: &[f64; N],
    hc: f64,
    d: Derivative,
    p: usize,
    s: &Scratch<N>,
    check: bool,
    o: &mut [f64],
) -> (f64, Option<(f64, f64)>) {
    let n = system_size(D, p);
    let scale = 1.0 / hc.powi(d.degree() as i32);
    let c = d.coefficients::<N>(D);
    let mut z = c;
    lu.solve_transposed(&mut z[..n]);
    // The weights are `(z rs / h^d) . Phi(j) V_j`, in this order of operations (the one the
    // 1D applications' results are pinned to).
    for (r, zr) in z[..n].iter_mut().enumerate() {
        *zr *= rs[r] * scale;
    }
    let unscale = hc.powi(d.degree() as i32);
    let mut q = 0.0;
    let mut moments = [0.0; N];
    let third = check && d.degree() == 2 && p == 2;
    let mut t3 = [0.0; D];
    for ((((ow, pv), th), &rho_p1), &rho2) in o
        .iter_mut()
        .zip(&s.phi_v)
        .zip(&s.theta)
        .zip(&s.rho_p1)
        .zip(&s.rho2)
    {
        *ow = dot_prefix(&z, pv, n);
        // The nondimensional weight h^d w_j.
        let wn = *ow * unscale;
        q += wn.abs() * rho_p1;
        if check {
            for (m, t) in moments[..n].iter_mut().zip(th) {
                *m += wn * t;
            }
        }
        if third {
            // Theta of the first degree is xi itself.
            let wr = wn * rho2;
            for (a, ta) in t3.iter_mut().enumerate() {
                *ta += wr * th[1 + a];
            }
        }
    }
    let checked = check.then(|| {
        let r = moments[..n]
            .iter()
            .zip(&c)
            .fold(0.0, |r: f64, (m, cb)| r.max((m - cb).abs()));
        let t = if third {
            t3.iter().map(|v| v * v).sum::<f64>().sqrt()
        } else {
            f64::NAN
        };
        (r, t)
    });
    (q, checked)
}

/// The buffer size of the stencils of `n` unknowns: 10 (orders 0-2), 20, 35 or 84.
pub(crate) fn capacity(n: usize) -> usize {
    match n {
        0..=10 => 10,
        11..=20 => 20,
        21..=35 => 35,
        _ => 84,
    }
}

/// The most unknowns of a moment system (3D at order 6, 2D at order 11).
pub(crate) const MAX_UNKNOWNS: usize = 84;

/// `q` of each request at the centre of a Cartesian lattice of unit spacing with `h = 1.5`
/// (raised by factors 1.1 at orders above 2 until the support holds `1.5` times as many
/// neighbours as the basis has unknowns, the default support rule's count), unit volumes, the
/// build's kernel and order (the reference of the quality measure).
pub(crate) fn lattice_reference<K: Kernel + ?Sized, const D: usize>(
    kernel: &K,
    order: usize,
    requests: &[Derivative],
) -> Vec<f64> {
    let n = system_size(D, order);
    if order <= 2 {
        return lattice_reference_with::<K, D, 10>(kernel, order, requests, 1.5);
    }
    let need = (3 * n).div_ceil(2) as f64;
    let r = kernel.support();
    let mut h = 1.5f64;
    // The lattice points within R h, by the volume of the ball (a close count at these radii).
    let ball = |rad: f64| match D {
        1 => 2.0 * rad,
        2 => std::f64::consts::PI * rad * rad,
        _ => 4.0 / 3.0 * std::f64::consts::PI * rad.powi(3),
    };
    while ball(r * h) < need + 1.0 {
        h *= 1.1;
    }
    match capacity(n) {
        20 => lattice_reference_with::<K, D, 20>(kernel, order, requests, h),
        35 => lattice_reference_with::<K, D, 35>(kernel, order, requests, h),
        _ => lattice_reference_with::<K, D, 84>(kernel, order, requests, h),
    }
}

#[inline(always)]
fn lattice_reference_with<K: Kernel + ?Sized, const D: usize, const N: usize>(
    kernel: &K,
    order: usize,
    requests: &[Derivative],
    h: f64,
) -> Vec<f64> {
    let r = kernel.support() * h;
    let m = r.floor() as i64;
    let side = (2 * m + 1) as usize;
    let mut packed = Vec::new();
    for k in 0..side.pow(D as u32) {
        let mut x = [0.0; D];
        let mut rem = k;
        for xa in x.iter_mut() {
            *xa = (rem % side) as f64 - m as f64;
            rem /= side;
        }
        if x.iter().map(|v| v * v).sum::<f64>() <= r * r {
            packed.push(Packed { x, v: 1.0 });
        }
    }
    let cols: Vec<usize> = (0..packed.len()).collect();
    let hs = vec![h; packed.len()];
    let nan = vec![f64::NAN; requests.len()];
    let ctx = Ctx {
        kernel,
        pair: PairSmoothing::Gather,
        requests,
        packed: &packed,
        h: &hs,
        condition_limit: f64::INFINITY,
        reference: &[],
        system: MomentSystem::Kernel,
    };
    let mut w = vec![0.0; requests.len() * cols.len()];
    let mut s = Scratch::<N>::default();
    if solve(&ctx, &[0.0; D], h, &cols, order, |_| true, &mut s, &mut w).is_err() {
        return nan;
    }
    requests
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let scale = h.powi(d.degree() as i32);
            let q: f64 = w[k * cols.len()..(k + 1) * cols.len()]
                .iter()
                .zip(&packed)
                .map(|(wj, pj)| {
                    let rho = pj.x.iter().map(|v| v * v).sum::<f64>().sqrt() / h;
                    (wj * scale).abs() * rho.powi(order as i32 + 1)
                })
                .sum();
            // A request whose lattice weights vanish identically has no scale to compare to.
            if q > 0.0 {
                q
            } else {
                f64::NAN
            }
        })
        .collect()
}
