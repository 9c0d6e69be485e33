//! BiCGSTAB and restarted GMRES on a [`DistMatrix`]: the recurrences of [`crate::krylov`], each
//! inner product and norm one all-reduce, each mat-vec one halo exchange, and a right
//! preconditioner applied on each rank's diagonal block without communication (block Jacobi:
//! diagonal or ILU(0) blocks).
//!
//! Every scalar that steers the iteration (step lengths, breakdown tests, convergence tests) is
//! a reduced value, so all ranks take the same branches. The result depends on the number of
//! ranks through the order of the reductions' sums and the preconditioner's blocks only: the
//! solutions agree to the solver tolerance, not bit for bit.

use super::{agree, sum_f64, DistMatrix, DistributedError, Result};
use crate::krylov::{Ilu0, Jacobi, KrylovError, KrylovOptions, KrylovStats, Preconditioner};
use mpi::traits::*;

/// A per-rank preconditioner on the rank's diagonal block.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum BlockPreconditioner {
    /// None.
    Identity,
    /// The inverse diagonal.
    Jacobi(Jacobi),
    /// ILU(0) of the owned rows over the owned columns (block Jacobi with ILU(0) blocks).
    Ilu0(Ilu0),
}

impl BlockPreconditioner {
    /// Jacobi on the diagonal of `a`. Collective.
    ///
    /// # Errors
    /// A missing or zero diagonal entry (the row named by global index), on any rank.
    pub fn jacobi<C: Communicator>(comm: &C, a: &DistMatrix) -> Result<Self> {
        let r = Jacobi::new(&a.diagonal_block()).map_err(|e| global_row(e, a));
        agree(comm, "the Jacobi preconditioner", r).map(Self::Jacobi)
    }
    /// ILU(0) of the diagonal block of `a`. Collective.
    ///
    /// # Errors
    /// A missing diagonal entry or a zero pivot (the row named by global index), on any rank.
    pub fn ilu0<C: Communicator>(comm: &C, a: &DistMatrix) -> Result<Self> {
        let r = Ilu0::new(&a.diagonal_block()).map_err(|e| global_row(e, a));
        agree(comm, "the block ILU(0) preconditioner", r).map(Self::Ilu0)
    }
    /// By name: `none`, `jacobi` or `ilu0`. Collective.
    ///
    /// # Errors
    /// An unknown name, or the errors of the preconditioner's set-up.
    pub fn by_name<C: Communicator>(comm: &C, name: &str, a: &DistMatrix) -> Result<Self> {
        match name {
            "none" => Ok(Self::Identity),
            "jacobi" => Self::jacobi(comm, a),
            "ilu0" => Self::ilu0(comm, a),
            _ => Err(DistributedError::Krylov(KrylovError::BadOption {
                name: "preconditioner (none, jacobi or ilu0)",
                value: f64::NAN,
                why: "unknown name",
            })),
        }
    }
}

impl Preconditioner for BlockPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        match self {
            Self::Identity => z.copy_from_slice(r),
            Self::Jacobi(m) => m.apply(r, z),
            Self::Ilu0(m) => m.apply(r, z),
        }
    }
}

fn global_row(e: KrylovError, a: &DistMatrix) -> KrylovError {
    match e {
        KrylovError::MissingDiagonal { row } => KrylovError::MissingDiagonal { row: a.rows()[row] },
        KrylovError::ZeroPivot { row, value } => KrylovError::ZeroPivot {
            row: a.rows()[row],
            value,
        },
        e => e,
    }
}

/// The operations of a solve: global inner products and distributed mat-vecs.
struct Ops<'a, C: Communicator> {
    comm: &'a C,
    a: &'a DistMatrix,
    work: Vec<f64>,
}

impl<C: Communicator> Ops<'_, C> {
    fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        sum_f64(self.comm, x.iter().zip(y).map(|(a, b)| a * b).sum())
    }
    fn norm(&self, x: &[f64]) -> f64 {
        self.dot(x, x).sqrt()
    }
    fn mul(&mut self, x: &[f64], y: &mut [f64]) {
        self.a.apply_with(self.comm, x, y, &mut self.work);
    }
    /// `r = b - A x`; returns `||r||`.
    fn residual(&mut self, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
        self.mul(x, r);
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        self.norm(r)
    }
}

fn check<C: Communicator>(
    comm: &C,
    a: &DistMatrix,
    b: &[f64],
    x: &[f64],
    opts: &KrylovOptions,
) -> Result<()> {
    let mut r = Ok(());
    for (what, len) in [("right-hand side", b.len()), ("initial guess", x.len())] {
        if len != a.len() {
            r = Err(KrylovError::DimensionMismatch {
                what,
                expected: a.len(),
                found: len,
            });
        }
    }
    for (name, v) in [("rtol", opts.rtol), ("atol", opts.atol)] {
        if !(v >= 0.0 && v.is_finite()) {
            r = Err(KrylovError::BadOption {
                name,
                value: v,
                why: "must be a finite number >= 0",
            });
        }
    }
    agree(comm, "the Krylov solver's input check", r)
}

fn not_converged(iterations: usize, rn: f64, tol: f64, bnorm: f64) -> DistributedError {
    DistributedError::Krylov(KrylovError::NotConverged {
        iterations,
        relative_residual: rn / bnorm.max(f64::MIN_POSITIVE),
        target: tol / bnorm.max(f64::MIN_POSITIVE),
    })
}

/// Solves `A x = b` by right-preconditioned BiCGSTAB, `b` and `x` holding the owned unknowns,
/// as [`crate::krylov::bicgstab`]. Collective.
///
/// # Errors
/// As [`crate::krylov::bicgstab`], on every rank alike.
pub fn bicgstab<C: Communicator, P: Preconditioner + ?Sized>(
    comm: &C,
    a: &DistMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check(comm, a, b, x, opts)?;
    let mut o = Ops {
        comm,
        a,
        work: Vec::new(),
    };
    let n = b.len();
    let bnorm = o.norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut st = KrylovStats {
        iterations: 0,
        matvecs: 1,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut r = vec![0.0; n];
    let mut rnorm = o.residual(b, x, &mut r);
    if rnorm <= tol {
        st.residual_norm = rnorm;
        return Ok(st);
    }
    let (mut r0, mut p, mut v) = (r.clone(), vec![0.0; n], vec![0.0; n]);
    let (mut phat, mut s, mut shat, mut t) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut fresh = true;
    let breakdown = |iteration, quantity, value| {
        DistributedError::Krylov(KrylovError::Breakdown {
            method: "BiCGSTAB",
            iteration,
            quantity,
            value,
        })
    };
    while st.iterations < opts.max_iter {
        st.iterations += 1;
        let it = st.iterations;
        let rho_new = o.dot(&r0, &r);
        // Whether r already holds the true residual when restarting.
        let mut r_is_true = false;
        let mut restart = !(rho_new != 0.0 && rho_new.is_finite());
        if restart && fresh {
            return Err(breakdown(it, "rho = (r0, r)", rho_new));
        }
        if !restart {
            let beta = (rho_new / rho) * (alpha / omega);
            for i in 0..n {
                p[i] = r[i] + beta * (p[i] - omega * v[i]);
            }
            m.apply(&p, &mut phat);
            o.mul(&phat, &mut v);
            st.matvecs += 1;
            st.preconditioner_applications += 1;
            let r0v = o.dot(&r0, &v);
            restart = !(r0v != 0.0 && r0v.is_finite());
            if restart && fresh {
                return Err(breakdown(it, "(r0, v)", r0v));
            }
            if !restart {
                alpha = rho_new / r0v;
                for i in 0..n {
                    s[i] = r[i] - alpha * v[i];
                }
                if o.norm(&s) <= tol {
                    for i in 0..n {
                        x[i] += alpha * phat[i];
                    }
                    rnorm = o.residual(b, x, &mut r);
                    st.matvecs += 1;
                    if rnorm <= tol {
                        st.residual_norm = rnorm;
                        return Ok(st);
                    }
                    r_is_true = true;
                } else {
                    m.apply(&s, &mut shat);
                    o.mul(&shat, &mut t);
                    st.matvecs += 1;
                    st.preconditioner_applications += 1;
                    let tt = o.dot(&t, &t);
                    omega = if tt > 0.0 { o.dot(&t, &s) / tt } else { 0.0 };
                    for i in 0..n {
                        x[i] += alpha * phat[i] + omega * shat[i];
                        r[i] = s[i] - omega * t[i];
                    }
                    rnorm = o.norm(&r);
                    rho = rho_new;
                    let was_fresh = fresh;
                    fresh = false;
                    if !rnorm.is_finite() {
                        return Err(breakdown(it, "residual norm", rnorm));
                    }
                    if rnorm <= tol {
                        let true_norm = o.residual(b, x, &mut r);
                        st.matvecs += 1;
                        if true_norm <= tol {
                            st.residual_norm = true_norm;
                            return Ok(st);
                        }
                        (restart, r_is_true) = (true, true);
                    } else if omega == 0.0 {
                        if was_fresh {
                            return Err(breakdown(it, "omega", omega));
                        }
                        restart = true;
                    }
                    if !restart {
                        continue;
                    }
                }
            }
        }
        // Restart from the true residual.
        if !r_is_true {
            o.residual(b, x, &mut r);
            st.matvecs += 1;
        }
        st.restarts += 1;
        r0.copy_from_slice(&r);
        p.fill(0.0);
        v.fill(0.0);
        (rho, alpha, omega, fresh) = (1.0, 1.0, 1.0, true);
    }
    let rn = o.residual(b, x, &mut r);
    Err(not_converged(st.iterations, rn, tol, bnorm))
}

/// Solves `A x = b` by right-preconditioned restarted GMRES(`opts.restart`), modified
/// Gram-Schmidt (one all-reduce per basis vector), as [`crate::krylov::gmres`]. Collective.
///
/// # Errors
/// As [`crate::krylov::gmres`], on every rank alike.
pub fn gmres<C: Communicator, P: Preconditioner + ?Sized>(
    comm: &C,
    a: &DistMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check(comm, a, b, x, opts)?;
    if opts.restart == 0 {
        return Err(DistributedError::Krylov(KrylovError::BadOption {
            name: "restart",
            value: 0.0,
            why: "the Krylov dimension must be at least 1",
        }));
    }
    let mut o = Ops {
        comm,
        a,
        work: Vec::new(),
    };
    let (n, mdim) = (b.len(), opts.restart);
    let bnorm = o.norm(b);
    let tol = (opts.rtol * bnorm).max(opts.atol);
    let mut st = KrylovStats {
        iterations: 0,
        matvecs: 0,
        preconditioner_applications: 0,
        residual_norm: 0.0,
        rhs_norm: bnorm,
        restarts: 0,
    };
    let mut r = vec![0.0; n];
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(mdim + 1);
    let mut hess = vec![vec![0.0; mdim + 1]; mdim];
    let (mut cs, mut sn, mut g) = (vec![0.0; mdim], vec![0.0; mdim], vec![0.0; mdim + 1]);
    let (mut z, mut w) = (vec![0.0; n], vec![0.0; n]);
    let breakdown = |iteration, quantity, value| {
        DistributedError::Krylov(KrylovError::Breakdown {
            method: "GMRES",
            iteration,
            quantity,
            value,
        })
    };
    loop {
        let beta = o.residual(b, x, &mut r);
        st.matvecs += 1;
        if !beta.is_finite() {
            return Err(breakdown(st.iterations, "residual norm", beta));
        }
        if beta <= tol {
            st.residual_norm = beta;
            return Ok(st);
        }
        if st.iterations >= opts.max_iter {
            return Err(not_converged(st.iterations, beta, tol, bnorm));
        }
        if st.matvecs > 1 {
            st.restarts += 1;
        }
        basis.clear();
        basis.push(r.iter().map(|v| v / beta).collect());
        g.fill(0.0);
        g[0] = beta;
        let mut k = 0;
        while k < mdim && st.iterations < opts.max_iter {
            st.iterations += 1;
            m.apply(&basis[k], &mut z);
            o.mul(&z, &mut w);
            st.matvecs += 1;
            st.preconditioner_applications += 1;
            let h = &mut hess[k];
            for (j, vj) in basis.iter().enumerate() {
                let hj = o.dot(&w, vj);
                h[j] = hj;
                for (wi, vi) in w.iter_mut().zip(vj) {
                    *wi -= hj * vi;
                }
            }
            let hk1 = o.norm(&w);
            h[k + 1] = hk1;
            for j in 0..k {
                let t = cs[j] * h[j] + sn[j] * h[j + 1];
                h[j + 1] = -sn[j] * h[j] + cs[j] * h[j + 1];
                h[j] = t;
            }
            let d = h[k].hypot(h[k + 1]);
            if d == 0.0 || !d.is_finite() {
                return Err(breakdown(st.iterations, "Hessenberg column norm", d));
            }
            cs[k] = h[k] / d;
            sn[k] = h[k + 1] / d;
            h[k] = d;
            h[k + 1] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k += 1;
            if g[k].abs() <= tol || hk1 == 0.0 {
                break;
            }
            basis.push(w.iter().map(|v| v / hk1).collect());
        }
        // y = H^{-1} g, x += M^{-1} (V y).
        let mut y = g[..k].to_vec();
        for i in (0..k).rev() {
            for j in i + 1..k {
                y[i] -= hess[j][i] * y[j];
            }
            y[i] /= hess[i][i];
        }
        w.fill(0.0);
        for (vj, yj) in basis.iter().zip(&y) {
            for (wi, vi) in w.iter_mut().zip(vj) {
                *wi += yj * vi;
            }
        }
        m.apply(&w, &mut z);
        st.preconditioner_applications += 1;
        for (xi, zi) in x.iter_mut().zip(&z) {
            *xi += zi;
        }
    }
}
