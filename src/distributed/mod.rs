//! Operators and Krylov solves over MPI ranks (the optional `mpi` feature, on rsmpi).
//!
//! The pipeline across ranks, one module a stage:
//! 1. [`partition`]: the cloud split over ranks along a Morton (Z-order) curve through the
//!    global bounding box, into equal contiguous pieces of the curve (exact splitters by a
//!    distributed bisection), each rank's owned particles kept in increasing global index;
//! 2. [`halo`]: the halo of each rank, every particle of another rank that can lie in the
//!    support of an owned particle (a *single* halo: deep enough for one operator application;
//!    see [`DistributedCloud`] for sequences of operators), received from its owner;
//! 3. [`operators`]: each rank builds the rows of its owned particles over its owned and halo
//!    particles with the single-process [`OperatorBuilder`](crate::operators::OperatorBuilder),
//!    numbered so that the rows are bit for bit those of the single-process build; rows are
//!    exported with global column indices ([`GlobalRows`]) or as a [`DistMatrix`];
//! 4. [`exchange`] and [`matrix`]: the halo exchange before each mat-vec (point to point, with
//!    the ranks that own a column only);
//! 5. [`krylov`]: BiCGSTAB and GMRES with global reductions and a per-rank preconditioner
//!    (Jacobi, or ILU(0) of the rank's diagonal block);
//! 6. [`study`]: independent jobs spread over ranks, results gathered in single-process order.
//!
//! Every collective call is made by every rank of the communicator in the same order; a
//! function that can fail on some ranks only (bad input, a zero pivot) agrees on the outcome
//! first, so that an error is returned on all ranks ([`DistributedError::OnRank`] on those that
//! did not fail themselves) instead of leaving some ranks waiting.

pub mod exchange;
pub mod halo;
pub mod krylov;
pub mod matrix;
pub mod operators;
pub mod partition;
pub mod study;

pub use exchange::HaloExchange;
pub use halo::{DistributedCloud, Halo, HaloStats};
pub use krylov::{bicgstab, gmres, BlockPreconditioner};
pub use matrix::{DistMatrix, GlobalRows};
pub use operators::{Distributed, DistributedOperatorBuilder, DistributedOperators, GlobalColumn};
pub use study::map_gather;

use crate::error::MsphError;
use crate::krylov::KrylovError;
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;
use mpi::Count;

/// Why a distributed step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DistributedError {
    /// A failure of the single-process pipeline on this rank (particles named by global index).
    #[error(transparent)]
    Msph(#[from] MsphError),
    /// A failure of a Krylov solve or preconditioner (rows named by global index).
    #[error(transparent)]
    Krylov(#[from] KrylovError),
    /// Another rank failed; its own error is returned there.
    #[error("rank {rank} failed during {stage}; see its error")]
    OnRank {
        /// The lowest rank that failed.
        rank: usize,
        /// The step that failed.
        stage: &'static str,
    },
}

/// The crate's result type for distributed steps.
pub type Result<T> = std::result::Result<T, DistributedError>;

/// Agrees on the outcome of a step that may fail on some ranks only: every rank returns `Ok` if
/// all succeeded; otherwise the failing ranks their own error and the others
/// [`DistributedError::OnRank`] naming the lowest failing rank.
pub(crate) fn agree<C: Communicator, T, E: Into<DistributedError>>(
    comm: &C,
    stage: &'static str,
    r: std::result::Result<T, E>,
) -> Result<T> {
    let me = comm.rank();
    let mine: i32 = if r.is_err() { me } else { i32::MAX };
    let mut lowest = i32::MAX;
    comm.all_reduce_into(&mine, &mut lowest, mpi::collective::SystemOperation::min());
    match r {
        Err(e) => Err(e.into()),
        Ok(v) if lowest == i32::MAX => Ok(v),
        Ok(_) => Err(DistributedError::OnRank {
            rank: lowest as usize,
            stage,
        }),
    }
}

/// `sum` over ranks of `x`, on every rank.
pub(crate) fn sum_f64<C: Communicator>(comm: &C, x: f64) -> f64 {
    let mut s = 0.0;
    comm.all_reduce_into(&x, &mut s, mpi::collective::SystemOperation::sum());
    s
}

/// `sum` over ranks of `x`, on every rank.
pub(crate) fn sum_u64<C: Communicator>(comm: &C, x: u64) -> u64 {
    let mut s = 0;
    comm.all_reduce_into(&x, &mut s, mpi::collective::SystemOperation::sum());
    s
}

/// `max` over ranks of `x`, on every rank.
pub(crate) fn max_f64<C: Communicator>(comm: &C, x: f64) -> f64 {
    let mut s = 0.0;
    comm.all_reduce_into(&x, &mut s, mpi::collective::SystemOperation::max());
    s
}

/// Displacements of consecutive blocks of the given lengths.
pub(crate) fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let d = *acc;
            *acc += c;
            Some(d)
        })
        .collect()
}

/// All-to-all of variable blocks: `send[r]` goes to rank `r`; returns what each rank sent here,
/// concatenated in rank order, with the per-rank lengths.
pub(crate) fn all_to_all_v<C: Communicator, T: Equivalence + Copy + Default>(
    comm: &C,
    send: &[Vec<T>],
) -> (Vec<T>, Vec<usize>) {
    let size = comm.size() as usize;
    debug_assert_eq!(send.len(), size);
    let send_counts: Vec<Count> = send.iter().map(|b| b.len() as Count).collect();
    let mut recv_counts: Vec<Count> = vec![0; size];
    comm.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
    let flat: Vec<T> = send.iter().flatten().copied().collect();
    let sd = displacements(&send_counts);
    let rd = displacements(&recv_counts);
    let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
    // One spare element each: empty buffers would share the dangling pointer of empty vectors,
    // which MPI takes for aliased send and receive buffers.
    let mut recv = vec![T::default(); total + 1];
    let mut flat = flat;
    flat.push(T::default());
    {
        let s = Partition::new(&flat[..], &send_counts[..], &sd[..]);
        let mut r = PartitionMut::new(&mut recv[..], &recv_counts[..], &rd[..]);
        comm.all_to_all_varcount_into(&s, &mut r);
    }
    recv.truncate(total);
    (recv, recv_counts.iter().map(|&c| c as usize).collect())
}

/// Every rank's `mine`, concatenated in rank order, with the per-rank lengths.
pub(crate) fn all_gather_v<C: Communicator, T: Equivalence + Copy + Default>(
    comm: &C,
    mine: &[T],
) -> (Vec<T>, Vec<usize>) {
    let size = comm.size() as usize;
    let n = mine.len() as Count;
    let mut counts: Vec<Count> = vec![0; size];
    comm.all_gather_into(&n, &mut counts[..]);
    let d = displacements(&counts);
    let total: usize = counts.iter().map(|&c| c as usize).sum();
    // Spare elements keep empty buffers apart (see `all_to_all_v`).
    let mut all = vec![T::default(); total + 1];
    let mut send = mine.to_vec();
    send.push(T::default());
    {
        let mut r = PartitionMut::new(&mut all[..], &counts[..], &d[..]);
        comm.all_gather_varcount_into(&send[..mine.len()], &mut r);
    }
    all.truncate(total);
    (all, counts.iter().map(|&c| c as usize).collect())
}
