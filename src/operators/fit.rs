//! The boundary fit: a weighted least-squares (GMLS) fit one order above the build's, at the
//! stencils whose support a boundary truncates ([`super::MomentSystem::BoundaryFit`],
//! [`super::MomentSystem::TruncationFit`]): its solve, and where a build applies it
//! ([`Rows::boundary_fit`], [`Rows::fit_row`]).
//!
//! Why one order more. With an order-`p` basis, a second derivative at a particle on a wall is
//! a one-sided difference, whose truncation error is `O(h^{p - 1})`: on a lattice at order 2 the
//! wall's three levels `0, Delta, 2 Delta` fix the normal second derivative to
//! `(f_0 - 2 f_1 + f_2) / Delta^2 = f'' + Delta f''' + ...`, whatever the weights (the
//! reproduction conditions determine it), while the interior of a lattice is `O(h^2)` by
//! symmetry. No choice of weights on those points does better; a fit of order `p + 1` on a
//! support reaching one level further is `O(h^p)` there (`f'' + 11/12 Delta^2 f'''' + ...` in 1D).
//!
//! The fit minimises `sum_j W_j V_j (f_j - Theta(j) . F)^2` over the monomials
//! `Theta_beta = xi^beta / beta!`, `|beta| <= p + 1`, in the scaled coordinates
//! `xi = (x_j - x_c) / h` of the stencil: the normal equations `B F = T` with
//! `B = sum_j W_j V_j Theta(j) Theta(j)^T` (Eq. 2.5 with the test functions `W Theta_alpha`),
//! solved once per stencil by LU with partial pivoting on the row-equilibrated `B`, with the
//! same 1-norm condition estimate and limit as Eq. 2.5's.

use super::builder::{RowOut, Rows};
use super::stencil::{refuse_non_finite, worst_quality, Ctx, Failure, Solved};
use super::Derivative;
use super::ParticleReport;
use crate::kernel::Kernel;
use crate::moments::lu::{norm1, DenseLu};
use crate::neighbours::gather_row;

/// The highest order of the fit.
pub(crate) const FIT_ORDER_MAX: usize = crate::moments::basis::BASIS_ORDER_MAX;

/// The multi-indices `|beta| <= order` in `dim` dimensions, in the basis order of
/// [`crate::moments::multi_indices`].
pub(crate) fn monomials(dim: usize, order: usize) -> Vec<[u8; 3]> {
    crate::moments::multi_indices(dim, order)
}

/// A monomial `xi^beta / beta!` as the product it is evaluated by: `1 / beta!`, then the axes
/// of `beta` in increasing order, each repeated `beta_a` times.
#[derive(Clone, Copy)]
struct Monomial {
    inv_fact: f64,
    axes: [u8; FIT_ORDER_MAX],
    degree: usize,
}

/// The [`Monomial`]s of `basis` (`inv_fact[k] = 1 / beta_k!`).
fn products(basis: &[[u8; 3]], inv_fact: &[f64]) -> Vec<Monomial> {
    basis
        .iter()
        .zip(inv_fact)
        .map(|(m, &f)| {
            let mut axes = [0u8; FIT_ORDER_MAX];
            let mut degree = 0;
            for (a, &k) in m.iter().enumerate() {
                for _ in 0..k {
                    axes[degree] = a as u8;
                    degree += 1;
                }
            }
            Monomial {
                inv_fact: f,
                axes,
                degree,
            }
        })
        .collect()
}

/// `xi^beta / beta!` for each monomial: `1 / beta!` times the coordinates of its axes, in
/// increasing axis order, one after the other.
fn theta_row<const D: usize>(xi: &[f64; D], monomials: &[Monomial], out: &mut Vec<f64>) {
    out.clear();
    for m in monomials {
        let mut v = m.inv_fact;
        for &a in &m.axes[..m.degree] {
            v *= xi[a as usize];
        }
        out.push(v);
    }
}

/// The coefficients `c` with output `= c . F` over `basis`.
fn coefficients(d: Derivative, dim: usize, basis: &[[u8; 3]]) -> Vec<f64> {
    let mut c = vec![0.0; basis.len()];
    let mut set = |m: [u8; 3]| {
        let k = basis.iter().position(|b| *b == m).expect("in the basis");
        c[k] += 1.0;
    };
    let unit = |a: usize| {
        let mut m = [0u8; 3];
        m[a] = 1;
        m
    };
    match d.canonical() {
        Derivative::Partial(m) => set(m),
        Derivative::Value => set([0; 3]),
        Derivative::D(a) => set(unit(a)),
        Derivative::D2(a, b) => {
            let mut m = unit(a);
            m[b] += 1;
            set(m)
        }
        Derivative::Laplacian => {
            for a in 0..dim {
                let mut m = [0u8; 3];
                m[a] = 2;
                set(m)
            }
        }
    }
    c
}

/// The number of unknowns of the fit of `order` in `dim` dimensions, and the points it needs.
pub(crate) fn fit_size(dim: usize, order: usize) -> (usize, usize) {
    let n = monomials(dim, order).len();
    (n, (3 * n).div_ceil(2))
}

/// The normal equations of the fit over `cols`: `B` (full, symmetric), the monomial rows
/// `Theta(j)` one after the other, the weights `W_j V_j`, the scaled distances `|xi_j|`, and the
/// first moment of the support.
struct Assembled {
    b: Vec<f64>,
    rows: Vec<f64>,
    wv: Vec<f64>,
    rho: Vec<f64>,
    first_moment: f64,
}

fn assemble<K: Kernel + ?Sized, const D: usize>(
    ctx: &Ctx<'_, K, D>,
    xc: &[f64; D],
    hc: f64,
    cols: &[usize],
    basis: &[[u8; 3]],
) -> Assembled {
    let inv_fact: Vec<f64> = basis
        .iter()
        .map(|m| {
            m.iter()
                .map(|&k| (1..=k).map(f64::from).product::<f64>())
                .product::<f64>()
                .recip()
        })
        .collect();
    let monomials = products(basis, &inv_fact);
    let (n, nc) = (basis.len(), cols.len());
    let inv_h = 1.0 / hc;
    let inv_hd = inv_h.powi(D as i32);
    let mut rows: Vec<f64> = Vec::with_capacity(nc * n);
    let mut wv = Vec::with_capacity(nc);
    let mut rho = Vec::with_capacity(nc);
    let mut th = Vec::with_capacity(n);
    let mut b = vec![0.0; n * n];
    let (mut m0, mut m1) = (0.0, [0.0; D]);
    for &j in cols {
        let pj = &ctx.packed[j];
        let (xi, lambda) = ctx.scaled_offset(j, xc, hc, inv_h);
        let r = xi.iter().map(|x| x * x).sum::<f64>().sqrt();
        let wj = lambda.powi(D as i32) * ctx.kernel.w(lambda * r) * pj.v * inv_hd;
        theta_row(&xi, &monomials, &mut th);
        // B is symmetric: its upper triangle here, the lower one copied after the loop (row
        // slices, so that the update of each row is one vector loop).
        for r in 0..n {
            let pr = wj * th[r];
            for (bc, &tc) in b[r * n + r..(r + 1) * n].iter_mut().zip(&th[r..n]) {
                *bc += pr * tc;
            }
        }
        m0 += wj;
        for (m, x) in m1.iter_mut().zip(&xi) {
            *m += wj * x;
        }
        rows.extend_from_slice(&th);
        wv.push(wj);
        rho.push(r);
    }
    for r in 0..n {
        for c in 0..r {
            b[r * n + c] = b[c * n + r];
        }
    }
    Assembled {
        b,
        rows,
        wv,
        rho,
        first_moment: m1.iter().map(|m| m * m).sum::<f64>().sqrt() / m0,
    }
}

/// Solves the least-squares fit of `order` at the centre `xc` with smoothing length `hc` over
/// the points `cols`, for every request; the weights of request `k` go to
/// `w[k * cols.len()..(k + 1) * cols.len()]`. The quality is measured as Eq. 2.5's, against the
/// same lattice reference (the bound `q` with exponent `p + 1` of the build's order `p`, still a
/// bound for weights that reproduce one order more), and the moment residual over the fit's
/// whole basis. At least `1.5` times as many points as unknowns are required.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_fit<K: Kernel + ?Sized, const D: usize>(
    ctx: &Ctx<'_, K, D>,
    xc: &[f64; D],
    hc: f64,
    cols: &[usize],
    order: usize,
    p: usize,
    w: &mut [f64],
) -> Result<Solved, Failure> {
    let basis = monomials(D, order);
    let (n, needed) = fit_size(D, order);
    let nc = cols.len();
    if nc < needed {
        return Err(Failure::TooFew { needed });
    }
    let asm = assemble(ctx, xc, hc, cols, &basis);
    let (mut b, rows, wv, rho) = (asm.b, asm.rows, asm.wv, asm.rho);
    let mut rs = vec![1.0; n];
    for r in 0..n {
        let m = (0..n).map(|c| b[r * n + c].abs()).fold(0.0, f64::max);
        if m > 0.0 && m.is_finite() {
            rs[r] = 1.0 / m;
            for c in 0..n {
                b[r * n + c] *= rs[r];
            }
        }
    }
    let norm = norm1(&b, n, n);
    let lu = DenseLu::new(b, vec![0; n], n, n).ok_or(Failure::IllConditioned {
        condition: f64::INFINITY,
    })?;
    let condition = norm * lu.inverse_norm1_estimate();
    if !(condition.is_finite() && condition <= ctx.condition_limit) {
        return Err(Failure::IllConditioned { condition });
    }
    let (mut quality, mut residual) = (f64::NAN, 0.0f64);
    for (k, &d) in ctx.requests.iter().enumerate() {
        let c = coefficients(d, D, &basis);
        let mut z = c.clone();
        lu.solve_transposed(&mut z);
        let scale = 1.0 / hc.powi(d.degree() as i32);
        for (zr, s) in z.iter_mut().zip(&rs) {
            *zr *= s * scale;
        }
        let unscale = hc.powi(d.degree() as i32);
        let o = &mut w[k * nc..(k + 1) * nc];
        let mut q = 0.0;
        let mut moments = vec![0.0; n];
        for (jj, ow) in o.iter_mut().enumerate() {
            let t = &rows[jj * n..(jj + 1) * n];
            *ow = wv[jj] * z.iter().zip(t).map(|(a, b)| a * b).sum::<f64>();
            let wn = *ow * unscale;
            q += wn.abs() * rho[jj].powi(p as i32 + 1);
            for (m, tb) in moments.iter_mut().zip(t) {
                *m += wn * tb;
            }
        }
        for (m, cb) in moments.iter().zip(&c) {
            residual = residual.max((m - cb).abs());
        }
        quality = worst_quality(quality, q, ctx.reference.get(k));
    }
    refuse_non_finite(w)?;
    Ok(Solved {
        condition,
        quality,
        residual,
        first_moment: asm.first_moment,
        third_moment: f64::NAN,
        least_squares: true,
    })
}

impl<K: Kernel + ?Sized, const D: usize> Rows<'_, '_, K, D> {
    /// The boundary fit at row `i`, whose order-`p` stencil passed with the support grown `g`
    /// times and has the first and third moments `m`, `t3`: `None` unless the build asks for it
    /// ([`super::MomentSystem::BoundaryFit`], [`super::MomentSystem::TruncationFit`]) and a
    /// moment exceeds its threshold, or when no fit passes within the adaptive step's growth;
    /// else the report and the row's own columns, with the weights in `w`.
    pub(super) fn boundary_fit(
        &self,
        i: usize,
        g: f64,
        (m, t3): (f64, f64),
        w: &mut Vec<f64>,
    ) -> crate::error::Result<Option<RowOut>> {
        match self.ctx.system.fit_thresholds() {
            Some((tm, tt)) if m > tm || t3 > tt => Ok(self.fit_row(i, g, (m, t3), w)),
            _ => Ok(None),
        }
    }

    /// The fit of order `p + 1` at row `i` from the growth `g` on (see [`Self::boundary_fit`]),
    /// `None` at orders it does not serve or when no fit passes within the adaptive step's
    /// growth.
    pub(super) fn fit_row(
        &self,
        i: usize,
        g: f64,
        (m, t3): (f64, f64),
        w: &mut Vec<f64>,
    ) -> Option<RowOut> {
        let ctx = self.ctx;
        let p = self.order;
        if !(1..FIT_ORDER_MAX).contains(&p) {
            return None;
        }
        let (x, h0) = (&self.centres[i], self.centre_h[i]);
        let (step, max) = self
            .adaptive
            .map_or((2.0, 1.0), |a| (a.growth, a.max_growth));
        // The first growth whose support should hold the points the fit needs (the count
        // scales as the growth to the power D), to skip gathers that cannot pass.
        let (_, needed) = fit_size(D, p + 1);
        let count = self.pattern.row(i).len().max(1) as f64;
        let mut gf = g;
        while count * gf.powi(D as i32) < needed as f64 && gf * step <= max * (1.0 + 1e-12) {
            gf *= step;
        }
        let g_first = gf;
        let mut cols = Vec::new();
        let mut wf = Vec::new();
        while gf <= max * (1.0 + 1e-12) || gf == g_first {
            if gf == 1.0 {
                cols.clear();
                cols.extend_from_slice(self.pattern.row(i));
            } else {
                cols.clear();
                gather_row(
                    self.tree,
                    ctx.h,
                    self.h_max,
                    x,
                    h0 * gf,
                    self.support,
                    ctx.pair,
                    None,
                    &mut cols,
                );
            }
            wf.clear();
            wf.resize(ctx.requests.len() * cols.len(), 0.0);
            if let Ok(sv) = solve_fit(ctx, x, h0 * gf, &cols, p + 1, p, &mut wf)
                && (sv.quality.is_nan() || sv.quality <= self.quality_limit)
            {
                std::mem::swap(w, &mut wf);
                // The build's order, reproduced (one more is too); the moments are those of the
                // order-p solve that asked for the fit.
                let report = ParticleReport {
                    first_moment: m,
                    third_moment: t3,
                    least_squares: true,
                    ..ParticleReport::solved(&sv, cols.len(), p, h0, gf, false)
                };
                let own = (gf != 1.0).then_some(cols);
                return Some((report, own));
            }
            gf *= step;
        }
        None
    }
}
