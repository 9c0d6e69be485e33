//! Independent jobs over ranks: the runs of a parameter study, one per rank at a time.

use super::all_gather_v;
use mpi::traits::*;

/// Runs jobs `0..n`, job `k` on rank `k mod p` (so neighbouring jobs, often of similar cost, go
/// to different ranks), and returns every job's result on every rank, in job order: the table a
/// single-process loop over `0..n` gives. A result is the job's bytes (serialise it, for example
/// as JSON; encode a failure in them too, so that every rank still reaches the gather).
/// Collective.
///
/// ```no_run
/// # use mpi::traits::*;
/// let universe = mpi::initialize().unwrap();
/// let world = universe.world();
/// let squares = msph::distributed::map_gather(&world, 10, |k| (k * k).to_string().into_bytes());
/// assert_eq!(squares[3], b"9");
/// ```
pub fn map_gather<C: Communicator>(
    comm: &C,
    n: usize,
    mut job: impl FnMut(usize) -> Vec<u8>,
) -> Vec<Vec<u8>> {
    let (r, p) = (comm.rank() as usize, comm.size() as usize);
    let mut bytes = Vec::new();
    let mut lens = Vec::new();
    for k in (r..n).step_by(p) {
        let out = job(k);
        lens.push(out.len() as u64);
        bytes.extend(out);
    }
    let (all_lens, len_counts) = all_gather_v(comm, &lens);
    let (all_bytes, _) = all_gather_v(comm, &bytes);
    // Per rank: its results in the order it ran them.
    let mut per_rank: Vec<std::collections::VecDeque<Vec<u8>>> = Vec::with_capacity(p);
    let (mut at_len, mut at_byte) = (0, 0);
    for &c in &len_counts {
        let mut q = std::collections::VecDeque::with_capacity(c);
        for &l in &all_lens[at_len..at_len + c] {
            q.push_back(all_bytes[at_byte..at_byte + l as usize].to_vec());
            at_byte += l as usize;
        }
        at_len += c;
        per_rank.push(q);
    }
    (0..n)
        .map(|k| per_rank[k % p].pop_front().expect("one result per job"))
        .collect()
}
