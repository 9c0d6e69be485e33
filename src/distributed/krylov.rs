//! BiCGSTAB and restarted GMRES on a [`DistMatrix`]: the recurrences of [`crate::krylov`] (the
//! same code, on a [`KrylovSpace`] of the distributed operator), each inner product and norm
//! one all-reduce, each mat-vec one halo exchange, and a right
//! preconditioner applied on each rank's diagonal block without communication (block Jacobi:
//! diagonal or ILU(0) blocks).
//!
//! Every scalar that steers the iteration (step lengths, breakdown tests, convergence tests,
//! and the typed stops of [`crate::krylov`]: BiCGSTAB's [`KrylovError::Diverged`], GMRES's
//! [`KrylovError::Stagnated`], the same code as in one process) is a reduced value, so all
//! ranks take the same branches and stop at the same iteration with the same error. The result depends on the number of
//! ranks through the order of the reductions' sums and the preconditioner's blocks only: the
//! solutions agree to the solver tolerance, not bit for bit.

use super::{agree, sum_f64, DistMatrix, DistributedError, Result};
use crate::krylov::{
    self, Ilu0, Jacobi, KrylovError, KrylovOptions, KrylovSpace, KrylovStats, Preconditioner,
};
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

/// A [`DistMatrix`] as a [`KrylovSpace`]: its mat-vec with the halo exchange, and inner
/// products summed over the ranks (one all-reduce each).
struct DistSpace<'a, C: Communicator> {
    comm: &'a C,
    a: &'a DistMatrix,
    work: Vec<f64>,
}

impl<C: Communicator> KrylovSpace for DistSpace<'_, C> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        self.a.apply_with(self.comm, x, y, &mut self.work);
    }
    fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        sum_f64(self.comm, krylov::dot(x, y))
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
    if let Err(e) = krylov::check_stops(opts) {
        r = Err(e);
    }
    agree(comm, "the Krylov solver's input check", r)
}

/// Solves `A x = b` by right-preconditioned BiCGSTAB, `b` and `x` holding the owned unknowns:
/// [`crate::krylov::bicgstab_in`] on the distributed operator. Collective.
///
/// # Errors
/// As [`crate::krylov::bicgstab`] (a [`KrylovError::Diverged`] stop included), on every rank
/// alike.
pub fn bicgstab<C: Communicator, P: Preconditioner + ?Sized>(
    comm: &C,
    a: &DistMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check(comm, a, b, x, opts)?;
    let mut space = DistSpace {
        comm,
        a,
        work: Vec::new(),
    };
    Ok(krylov::bicgstab_in(&mut space, b, x, m, opts)?)
}

/// Solves `A x = b` by right-preconditioned restarted GMRES(`opts.restart`), modified
/// Gram-Schmidt (one all-reduce per basis vector): [`crate::krylov::gmres_in`] on the
/// distributed operator. Collective.
///
/// # Errors
/// As [`crate::krylov::gmres`] (a [`KrylovError::Stagnated`] stop included), on every rank
/// alike.
pub fn gmres<C: Communicator, P: Preconditioner + ?Sized>(
    comm: &C,
    a: &DistMatrix,
    b: &[f64],
    x: &mut [f64],
    m: &P,
    opts: &KrylovOptions,
) -> Result<KrylovStats> {
    check(comm, a, b, x, opts)?;
    let mut space = DistSpace {
        comm,
        a,
        work: Vec::new(),
    };
    Ok(krylov::gmres_in(&mut space, b, x, m, opts)?)
}
