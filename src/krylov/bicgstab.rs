//! BiCGSTAB (van der Vorst, SIAM J. Sci. Stat. Comput. 13, 1992), right preconditioned, on any
//! [`KrylovSpace`]: two operator applications, two preconditioner applications and four inner
//! products or norms an iteration, eight vectors of memory.
//!
//! The recurrence residual is checked against the true residual when it claims convergence; if
//! they disagree, or a scalar of the recurrence vanishes, the method restarts from the true
//! residual (twice in a row is a breakdown). Every branch is taken on a value of
//! [`KrylovSpace::dot`], so a distributed space takes the same branches on every rank.

use super::options::{check_inputs, check_stops};
use super::stops::DivergenceWatch;
use super::{residual, CsrSpace, KrylovError, KrylovOptions, KrylovSpace, KrylovStats};
use super::{Preconditioner, Result};
use crate::sparse::CsrMatrix;

/// Solves `A x = b` by right-preconditioned BiCGSTAB, starting from the `x` given and leaving
/// the solution in it.
///
/// # Errors
/// Bad dimensions or options; [`KrylovError::Breakdown`] when `rho`, `(r0, v)` or `omega`
/// vanishes twice in a row (once is answered by a restart from the true residual);
/// [`KrylovError::Diverged`] when the residual first exceeds
/// [`KrylovOptions::divergence_factor`] times the initial one at iteration `k` and the solve
/// has not converged by iteration `2 k`;
/// [`KrylovError::NotConverged`] at the iteration limit. After a `Diverged` or
/// `NotConverged`, the last iterate stays in `x`.
pub fn bicgstab<P: Preconditioner + ?Sized>(
    a: &CsrMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check_inputs(a, b, x, opts)?;
    bicgstab_in(&mut CsrSpace(a), b, x, m, opts)
}

/// The eight vectors of the recurrence.
struct Vectors {
    r: Vec<f64>,
    r0: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    phat: Vec<f64>,
    s: Vec<f64>,
    shat: Vec<f64>,
    t: Vec<f64>,
}

/// The scalars of the recurrence, and whether it has just (re)started from the true residual.
struct Scalars {
    rho: f64,
    alpha: f64,
    omega: f64,
    fresh: bool,
}

impl Scalars {
    const FRESH: Scalars = Scalars {
        rho: 1.0,
        alpha: 1.0,
        omega: 1.0,
        fresh: true,
    };
}

/// What an iteration ended in.
enum Outcome {
    /// Go on; the recurrence residual's norm (possibly not finite).
    Continue(f64),
    /// The true residual norm met the tolerance.
    Converged(f64),
    /// Restart from the true residual, recomputing it first unless `r` already holds it.
    Restart { recompute: bool },
}

fn breakdown(iteration: usize, quantity: &'static str, value: f64) -> KrylovError {
    KrylovError::Breakdown {
        method: "BiCGSTAB",
        iteration,
        quantity,
        value,
    }
}

/// BiCGSTAB on a [`KrylovSpace`] (the operator and inner product of one process, or of all
/// ranks with global reductions), as [`bicgstab`]; the inputs are not checked (`b` and `x` of
/// the space's length, the tolerances finite and non-negative).
///
/// # Errors
/// As [`bicgstab`].
pub fn bicgstab_in<S: KrylovSpace + ?Sized, P: Preconditioner + ?Sized>(
    space: &mut S,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check_stops(opts)?;
    let n = b.len();
    let bnorm = space.norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut stats = KrylovStats {
        iterations: 0,
        matvecs: 1,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut w = Vectors {
        r: vec![0.0; n],
        r0: vec![0.0; n],
        p: vec![0.0; n],
        v: vec![0.0; n],
        phat: vec![0.0; n],
        s: vec![0.0; n],
        shat: vec![0.0; n],
        t: vec![0.0; n],
    };
    let rnorm = residual(space, b, x, &mut w.r);
    if rnorm <= tol {
        stats.residual_norm = rnorm;
        return Ok(stats);
    }
    w.r0.copy_from_slice(&w.r);
    let mut watch = DivergenceWatch::new(opts, rnorm);
    let mut c = Scalars::FRESH;
    while stats.iterations < opts.max_iter {
        stats.iterations += 1;
        let it = stats.iterations;
        match iteration(space, b, x, m, &mut w, &mut c, tol, &mut stats)? {
            Outcome::Continue(rn) => {
                if let Some(k) = watch.diverged(it, rn) {
                    let true_norm = residual(space, b, x, &mut w.r);
                    return Err(watch.error("BiCGSTAB", it, k, true_norm));
                }
                if !rn.is_finite() {
                    return Err(breakdown(it, "residual norm", rn));
                }
            }
            Outcome::Converged(norm) => {
                stats.residual_norm = norm;
                return Ok(stats);
            }
            Outcome::Restart { recompute } => {
                let rn = if recompute {
                    stats.matvecs += 1;
                    residual(space, b, x, &mut w.r)
                } else {
                    space.norm(&w.r)
                };
                if let Some(k) = watch.diverged(it, rn) {
                    return Err(watch.error("BiCGSTAB", it, k, rn));
                }
                stats.restarts += 1;
                w.r0.copy_from_slice(&w.r);
                w.p.fill(0.0);
                w.v.fill(0.0);
                c = Scalars::FRESH;
            }
        }
    }
    let rn = residual(space, b, x, &mut w.r);
    Err(KrylovError::NotConverged {
        iterations: stats.iterations,
        relative_residual: rn / bnorm.max(f64::MIN_POSITIVE),
        target: tol / bnorm.max(f64::MIN_POSITIVE),
    })
}

/// One iteration (number `stats.iterations`) of the recurrence.
#[allow(clippy::too_many_arguments)]
fn iteration<S: KrylovSpace + ?Sized, P: Preconditioner + ?Sized>(
    space: &mut S,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    w: &mut Vectors,
    c: &mut Scalars,
    tol: f64,
    stats: &mut KrylovStats,
) -> Result<Outcome> {
    let (n, it) = (b.len(), stats.iterations);
    let rho_new = space.dot(&w.r0, &w.r);
    if rho_new == 0.0 || !rho_new.is_finite() {
        if c.fresh {
            return Err(breakdown(it, "rho = (r0, r)", rho_new));
        }
        return Ok(Outcome::Restart { recompute: true });
    }
    let beta = (rho_new / c.rho) * (c.alpha / c.omega);
    for i in 0..n {
        w.p[i] = w.r[i] + beta * (w.p[i] - c.omega * w.v[i]);
    }
    m.apply(&w.p, &mut w.phat);
    space.apply(&w.phat, &mut w.v);
    stats.matvecs += 1;
    stats.preconditioner_applications += 1;
    let r0v = space.dot(&w.r0, &w.v);
    if r0v == 0.0 || !r0v.is_finite() {
        if c.fresh {
            return Err(breakdown(it, "(r0, v)", r0v));
        }
        return Ok(Outcome::Restart { recompute: true });
    }
    c.alpha = rho_new / r0v;
    for i in 0..n {
        w.s[i] = w.r[i] - c.alpha * w.v[i];
    }
    if space.norm(&w.s) <= tol {
        for i in 0..n {
            x[i] += c.alpha * w.phat[i];
        }
        // Check against the true residual before declaring convergence.
        let rnorm = residual(space, b, x, &mut w.r);
        stats.matvecs += 1;
        if rnorm <= tol {
            return Ok(Outcome::Converged(rnorm));
        }
        return Ok(Outcome::Restart { recompute: false });
    }
    m.apply(&w.s, &mut w.shat);
    space.apply(&w.shat, &mut w.t);
    stats.matvecs += 1;
    stats.preconditioner_applications += 1;
    let tt = space.dot(&w.t, &w.t);
    c.omega = if tt > 0.0 {
        space.dot(&w.t, &w.s) / tt
    } else {
        0.0
    };
    for i in 0..n {
        x[i] += c.alpha * w.phat[i] + c.omega * w.shat[i];
        w.r[i] = w.s[i] - c.omega * w.t[i];
    }
    let rnorm = space.norm(&w.r);
    c.rho = rho_new;
    let was_fresh = c.fresh;
    c.fresh = false;
    if !rnorm.is_finite() {
        // The caller tells a divergence from a breakdown.
        return Ok(Outcome::Continue(rnorm));
    }
    if rnorm <= tol {
        // Check against the true residual before declaring convergence.
        let true_norm = residual(space, b, x, &mut w.r);
        stats.matvecs += 1;
        if true_norm <= tol {
            return Ok(Outcome::Converged(true_norm));
        }
        Ok(Outcome::Restart { recompute: false })
    } else if c.omega == 0.0 {
        // t is orthogonal to s: the stabilising step did nothing.
        if was_fresh {
            return Err(breakdown(it, "omega", c.omega));
        }
        Ok(Outcome::Restart { recompute: true })
    } else {
        Ok(Outcome::Continue(rnorm))
    }
}
