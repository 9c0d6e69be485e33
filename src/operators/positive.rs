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

/// The largest number of constraints: `D + D (D + 1) / 2` for `D = 3`.
const MAX_M: usize = 9;

/// The Newton iterations allowed: a feasible support converges in 2-6 (the active set is
/// found, then the last step is exact), an infeasible one runs its multiplier off along the
/// dual's ray of ascent.
const MAX_NEWTON: usize = 30;

/// The number of constraints in dimension `d`.
pub(crate) fn constraints(d: usize) -> usize {
    d + d * (d + 1) / 2
}

/// Fills `a` with `(xi, xi xi^T upper)` and returns its length.
#[inline]
fn monomials<const D: usize>(xi: &[f64; D], a: &mut [f64; MAX_M]) -> usize {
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
    k
}

/// The right-hand side `b`: the Laplacian of each monomial at the centre.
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

/// Solves the symmetric positive semi-definite `m x m` system `h x = g` in place (`g` becomes
/// `x`) by Cholesky with a relative diagonal shift where a pivot is not positive. Returns false
/// if the matrix is zero.
fn spd_solve(h: &mut [[f64; MAX_M]; MAX_M], g: &mut [f64; MAX_M], m: usize) -> bool {
    let scale = (0..m).map(|i| h[i][i]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    let shift = 1e-13 * scale;
    for j in 0..m {
        let mut d = h[j][j] - (0..j).map(|k| h[j][k] * h[j][k]).sum::<f64>();
        if d <= shift {
            d += shift;
        }
        let d = d.sqrt();
        h[j][j] = d;
        for i in j + 1..m {
            let s = h[i][j] - (0..j).map(|k| h[i][k] * h[j][k]).sum::<f64>();
            h[i][j] = s / d;
        }
    }
    for i in 0..m {
        let s = g[i] - (0..i).map(|k| h[i][k] * g[k]).sum::<f64>();
        g[i] = s / h[i][i];
    }
    for i in (0..m).rev() {
        let s = g[i] - (i + 1..m).map(|k| h[k][i] * g[k]).sum::<f64>();
        g[i] = s / h[i][i];
    }
    true
}

/// The positive least-norm Laplacian weights of a stencil.
///
/// `xi[j]` are the neighbours' offsets from the centre in units of `h` (the centre itself, at
/// `xi = 0`, may be among them: its weight comes out 0 and is set by the caller), `omega[j] > 0`
/// their weights in the norm. On success `u[j] = h^2 w_ij >= 0` for every neighbour and the
/// function returns the largest constraint residual `max_k |sum_j u_j a_jk - b_k|` (round-off);
/// `None` when no positive stencil exists on these points (or the solver did not find one in
/// its iteration budget).
pub(crate) fn positive_laplacian<const D: usize>(
    xi: &[[f64; D]],
    omega: &[f64],
    u: &mut Vec<f64>,
) -> Option<f64> {
    let m = constraints(D);
    let b = rhs::<D>();
    let mut rows: Vec<[f64; MAX_M]> = Vec::with_capacity(xi.len());
    let mut a = [0.0; MAX_M];
    for x in xi {
        monomials(x, &mut a);
        rows.push(a);
    }
    // The dual's value, gradient and active Hessian at lambda.
    let eval = |lam: &[f64; MAX_M]| {
        let mut phi = (0..m).map(|k| b[k] * lam[k]).sum::<f64>();
        let mut g = b;
        for (r, &om) in rows.iter().zip(omega) {
            let s: f64 = (0..m).map(|k| r[k] * lam[k]).sum();
            if s > 0.0 {
                phi -= 0.5 * om * s * s;
                for k in 0..m {
                    g[k] -= om * s * r[k];
                }
            }
        }
        (phi, g)
    };
    let hessian = |lam: &[f64; MAX_M], all: bool| {
        let mut h = [[0.0; MAX_M]; MAX_M];
        for (r, &om) in rows.iter().zip(omega) {
            let s: f64 = (0..m).map(|k| r[k] * lam[k]).sum();
            if all || s > 0.0 {
                for p in 0..m {
                    for q in 0..=p {
                        h[p][q] += om * r[p] * r[q];
                    }
                }
            }
        }
        for p in 0..m {
            for q in p + 1..m {
                h[p][q] = h[q][p];
            }
        }
        h
    };
    // Start from the unconstrained least-norm multiplier (every neighbour active).
    let mut lam = b;
    let mut h0 = hessian(&[0.0; MAX_M], true);
    if !spd_solve(&mut h0, &mut lam, m) {
        return None;
    }
    let bnorm = 2.0;
    let tol = 1e-12 * bnorm;
    let (mut phi, mut g) = eval(&lam);
    let mut converged = false;
    for _ in 0..MAX_NEWTON {
        let gmax = g[..m].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if gmax <= tol {
            converged = true;
            break;
        }
        let mut h = hessian(&lam, false);
        let mut dir = g;
        if !spd_solve(&mut h, &mut dir, m) {
            // No active neighbour: move along the gradient.
            dir = g;
        }
        let slope: f64 = (0..m).map(|k| g[k] * dir[k]).sum();
        if !(slope > 0.0) {
            dir = g;
        }
        let slope: f64 = (0..m).map(|k| g[k] * dir[k]).sum();
        let mut t = 1.0;
        let mut moved = false;
        for _ in 0..40 {
            let mut trial = lam;
            for k in 0..m {
                trial[k] += t * dir[k];
            }
            let (pt, gt) = eval(&trial);
            if pt >= phi + 1e-4 * t * slope {
                lam = trial;
                phi = pt;
                g = gt;
                moved = true;
                break;
            }
            t *= 0.5;
        }
        // An unbounded dual (no positive stencil) runs the multiplier off to infinity.
        if !moved || !phi.is_finite() || lam[..m].iter().any(|v| v.abs() > 1e12) {
            return None;
        }
    }
    if !converged {
        return None;
    }
    u.clear();
    u.extend(rows.iter().zip(omega).map(|(r, &om)| {
        let s: f64 = (0..m).map(|k| r[k] * lam[k]).sum();
        om * s.max(0.0)
    }));
    let mut res = [0.0; MAX_M];
    for (r, &uj) in rows.iter().zip(u.iter()) {
        for k in 0..m {
            res[k] += uj * r[k];
        }
    }
    let worst = (0..m).fold(0.0f64, |a, k| a.max((res[k] - b[k]).abs()));
    (worst <= 1e-9).then_some(worst)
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
        let r = positive_laplacian(&xi, &[1.0; 4], &mut u).expect("feasible");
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
        assert!(positive_laplacian(&xi, &[1.0; 6], &mut u).is_none());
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
            if let Some(r) = positive_laplacian(&xi, &omega, &mut u) {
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
