//! The MSPH moment system of Eqs. 2.5-2.10, one particle at a time.
//!
//! For particle `i`, the Taylor expansion of order `p` (Eq. 2.1) multiplied by the kernel and its
//! derivatives up to order `p` (Eqs. 2.2-2.4) and summed over the neighbours `j` gives the square
//! system `B F = T` (Eq. 2.5) with
//!
//! `B_{alpha beta} = sum_j Phi_alpha(j) Theta_beta(j) V_j`, `T_alpha = sum_j f_j Phi_alpha(j) V_j`,
//!
//! `Phi_alpha = d^alpha W_ij` (Eq. 2.7) and `Theta_beta = (x_j - x_i)^beta / beta!` (Eq. 2.8), over
//! the multi-indices `|alpha|, |beta| <= p`: `n = C(p + D, D)` unknowns (order 0 is the
//! Shepard-normalised SPH value, order 1 CSPM, order 2 MSPH; in 3D at order 2 the ten unknowns
//! of Eq. 2.9). Orders 0-2 have the unrolled rows of this module; every order has the general
//! rows of `moments::basis`, which owns the basis and its order. The factorisation is
//! `moments::lu`'s.
//!
//! Since `F = B^{-1} T` is linear in the `f_j`, every requested derivative `c . F` (a row of the
//! Hessian, the Laplacian, ...) is a weighted sum `sum_j w_j f_j` with
//! `w_j = (B^{-T} c) . Phi(j) V_j`: one LU factorisation of `B` per particle and one
//! transposed solve per requested output.
//!
//! The system is assembled in local coordinates scaled by the particle's smoothing length,
//! `xi = (x_j - x_i) / h_i`, with volumes `V_j / h_i^D` and the kernel `h_i^D W`; its rows are
//! then equilibrated (each divided by its largest entry). Both are exact similarity-free
//! rescalings of Eq. 2.5 (row scalings leave `F` unchanged, the column scaling multiplies
//! `F_beta` by `h_i^{|beta|}`), so the condition number, and the nondimensional weights
//! `h_i^{|beta|} w_j`, do not depend on the length scale or the origin.

use crate::kernel::Kernel;

pub(crate) mod basis;
pub(crate) mod lu;

pub use basis::{basis_index, multi_indices, system_size};

/// The mixed second-order terms `(a, b)`, `a < b`, in basis order: `xy, yz, xz` (those with
/// `b < D` in `D` dimensions). The one place the order of the cross terms is written down: the
/// kernel rows, the Taylor rows and the output coefficients all read it from here.
pub const CROSS_TERMS: [(usize, usize); 3] = [(0, 1), (1, 2), (0, 2)];

/// The cross terms present in `dim` dimensions, in basis order.
pub fn cross_terms(dim: usize) -> impl Iterator<Item = (usize, usize)> {
    CROSS_TERMS.into_iter().filter(move |&(_, b)| b < dim)
}

/// The position in the basis of [`multi_indices`] of the multi-index with `alpha_a = 1` (first
/// derivatives, `a < dim`): `1 + a`.
pub fn first_index(a: usize) -> usize {
    1 + a
}

/// The position in the basis of [`multi_indices`] of `d^2 / dx_a dx_b` (`a, b < dim`, either
/// order): `1 + dim + a` on the diagonal, `1 + 2 dim + k` for the `k`-th of [`cross_terms`].
pub fn second_index(dim: usize, a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    if a == b {
        return 1 + dim + a;
    }
    let k = cross_terms(dim)
        .position(|p| p == (a, b))
        .expect("axes below the dimension");
    1 + 2 * dim + k
}

/// `Phi_alpha(j)` for all `alpha` of the basis, for the scaled offset `xi` and `lambda = h_i / h_ij`:
/// the derivatives of `lambda^D w(lambda |xi|)` with respect to `xi` (see [`Kernel`]).
#[inline]
pub(crate) fn kernel_row<K: Kernel + ?Sized, const D: usize, const N: usize>(
    kernel: &K,
    xi: &[f64; D],
    lambda: f64,
    order: usize,
    out: &mut [f64; N],
) {
    let rho2: f64 = xi.iter().map(|v| v * v).sum();
    let rho = rho2.sqrt();
    let q = lambda * rho;
    let scale = lambda.powi(D as i32);
    // At order 2 the kernel gives its three values in one call (one exponential for the
    // Gaussian), the same values as the separate calls.
    let (w, g, d2w) = if order >= 2 {
        kernel.w_dw_over_q_d2w(q)
    } else {
        (kernel.w(q), 0.0, 0.0)
    };
    out[0] = scale * w;
    if order == 0 {
        return;
    }
    let g = if order == 1 { kernel.dw_over_q(q) } else { g };
    let l2 = lambda * lambda;
    for a in 0..D {
        out[1 + a] = scale * l2 * g * xi[a];
    }
    if order == 1 {
        return;
    }
    let t = if rho2 > 0.0 { (d2w - g) / rho2 } else { 0.0 };
    let c = scale * l2;
    let mut k = 1 + D;
    for xa in xi {
        out[k] = c * (g + t * xa * xa);
        k += 1;
    }
    for (a, b) in cross_terms(D) {
        out[k] = c * t * xi[a] * xi[b];
        k += 1;
    }
}

/// `Theta_beta(j) = xi^beta / beta!` for the basis of [`multi_indices`].
#[inline]
pub(crate) fn taylor_row<const D: usize, const N: usize>(
    xi: &[f64; D],
    order: usize,
    out: &mut [f64; N],
) {
    out[0] = 1.0;
    if order == 0 {
        return;
    }
    out[1..(D + 1)].copy_from_slice(&xi[..D]);
    if order == 1 {
        return;
    }
    let mut k = 1 + D;
    for xa in xi {
        out[k] = 0.5 * xa * xa;
        k += 1;
    }
    for (a, b) in cross_terms(D) {
        out[k] = xi[a] * xi[b];
        k += 1;
    }
}

/// `B += phi theta^T` on the leading `n x n` block, unrolled for the system sizes that occur
/// (1, 2, 3, 4, 6, 10 at orders 0-2; 15, 20, 21, 28, 35 at orders 3-6).
#[inline(always)]
pub(crate) fn rank1_update<const N: usize>(
    b: &mut [[f64; N]; N],
    phi: &[f64; N],
    theta: &[f64; N],
    n: usize,
) {
    #[inline(always)]
    fn fixed<const M: usize, const N: usize>(
        b: &mut [[f64; N]; N],
        phi: &[f64; N],
        theta: &[f64; N],
    ) {
        for r in 0..M {
            let pr = phi[r];
            let row = &mut b[r][..M];
            for (bc, tc) in row.iter_mut().zip(&theta[..M]) {
                *bc += pr * tc;
            }
        }
    }
    match n {
        1 => fixed::<1, N>(b, phi, theta),
        2 => fixed::<2, N>(b, phi, theta),
        3 => fixed::<3, N>(b, phi, theta),
        4 => fixed::<4, N>(b, phi, theta),
        6 => fixed::<6, N>(b, phi, theta),
        10 => fixed::<10, N>(b, phi, theta),
        15 => fixed::<15, N>(b, phi, theta),
        20 => fixed::<20, N>(b, phi, theta),
        21 => fixed::<21, N>(b, phi, theta),
        28 => fixed::<28, N>(b, phi, theta),
        35 => fixed::<35, N>(b, phi, theta),
        _ => {
            for r in 0..n {
                let pr = phi[r];
                for c in 0..n {
                    b[r][c] += pr * theta[c];
                }
            }
        }
    }
}

/// `sum_{r < m} z_r p_r`, summed in index order, unrolled for the system sizes that occur.
#[inline(always)]
pub(crate) fn dot_prefix<const N: usize>(z: &[f64; N], p: &[f64; N], m: usize) -> f64 {
    #[inline(always)]
    fn fixed<const M: usize, const N: usize>(z: &[f64; N], p: &[f64; N]) -> f64 {
        let mut s = 0.0;
        for r in 0..M {
            s += z[r] * p[r];
        }
        s
    }
    match m {
        1 => fixed::<1, N>(z, p),
        2 => fixed::<2, N>(z, p),
        3 => fixed::<3, N>(z, p),
        4 => fixed::<4, N>(z, p),
        6 => fixed::<6, N>(z, p),
        10 => fixed::<10, N>(z, p),
        15 => fixed::<15, N>(z, p),
        20 => fixed::<20, N>(z, p),
        21 => fixed::<21, N>(z, p),
        28 => fixed::<28, N>(z, p),
        35 => fixed::<35, N>(z, p),
        _ => {
            let mut s = 0.0;
            for r in 0..m {
                s += z[r] * p[r];
            }
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_agree_with_the_multi_indices() {
        for d in 1..=3 {
            let m = multi_indices(d, 2);
            for a in 0..d {
                let mut e = [0u8; 3];
                e[a] = 1;
                assert_eq!(m[first_index(a)], e);
                for b in 0..d {
                    let mut e = [0u8; 3];
                    e[a] += 1;
                    e[b] += 1;
                    assert_eq!(m[second_index(d, a, b)], e);
                }
            }
        }
    }
}
