//! Restarted GMRES(m) (Saad and Schultz, SIAM J. Sci. Stat. Comput. 7, 1986), right
//! preconditioned, on any [`KrylovSpace`]: modified Gram-Schmidt Arnoldi (one inner product per
//! basis vector, so one reduction each on a distributed space) and Givens rotations; one
//! operator application an iteration, `m + 1` stored basis vectors, a monotone residual within
//! each cycle.

use super::options::{check_inputs, check_stops};
use super::stops::stagnated;
use super::{residual, CsrSpace, KrylovError, KrylovOptions, KrylovSpace, KrylovStats};
use super::{Preconditioner, Result};
use crate::sparse::CsrMatrix;

/// Solves `A x = b` by right-preconditioned restarted GMRES(`opts.restart`), starting from the
/// `x` given and leaving the solution in it.
///
/// # Errors
/// Bad dimensions or options (`restart` must be at least 1); [`KrylovError::Breakdown`] if the
/// residual becomes non-finite; [`KrylovError::Stagnated`] when a full restart cycle ends
/// with the residual above [`KrylovOptions::stagnation_ratio`] times its start;
/// [`KrylovError::NotConverged`] at the iteration limit. After a `Stagnated` or
/// `NotConverged`, the last iterate stays in `x`.
pub fn gmres<P: Preconditioner + ?Sized>(
    a: &CsrMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check_inputs(a, b, x, opts)?;
    gmres_in(&mut CsrSpace(a), b, x, m, opts)
}

fn breakdown(iteration: usize, quantity: &'static str, value: f64) -> KrylovError {
    KrylovError::Breakdown {
        method: "GMRES",
        iteration,
        quantity,
        value,
    }
}

/// The Arnoldi basis, the Hessenberg matrix reduced by Givens rotations, and the rotated
/// right-hand side `g` of one cycle.
struct Cycle {
    basis: Vec<Vec<f64>>,
    /// Hessenberg columns, each of length `m + 1`.
    hess: Vec<Vec<f64>>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
}

/// GMRES on a [`KrylovSpace`] (the operator and inner product of one process, or of all ranks
/// with global reductions), as [`gmres`]; the inputs are not checked (`b` and `x` of the
/// space's length, the tolerances finite and non-negative) except `restart >= 1`.
///
/// # Errors
/// As [`gmres`].
pub fn gmres_in<S: KrylovSpace + ?Sized, P: Preconditioner + ?Sized>(
    space: &mut S,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    if opts.restart == 0 {
        return Err(KrylovError::BadOption {
            name: "restart",
            value: 0.0,
            why: "the Krylov dimension must be at least 1",
        });
    }
    check_stops(opts)?;
    let n = b.len();
    let mdim = opts.restart;
    let bnorm = space.norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut stats = KrylovStats {
        iterations: 0,
        matvecs: 0,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut r = vec![0.0; n];
    let mut cy = Cycle {
        basis: Vec::with_capacity(mdim + 1),
        hess: vec![vec![0.0; mdim + 1]; mdim],
        cs: vec![0.0; mdim],
        sn: vec![0.0; mdim],
        g: vec![0.0; mdim + 1],
    };
    let (mut z, mut w) = (vec![0.0; n], vec![0.0; n]);
    // The residual norm at the start of the last cycle, if that cycle ran its `m` iterations.
    let mut full_cycle_start: Option<f64> = None;
    loop {
        let beta = residual(space, b, x, &mut r);
        stats.matvecs += 1;
        if !beta.is_finite() {
            return Err(breakdown(stats.iterations, "residual norm", beta));
        }
        if beta <= tol {
            stats.residual_norm = beta;
            return Ok(stats);
        }
        if let Some(start) = full_cycle_start.take()
            && stagnated(opts, start, beta)
        {
            return Err(KrylovError::Stagnated {
                method: "GMRES",
                iteration: stats.iterations,
                residual: beta / bnorm.max(f64::MIN_POSITIVE),
                reduction: beta / start,
                limit: opts.stagnation_ratio,
            });
        }
        if stats.iterations >= opts.max_iter {
            return Err(KrylovError::NotConverged {
                iterations: stats.iterations,
                relative_residual: beta / bnorm.max(f64::MIN_POSITIVE),
                target: tol / bnorm.max(f64::MIN_POSITIVE),
            });
        }
        if stats.matvecs > 1 {
            stats.restarts += 1;
        }
        cy.basis.clear();
        cy.basis.push(r.iter().map(|v| v / beta).collect());
        cy.g.fill(0.0);
        cy.g[0] = beta;
        let mut k = 0;
        while k < mdim && stats.iterations < opts.max_iter {
            stats.iterations += 1;
            m.apply(&cy.basis[k], &mut z);
            space.apply(&z, &mut w);
            stats.matvecs += 1;
            stats.preconditioner_applications += 1;
            let hk1 = arnoldi_step(space, &mut cy, k, &mut w, stats.iterations)?;
            k += 1;
            let est = cy.g[k].abs();
            if est <= tol || hk1 == 0.0 {
                break;
            }
            cy.basis.push(w.iter().map(|v| v / hk1).collect());
        }
        if k == mdim {
            full_cycle_start = Some(beta);
        }
        update(&cy, k, &mut w);
        m.apply(&w, &mut z);
        stats.preconditioner_applications += 1;
        for (xi, zi) in x.iter_mut().zip(&z) {
            *xi += zi;
        }
    }
}

/// Orthogonalises `w = A M^{-1} v_k` against the basis (modified Gram-Schmidt) into the
/// Hessenberg column `k`, applies the previous rotations to it and makes the new one, which
/// rotates `g`; returns `h_{k+1,k} = ||w||` (the new basis vector is `w / h_{k+1,k}`).
fn arnoldi_step<S: KrylovSpace + ?Sized>(
    space: &mut S,
    cy: &mut Cycle,
    k: usize,
    w: &mut [f64],
    iteration: usize,
) -> Result<f64> {
    let Cycle {
        basis,
        hess,
        cs,
        sn,
        g,
    } = cy;
    let h = &mut hess[k];
    for (j, vj) in basis.iter().enumerate() {
        let hj = space.dot(w, vj);
        h[j] = hj;
        for (wi, vi) in w.iter_mut().zip(vj) {
            *wi -= hj * vi;
        }
    }
    let hk1 = space.norm(w);
    h[k + 1] = hk1;
    for j in 0..k {
        let t = cs[j] * h[j] + sn[j] * h[j + 1];
        h[j + 1] = -sn[j] * h[j] + cs[j] * h[j + 1];
        h[j] = t;
    }
    let d = h[k].hypot(h[k + 1]);
    if d == 0.0 || !d.is_finite() {
        return Err(breakdown(iteration, "Hessenberg column norm", d));
    }
    cs[k] = h[k] / d;
    sn[k] = h[k + 1] / d;
    h[k] = d;
    h[k + 1] = 0.0;
    g[k + 1] = -sn[k] * g[k];
    g[k] *= cs[k];
    Ok(hk1)
}

/// `w = V y` with `y = H^{-1} g` (upper triangular `k x k`): the cycle's correction before
/// the preconditioner.
fn update(cy: &Cycle, k: usize, w: &mut [f64]) {
    let mut y = cy.g[..k].to_vec();
    for i in (0..k).rev() {
        for j in i + 1..k {
            y[i] -= cy.hess[j][i] * y[j];
        }
        y[i] /= cy.hess[i][i];
    }
    w.fill(0.0);
    for (vj, yj) in cy.basis.iter().zip(&y) {
        for (wi, vi) in w.iter_mut().zip(vj) {
            *wi += yj * vi;
        }
    }
}
