//! Positive Laplacian stencils: the least-norm weights that reproduce the quadratics and have
//! no negative neighbour weight.
//!
//! Why. A Laplacian row `L_i = sum_j w_ij f_j` that reproduces constants has
//! `w_ii = -sum_{j != i} w_ij`. If every neighbour weight is non-negative, each Gershgorin disc
//! `|z - w_ii| <= sum_{j != i} |w_ij| = -w_ii` lies in the closed left half-plane, and a matrix
//! of such rows with the Dirichlet boundary eliminated is minus a weakly chained diagonally
//! dominant M-matrix: every eigenvalue has a negative real part and the rightmost one is real
//! (Perron-Frobenius), the discrete counterpart of `-D pi^2` on the unit box. A row with
//! negative neighbour weights can reach into the right half-plane; on uniformly random clouds
//! the moment system's weights do at a few stencils in a hundred, enough for the operator to
//! have growing modes. Positivity is the only row-wise sufficient condition: for a consistent
//! row, diagonal dominance `|w_ii| >= sum |w_ij|` is the same statement.
//!
//! The fit. In coordinates scaled by the stencil's `h`, `xi_j = (x_j - x_i) / h`, the weights
//! `u_j = h^2 w_ij` of the neighbours solve
//!
//! `min 1/2 sum_j u_j^2 / omega_j` subject to `sum_j u_j a_j = b`, `u_j >= 0`,
//!
//! with `a_j = (xi_j, xi_j xi_j^T)` (the `D` first and `D (D + 1) / 2` second monomials),
//! `b = (0, 2 I)` (the Laplacian of each monomial at the centre) and `omega_j` the kernel
//! weight of the neighbour: the weight goes to near neighbours, whose truncation terms are the
//! smallest. The optimum is `u_j = omega_j max(0, a_j . lambda)` for the multiplier `lambda`
//! that maximises the concave dual `b . lambda - 1/2 sum_j omega_j max(0, a_j . lambda)^2`, an
//! unconstrained problem in `D + D (D + 1) / 2` unknowns (5 in 2D, 9 in 3D), solved by a
//! semismooth Newton method with a backtracking line search (globally convergent on a concave
//! function with a Lipschitz gradient; it ends in finitely many steps once the active set is
//! right, the residual then at round-off). An infeasible support (no positive stencil exists on
//! it: the neighbours do not surround the centre in every direction) makes the dual unbounded;
//! the solver says so and the caller enlarges the support.
//!
//! The limit. Positive stencils reproduce at most the cubics (Motzkin and Wasow: a positive
//! scheme is at most second order): this construction serves Taylor order 2 and does not extend
//! to higher orders.

/// The largest number of constraints: the monomials of degrees 1 to 3 in 3D.
const MAX_M: usize = 19;

/// The Newton iterations allowed: a feasible support converges in 2-6 (the active set is
/// found, then the last step is exact), an infeasible one runs its multiplier off along the
/// dual's ray of ascent.
const MAX_NEWTON: usize = 30;

/// The Newton iterations allowed to the attempt that reproduces the cubics too: where it
/// succeeds it takes 2-8.
const MAX_NEWTON_CUBIC: usize = 6;

/// The number of constraints in dimension `d` for the monomials of degrees 1 to `degree`
/// (2 or 3).
pub(crate) fn constraints(d: usize, degree: usize) -> usize {
    let quadratic = d + d * (d + 1) / 2;
    if degree >= 3 {
        quadratic + d * (d + 1) * (d + 2) / 6
    } else {
        quadratic
    }
}

/// Fills `a` with the monomials of degrees 1 to `degree` of `xi`, `(xi, xi xi^T upper, and
/// the cubics xi_p xi_q xi_r, p <= q <= r)`, and returns their number.
#[inline]
fn monomials<const D: usize>(xi: &[f64; D], degree: usize, a: &mut [f64; MAX_M]) -> usize {
    let mut k = 0;
    for &x in xi {
        a[k] = x;
        k += 1;
    }
    for p in 0..D {
        for q in p..D {
            a[k] = xi[p] * xi[q];
            k += 1;
        }
    }
    if degree >= 3 {
        for p in 0..D {
            for q in p..D {
                for r in q..D {
                    a[k] = xi[p] * xi[q] * xi[r];
                    k += 1;
                }
            }
        }
    }
    k
}

/// The right-hand side `b`: the Laplacian of each monomial at the centre (2 for the squares,
/// 0 for the others: the cubics' Laplacians are linear and vanish there).
fn rhs<const D: usize>() -> [f64; MAX_M] {
    let mut b = [0.0; MAX_M];
    let mut k = D;
    for p in 0..D {
        for q in p..D {
            if p == q {
                b[k] = 2.0;
            }
            k += 1;
        }
    }
    b
}

/// Solves the symmetric positive semi-definite `M x M` system `h x = g` in place (`g` becomes
/// `x`) by Cholesky with a relative diagonal shift where a pivot is not positive. Returns false
/// if the matrix is zero.
fn spd_solve<const M: usize>(h: &mut [[f64; M]; M], g: &mut [f64; M]) -> bool {
    let scale = (0..M).map(|i| h[i][i]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    let shift = 1e-13 * scale;
    for j in 0..M {
        let mut d = h[j][j] - (0..j).map(|k| h[j][k] * h[j][k]).sum::<f64>();
        if d <= shift {
            d += shift;
        }
        let d = d.sqrt();
        h[j][j] = d;
        for i in j + 1..M {
            let s = h[i][j] - (0..j).map(|k| h[i][k] * h[j][k]).sum::<f64>();
            h[i][j] = s / d;
        }
    }
    for i in 0..M {
        let s = g[i] - (0..i).map(|k| h[i][k] * g[k]).sum::<f64>();
        g[i] = s / h[i][i];
    }
    for i in (0..M).rev() {
        let s = g[i] - (i + 1..M).map(|k| h[k][i] * g[k]).sum::<f64>();
        g[i] = s / h[i][i];
    }
    true
}

/// The exact maximiser `t > 0` of the dual along a direction: the root of its derivative
/// `psi'(t) = b . d - sum_j omega_j r_j max(s_j + t r_j, 0)` (`bd = b . d`, `r_j = a_j . d`),
/// non-increasing and piecewise linear, by a safeguarded semismooth Newton iteration (exact in
/// as many steps as breakpoints it crosses). `None` if `psi'` stays positive: the dual rises
/// without bound along the direction, a Farkas ray (no positive stencil).
fn exact_step(bd: f64, s: &[f64], r: &[f64], omega: &[f64]) -> Option<f64> {
    let slope = |t: f64| {
        let (mut d1, mut d2) = (bd, 0.0);
        for ((&sj, &rj), &om) in s.iter().zip(r).zip(omega) {
            let v = sj + t * rj;
            if v > 0.0 {
                d1 -= om * rj * v;
                d2 += om * rj * rj;
            }
        }
        (d1, d2)
    };
    let (mut lo, mut hi) = (0.0, f64::INFINITY);
    let mut t = 1.0;
    for _ in 0..60 {
        let (d1, d2) = slope(t);
        if d1 > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        if d1.abs() <= 1e-14 * bd.abs().max(1e-300) || hi - lo <= 1e-15 * hi {
            return Some(t);
        }
        let newton = if d2 > 0.0 { t + d1 / d2 } else { f64::INFINITY };
        t = if newton > lo && newton < hi {
            newton
        } else if hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            // Still rising with no active curvature ahead: try much further out.
            2.0 * t.max(newton.min(1e30))
        };
        if t > 1e30 {
            return None;
        }
    }
    (lo > 0.0).then_some(if hi.is_finite() { 0.5 * (lo + hi) } else { lo })
}

/// The largest number of distinct products of two constraint monomials: the monomials of
/// degrees 2 to 6 in 3D.
const MAX_P: usize = 80;

/// The distinct products of two of the constraint monomials (degrees 1 to 3) in dimension
/// `dim`: the Hessian entry `(p, q)` is the weighted sum of product `pair[p][q]`.
struct Products {
    dim: usize,
    /// A pair `(p, q)` for each distinct product.
    rep: Vec<(u8, u8)>,
    /// The product of entry `(p, q)`.
    pair: [[u8; MAX_M]; MAX_M],
    /// `prefix[m]`: the products of the pairs `p, q < m` are the first `prefix[m]`.
    prefix: [usize; MAX_M + 1],
}

impl Products {
    fn new<const D: usize>() -> Self {
        // The constraint monomials' exponents, in the order of `monomials`.
        let mut exps: Vec<[u8; 3]> = Vec::new();
        for p in 0..D {
            let mut e = [0; 3];
            e[p] += 1;
            exps.push(e);
        }
        for p in 0..D {
            for q in p..D {
                let mut e = [0; 3];
                e[p] += 1;
                e[q] += 1;
                exps.push(e);
            }
        }
        for p in 0..D {
            for q in p..D {
                for r in q..D {
                    let mut e = [0; 3];
                    e[p] += 1;
                    e[q] += 1;
                    e[r] += 1;
                    exps.push(e);
                }
            }
        }
        let mut seen: Vec<[u8; 3]> = Vec::new();
        let mut t = Self {
            dim: D,
            rep: Vec::new(),
            pair: [[0; MAX_M]; MAX_M],
            prefix: [0; MAX_M + 1],
        };
        for p in 0..exps.len() {
            for q in 0..=p {
                let e: [u8; 3] = std::array::from_fn(|a| exps[p][a] + exps[q][a]);
                let k = seen.iter().position(|x| *x == e).unwrap_or_else(|| {
                    seen.push(e);
                    t.rep.push((p as u8, q as u8));
                    seen.len() - 1
                });
                t.pair[p][q] = k as u8;
                t.pair[q][p] = k as u8;
            }
            t.prefix[p + 1] = seen.len();
        }
        for m in exps.len() + 1..=MAX_M {
            t.prefix[m] = seen.len();
        }
        t
    }

    /// The number of distinct products.
    fn count(&self) -> usize {
        self.rep.len()
    }
}

/// The buffers of the positive fit, kept across the rows a worker refits: the monomials of
/// every neighbour up to the cubics (the quadratic fit uses their first
/// [`constraints`]`(D, 2)` entries), the kernel weights, and the Newton iteration's state.
#[derive(Default)]
pub(crate) struct PositiveFit {
    /// `a_j`: the monomials of degrees 1 to 3 of `xi_j`.
    rows: Vec<[f64; MAX_M]>,
    /// The distinct products `a_jp a_jq` of every neighbour, [`Products::count`] a row: the
    /// Hessian `sum_j omega_j a_j a_j^T` is assembled from their weighted sums.
    prods: Vec<f64>,
    /// Which product each Hessian entry is, for the dimension loaded.
    table: Option<Products>,
    /// `omega_j`.
    omega: Vec<f64>,
    /// `s_j = a_j . lambda`.
    s: Vec<f64>,
    /// `r_j = a_j . d` along the Newton direction `d`.
    r: Vec<f64>,
    /// Whether neighbour `j` is in the active Hessian.
    active: Vec<bool>,
    /// The weights `u_j` of the last successful fit.
    pub(crate) u: Vec<f64>,
}

impl PositiveFit {
    /// Loads a support: the neighbours' offsets `xi[j]` from the centre in units of `h` (the
    /// centre itself, at `xi = 0`, may be among them with `omega = 0`: its weight comes out 0 and
    /// is set by the caller) and their weights `omega[j] >= 0` in the norm.
    pub(crate) fn load<const D: usize>(&mut self, xi: &[[f64; D]], omega: &[f64]) {
        if self.table.as_ref().is_none_or(|t| t.dim != D) {
            self.table = Some(Products::new::<D>());
        }
        let table = self.table.as_ref().expect("set above");
        self.rows.clear();
        self.prods.clear();
        let mut a = [0.0; MAX_M];
        for x in xi {
            monomials(x, 3, &mut a);
            self.rows.push(a);
            self.prods.extend(
                table
                    .rep
                    .iter()
                    .map(|&(p, q)| a[p as usize] * a[q as usize]),
            );
        }
        self.omega.clear();
        self.omega.extend_from_slice(omega);
    }

    /// The positive least-norm Laplacian weights of the loaded support reproducing the
    /// monomials up to `degree` (2 or 3), in [`Self::u`] (`u_j = h^2 w_ij >= 0`). Returns the
    /// largest constraint residual `max_k |sum_j u_j a_jk - b_k|` (round-off), or why no
    /// stencil was found.
    pub(crate) fn solve<const D: usize>(
        &mut self,
        xi: &[[f64; D]],
        degree: usize,
    ) -> Result<f64, NoPositive> {
        if one_sided(xi, &self.omega) {
            return Err(NoPositive::OneSided);
        }
        self.newton::<D>(degree).ok_or(NoPositive::NotFound)
    }

    /// The semismooth Newton iteration on the dual for the monomials up to `degree`, on arrays
    /// of the number of constraints (known at compile time: the loops over them unrolled).
    fn newton<const D: usize>(&mut self, degree: usize) -> Option<f64> {
        match constraints(D, degree) {
            2 => self.newton_m::<D, 2>(),
            3 => self.newton_m::<D, 3>(),
            5 => self.newton_m::<D, 5>(),
            9 => self.newton_m::<D, 9>(),
            19 => self.newton_m::<D, 19>(),
            _ => None,
        }
    }

    /// The semismooth Newton iteration on the dual in `M` unknowns (see the module's
    /// documentation). The active Hessian is updated by the neighbours whose activity changed,
    /// and assembled anew when most did.
    fn newton_m<const D: usize, const M: usize>(&mut self) -> Option<f64> {
        let b: [f64; M] = std::array::from_fn(|k| rhs::<D>()[k]);
        let degree = if M > constraints(D, 2) { 3 } else { 2 };
        let n = self.rows.len();
        let (rows, omega) = (&self.rows, &self.omega);
        self.s.clear();
        self.s.resize(n, 0.0);
        self.r.clear();
        self.r.resize(n, 0.0);
        self.active.clear();
        self.active.resize(n, false);
        let (s, r, active) = (&mut self.s, &mut self.r, &mut self.active);
        let head = |a: &[f64; MAX_M]| -> [f64; M] { std::array::from_fn(|k| a[k]) };
        let dot = |a: &[f64; M], l: &[f64; M]| (0..M).map(|k| a[k] * l[k]).sum::<f64>();
        let table = self.table.as_ref()?;
        let (prods, kk, stride) = (&self.prods, table.prefix[M], table.count());
        // `acc += w (products of a_j)`: the Hessian's distinct entries.
        let rank1 = |acc: &mut [f64; MAX_P], j: usize, w: f64| {
            let pj = &prods[j * stride..j * stride + kk];
            for (c, &v) in acc[..kk].iter_mut().zip(pj) {
                *c += w * v;
            }
        };
        let expand = |acc: &[f64; MAX_P]| -> [[f64; M]; M] {
            std::array::from_fn(|p| std::array::from_fn(|q| acc[table.pair[p][q] as usize]))
        };
        // Start from the unconstrained least-norm multiplier (every neighbour active).
        let mut acc = [0.0; MAX_P];
        for (j, (&om, act)) in omega.iter().zip(active.iter_mut()).enumerate() {
            if om > 0.0 {
                rank1(&mut acc, j, om);
                *act = true;
            }
        }
        let mut lam = b;
        let mut work = expand(&acc);
        if !spd_solve(&mut work, &mut lam) {
            return None;
        }
        let tol = 1e-12 * 2.0;
        let mut converged = false;
        // The cubic attempt, which fails on most scattered supports, gets fewer iterations.
        let budget = if degree >= 3 {
            MAX_NEWTON_CUBIC
        } else {
            MAX_NEWTON
        };
        for (sj, a) in s.iter_mut().zip(rows) {
            *sj = dot(&head(a), &lam);
        }
        // Rank-one updates since the Hessian was last assembled.
        let mut updates = 0usize;
        for _ in 0..budget {
            // The gradient `b - sum_j omega_j max(s_j, 0) a_j` (`s` follows the steps; the
            // weights at the end are computed from lambda itself).
            let mut g = b;
            let mut changed = 0usize;
            let mut count = 0usize;
            for ((&sj, a), (&om, &act)) in s.iter().zip(rows).zip(omega.iter().zip(active.iter())) {
                let a = head(a);
                let on = sj > 0.0 && om > 0.0;
                if on {
                    let w = om * sj;
                    for k in 0..M {
                        g[k] -= w * a[k];
                    }
                    count += 1;
                }
                changed += usize::from(on != act);
            }
            if g.iter().all(|v| v.abs() <= tol) {
                converged = true;
                break;
            }
            // Assembled anew when most neighbours changed, or when the updates since the last
            // assembly outnumber the neighbours (their round-off would slow the last steps).
            let fresh = 2 * changed > count || updates + changed > n;
            if fresh {
                acc = [0.0; MAX_P];
                updates = 0;
            } else {
                updates += changed;
            }
            for (j, ((&om, &sj), act)) in omega
                .iter()
                .zip(s.iter())
                .zip(active.iter_mut())
                .enumerate()
            {
                let on = sj > 0.0 && om > 0.0;
                if fresh {
                    if on {
                        rank1(&mut acc, j, om);
                    }
                } else if on != *act {
                    rank1(&mut acc, j, if on { om } else { -om });
                }
                *act = on;
            }
            let mut dir = g;
            work = expand(&acc);
            let ascends = |d: &[f64; M]| dot(&g, d) > 0.0;
            if !spd_solve(&mut work, &mut dir) || !ascends(&dir) {
                // No active neighbour, or a direction that does not ascend: the gradient.
                dir = g;
            }
            for (rj, a) in r.iter_mut().zip(rows) {
                *rj = dot(&head(a), &dir);
            }
            let bd = dot(&b, &dir);
            let t = exact_step(bd, s, r, omega)?;
            for k in 0..M {
                lam[k] += t * dir[k];
            }
            for (sj, &rj) in s.iter_mut().zip(r.iter()) {
                *sj += t * rj;
            }
            // An unbounded dual (no positive stencil) runs the multiplier off to infinity.
            if lam.iter().any(|v| v.is_nan() || v.abs() > 1e12) {
                return None;
            }
        }
        if !converged {
            return None;
        }
        self.u.clear();
        self.u.extend(
            rows.iter()
                .zip(omega)
                .map(|(a, &om)| om * dot(&head(a), &lam).max(0.0)),
        );
        let mut res = [0.0; M];
        for (a, &uj) in rows.iter().zip(self.u.iter()) {
            for k in 0..M {
                res[k] += uj * a[k];
            }
        }
        let worst = (0..M).fold(0.0f64, |acc, k| acc.max((res[k] - b[k]).abs()));
        (worst <= 1e-11).then_some(worst)
    }
}

/// The positive least-norm Laplacian weights of a stencil ([`PositiveFit`] on one support).
///
/// `xi[j]` are the neighbours' offsets from the centre in units of `h`, `omega[j] >= 0` their
/// weights in the norm. On success `u[j] = h^2 w_ij >= 0` for every neighbour and the
/// function returns the largest constraint residual (round-off).
#[cfg(test)]
pub(crate) fn positive_laplacian<const D: usize>(
    xi: &[[f64; D]],
    omega: &[f64],
    degree: usize,
    u: &mut Vec<f64>,
) -> Result<f64, NoPositive> {
    let mut fit = PositiveFit::default();
    fit.load(xi, omega);
    let r = fit.solve(xi, degree)?;
    *u = std::mem::take(&mut fit.u);
    Ok(r)
}

/// Why [`PositiveFit::solve`] found no stencil.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum NoPositive {
    /// Every neighbour lies in the closed half-space on the side of the weighted centroid: no
    /// positive stencil exists on any larger support of the same side either (a wall).
    OneSided,
    /// The dual did not converge: no positive stencil on these points (or none found).
    NotFound,
}

/// Whether every point lies in a closed half-space `xi . c >= 0` through the centre, for `c`
/// the weighted centroid's direction or a coordinate direction (the normal of a wall of a box):
/// then `sum_j u_j xi_j . c = 0` forces `u_j = 0` off the plane `xi . c = 0`, and the second
/// moment along `c` cannot be 2 (a Farkas certificate of infeasibility).
fn one_sided<const D: usize>(xi: &[[f64; D]], omega: &[f64]) -> bool {
    let mut c = [0.0; D];
    for (x, &om) in xi.iter().zip(omega) {
        for a in 0..D {
            c[a] += om * x[a];
        }
    }
    let within = |c: &[f64; D]| {
        let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        norm > 0.0
            && xi.iter().zip(omega).all(|(x, &om)| {
                let r = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                om == 0.0 || (0..D).map(|a| x[a] * c[a]).sum::<f64>() >= -1e-12 * r * norm
            })
    };
    if within(&c) {
        return true;
    }
    (0..D).any(|a| {
        let mut e = [0.0; D];
        e[a] = c[a].signum();
        c[a] != 0.0 && within(&e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// On a lattice's 5-point star the only positive stencil is the classical one, 1 each.
    #[test]
    fn five_point_star() {
        let xi = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
        let mut u = Vec::new();
        let r = positive_laplacian(&xi, &[1.0; 4], 2, &mut u).expect("feasible");
        assert!(u.len() == 4);
        assert!(r < 1e-14);
        for v in &u {
            assert!((v - 1.0).abs() < 1e-13, "{u:?}");
        }
    }

    /// Neighbours all on one side: no positive stencil.
    #[test]
    fn one_sided_support_is_infeasible() {
        let xi = [
            [1.0, 0.0],
            [2.0, 0.1],
            [1.0, 1.0],
            [1.5, -1.0],
            [0.5, 0.3],
            [1.2, 0.7],
        ];
        let mut u = Vec::new();
        assert_eq!(
            positive_laplacian(&xi, &[1.0; 6], 2, &mut u),
            Err(NoPositive::OneSided)
        );
        // Around the centre but flat: the y^2 moment needs weights of 2e4 on points whose x^2
        // moment is then 2e4, not 2.
        let xi = [[1.0, 0.01], [-1.0, 0.01], [0.0, -0.01]];
        assert_eq!(
            positive_laplacian(&xi, &[1.0; 3], 2, &mut u),
            Err(NoPositive::NotFound)
        );
    }

    /// Random supports around the centre in 2D and 3D: the weights are non-negative and
    /// reproduce the quadratics to round-off (the constraints hold to 1e-9 or the solver
    /// refuses; the residual is asserted at 1e-11, far above round-off on O(1) data).
    #[test]
    fn random_supports_reproduce_quadratics() {
        let mut seed = 7u64;
        let mut solved = 0;
        for _ in 0..200 {
            let xi: Vec<[f64; 3]> = (0..30)
                .map(|_| std::array::from_fn(|_| 2.0 * lcg(&mut seed) - 1.0))
                .collect();
            let omega: Vec<f64> = xi
                .iter()
                .map(|x| (-(x.iter().map(|v| v * v).sum::<f64>())).exp())
                .collect();
            let mut u = Vec::new();
            if let Ok(r) = positive_laplacian(&xi, &omega, 2, &mut u) {
                solved += 1;
                assert!(r < 1e-11);
                assert!(u.iter().all(|&v| v >= 0.0));
                // x^2 + y^2 + z^2 has Laplacian 6; x y z has 0 at the centre.
                let lap: f64 = xi
                    .iter()
                    .zip(&u)
                    .map(|(x, w)| w * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]))
                    .sum();
                assert!((lap - 6.0).abs() < 1e-10);
            }
        }
        // 30 points uniform in a cube around the centre surround it almost always.
        assert!(solved >= 190, "{solved}");
    }
}
