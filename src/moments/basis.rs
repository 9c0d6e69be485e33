//! The Taylor basis of any order: the multi-indices `|alpha| <= p` in `D = 1, 2, 3` dimensions,
//! their order, the monomials `Theta_beta = xi^beta / beta!` (Eq. 2.8) and the kernel rows
//! `Phi_alpha = d^alpha W` (Eq. 2.7) in the scaled coordinates `xi = (x_j - x_i) / h_i`.
//!
//! Order. By degree; degrees 0-2 as Eq. 2.9 writes them (`1; x, y, z; xx, yy, zz, xy, yz,
//! xz`); each degree `k >= 3` as the non-decreasing sequences of `k` axes in lexicographic order
//! (in 3D at degree 3: `xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz`). The basis has
//! `C(p + D, D)` members.
//!
//! Kernel rows. For a radial kernel `W(xi) = lambda^D w(lambda |xi|)` write `s = |xi|^2 / 2` and
//! `G_k = (d/ds)^k W = lambda^{D + 2k} w_k(lambda |xi|)`, with the kernel's radial derivatives
//! `w_k = (q^{-1} d/dq)^k w` ([`crate::kernel::Kernel::radial_derivatives`]). Since `s` is a sum
//! of one term per axis, Faa di Bruno's formula factors over the axes:
//!
//! `d^alpha W = sum_{2 beta <= alpha} G_{|alpha| - |beta|} prod_a alpha_a! / (beta_a! (alpha_a -
//! 2 beta_a)! 2^{beta_a}) xi_a^{alpha_a - 2 beta_a}`
//!
//! (at order 2: `d_a W = G_1 xi_a`, `d_aa W = G_1 + G_2 xi_a^2`, `d_ab W = G_2 xi_a xi_b`).

/// The multi-indices `|alpha| <= order` in `dim` dimensions, in the basis order (see the
/// module's documentation).
pub fn multi_indices(dim: usize, order: usize) -> Vec<[u8; 3]> {
    let mut out = vec![[0, 0, 0]];
    if order >= 1 {
        for a in 0..dim {
            let mut m = [0; 3];
            m[a] = 1;
            out.push(m);
        }
    }
    if order >= 2 {
        for a in 0..dim {
            let mut m = [0; 3];
            m[a] = 2;
            out.push(m);
        }
        for (a, b) in super::cross_terms(dim) {
            let mut m = [0; 3];
            m[a] = 1;
            m[b] = 1;
            out.push(m);
        }
    }
    for k in 3..=order {
        push_degree(dim, k, 0, [0; 3], &mut out);
    }
    out
}

/// The multi-indices of degree `left` more than `m`, whose axes are at least `from`, in
/// lexicographic order of their axis sequences.
fn push_degree(dim: usize, left: usize, from: usize, m: [u8; 3], out: &mut Vec<[u8; 3]>) {
    if left == 0 {
        out.push(m);
        return;
    }
    for a in from..dim {
        let mut n = m;
        n[a] += 1;
        push_degree(dim, left - 1, a, n, out);
    }
}

/// Number of unknowns of the order-`order` system in `dim` dimensions: `C(order + dim, dim)`.
pub fn system_size(dim: usize, order: usize) -> usize {
    (1..=dim).fold(1, |acc, k| acc * (order + k) / k)
}

/// The position of the multi-index `m` in the basis of `dim` dimensions (`None` beyond `dim`).
pub fn basis_index(dim: usize, m: [u8; 3]) -> Option<usize> {
    if m[dim..].iter().any(|&k| k > 0) {
        return None;
    }
    let degree: usize = m.iter().map(|&k| k as usize).sum();
    multi_indices(dim, degree).iter().position(|b| *b == m)
}

/// `1 / beta!` for each multi-index.
pub(crate) fn inverse_factorials(basis: &[[u8; 3]]) -> Vec<f64> {
    basis
        .iter()
        .map(|m| {
            m.iter()
                .map(|&k| (1..=k).map(f64::from).product::<f64>())
                .product::<f64>()
                .recip()
        })
        .collect()
}

/// The basis of one order in `D` dimensions, with what its rows need precomputed: the
/// multi-indices, `1 / beta!`, and the terms of Faa di Bruno's formula of each `d^alpha W`.
#[derive(Clone, Debug)]
pub(crate) struct Basis {
    pub(crate) order: usize,
    pub(crate) indices: Vec<[u8; 3]>,
    inv_fact: Vec<f64>,
    /// Per multi-index, its terms `(k, c, e)`: `c G_k xi^e`.
    terms: Vec<Vec<(usize, f64, [u8; 3])>>,
}

impl Basis {
    /// The order-`order` basis in `dim` dimensions.
    pub(crate) fn new(dim: usize, order: usize) -> Self {
        let indices = multi_indices(dim, order);
        let inv_fact = inverse_factorials(&indices);
        let fact = |k: u8| (1..=k).map(f64::from).product::<f64>();
        let terms = indices
            .iter()
            .map(|alpha| {
                let mut t = Vec::new();
                let total: usize = alpha.iter().map(|&k| k as usize).sum();
                for b0 in 0..=alpha[0] / 2 {
                    for b1 in 0..=alpha[1] / 2 {
                        for b2 in 0..=alpha[2] / 2 {
                            let beta = [b0, b1, b2];
                            let mut c = 1.0;
                            let mut e = [0u8; 3];
                            for a in 0..3 {
                                let (al, be) = (alpha[a], beta[a]);
                                e[a] = al - 2 * be;
                                c *= fact(al)
                                    / (fact(be) * fact(al - 2 * be) * 2f64.powi(be.into()));
                            }
                            let nb = (b0 + b1 + b2) as usize;
                            t.push((total - nb, c, e));
                        }
                    }
                }
                t
            })
            .collect();
        Self {
            order,
            indices,
            inv_fact,
            terms,
        }
    }

    /// The number of unknowns.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.indices.len()
    }

    /// `xi_a^e` for `e <= order`, axis by axis.
    #[inline]
    fn powers<const D: usize>(&self, xi: &[f64; D], pw: &mut [[f64; 16]; 3]) {
        for (a, x) in xi.iter().enumerate() {
            pw[a][0] = 1.0;
            for e in 1..=self.order {
                pw[a][e] = pw[a][e - 1] * x;
            }
        }
    }

    /// `Theta_beta(xi) = xi^beta / beta!` for the whole basis into `out`.
    #[inline]
    pub(crate) fn taylor_row<const D: usize>(&self, xi: &[f64; D], out: &mut [f64]) {
        let mut pw = [[1.0; 16]; 3];
        self.powers(xi, &mut pw);
        for ((o, m), f) in out.iter_mut().zip(&self.indices).zip(&self.inv_fact) {
            *o = f * pw[0][m[0] as usize] * pw[1][m[1] as usize] * pw[2][m[2] as usize];
        }
    }

    /// `Phi_alpha(xi) = d^alpha [lambda^D w(lambda |xi|)]` for the whole basis into `out`, from
    /// the radial derivatives `wk[k] = w_k(lambda |xi|)`, `k <= order`.
    #[inline]
    pub(crate) fn kernel_row<const D: usize>(
        &self,
        xi: &[f64; D],
        lambda: f64,
        wk: &[f64],
        out: &mut [f64],
    ) {
        let mut pw = [[1.0; 16]; 3];
        self.powers(xi, &mut pw);
        let mut g = [0.0; 16];
        let l2 = lambda * lambda;
        let mut s = lambda.powi(D as i32);
        for (gk, w) in g.iter_mut().zip(wk) {
            *gk = s * w;
            s *= l2;
        }
        for (o, terms) in out.iter_mut().zip(&self.terms) {
            *o = terms
                .iter()
                .map(|&(k, c, e)| {
                    c * g[k] * pw[0][e[0] as usize] * pw[1][e[1] as usize] * pw[2][e[2] as usize]
                })
                .sum();
        }
    }
}

/// The largest order of the general basis rows (their power tables hold 16 entries per axis).
pub(crate) const BASIS_ORDER_MAX: usize = 15;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_order() {
        for d in 1..=3 {
            for p in 0..=8 {
                let m = multi_indices(d, p);
                assert_eq!(m.len(), system_size(d, p), "{d} {p}");
                // Distinct, of nondecreasing degree, within the dimension.
                let deg = |m: &[u8; 3]| m.iter().map(|&k| k as usize).sum::<usize>();
                assert!(m.windows(2).all(|w| deg(&w[0]) <= deg(&w[1])));
                for (k, x) in m.iter().enumerate() {
                    assert_eq!(basis_index(d, *x), Some(k));
                }
            }
        }
        assert_eq!(system_size(3, 4), 35);
        assert_eq!(system_size(2, 6), 28);
    }

    #[test]
    fn kernel_row_differentiates_a_gaussian() {
        // W = exp(-|xi|^2) = exp(-2 s): G_k = (-2)^k W. Check d^alpha W against central
        // differences of the lower row (step 1e-5: truncation 1e-10, round-off 1e-11 / 1e-5).
        let b = Basis::new(2, 4);
        let row = |x: &[f64; 2]| {
            let w = (-(x[0] * x[0] + x[1] * x[1])).exp();
            let wk: Vec<f64> = (0..=4).map(|k| (-2f64).powi(k) * w).collect();
            let mut o = vec![0.0; b.len()];
            b.kernel_row(x, 1.0, &wk, &mut o);
            o
        };
        let x = [0.3, -0.7];
        let r = row(&x);
        let e = 1e-5;
        for (k, m) in b.indices.iter().enumerate() {
            for a in 0..2 {
                let mut up = *m;
                up[a] += 1;
                let Some(ku) = basis_index(2, up).filter(|&ku| ku < b.len()) else {
                    continue;
                };
                let (mut xp, mut xm) = (x, x);
                xp[a] += e;
                xm[a] -= e;
                let fd = (row(&xp)[k] - row(&xm)[k]) / (2.0 * e);
                assert!((fd - r[ku]).abs() < 1e-6 * (1.0 + r[ku].abs()), "{m:?} {a}");
            }
        }
    }
}
