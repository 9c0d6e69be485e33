//! Owned and halo particles of each rank.
//!
//! Particle `j` of another rank is in the halo of rank `r` when it can lie in the support of an
//! owned particle `i` of `r`, `|x_j - x_i| <= R h_ij` ([`crate::neighbours`]). Rank `s` finds
//! the particles it must send to `r` from `r`'s region ([`super::partition`]: the bounding boxes
//! of its particles in each Morton block) and `r`'s search radius: `R max_i h_i` over its owned
//! particles for [`PairSmoothing::Gather`], `R max(max_i h_i, max_j h_j)` over all particles for
//! `Scatter` and `Mean`. The halo so found is a superset of the columns the operators use; the
//! halo exchange ([`super::HaloExchange`]) moves only those used.
//!
//! **Single or double halo.** This is a *single* halo: it gives the owned rows of an operator,
//! and one application `W f` needs the halo values of `f` once, which [`super::DistMatrix`]
//! exchanges before each mat-vec. A model that applies two operators in sequence (`D_x (k D_x
//! u)`) therefore exchanges twice, once for `u` and once for the intermediate field, and needs
//! no deeper halo. A double halo (the halo's own rows computed redundantly on each rank, halo
//! particles within `2 R h`) would save the second exchange at the price of about twice the
//! halo volume and the rows' work; it is not built here.
//!
//! Mirror planes need no communication: the local build mirrors owned and halo particles, and
//! every ghost in an owned particle's support has its source within the same support (the
//! reflection only lengthens distances to particles on the same side), so in the halo.

use super::partition::{box_distance2, owned_boxes, partition, MortonCurve, Particles};
use super::{agree, all_gather_v, all_to_all_v, max_f64, sum_u64, DistributedError, Result};
use crate::cloud::Cloud;
use crate::error::MsphError;
use crate::kernel::Kernel;
use crate::neighbours::PairSmoothing;
use mpi::traits::*;
use std::time::Instant;

/// How deep the halo reaches: the kernel's support `R` (in units of h) and the pair rule.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Halo {
    /// The kernel's support radius in units of h.
    pub support: f64,
    /// How a pair's smoothing length is taken.
    pub pair: PairSmoothing,
}

impl Halo {
    /// The halo for supports of radius `support * h` with gather smoothing lengths.
    pub fn new(support: f64) -> Self {
        Self {
            support,
            pair: PairSmoothing::Gather,
        }
    }
    /// The halo for the kernel's support.
    pub fn for_kernel<K: Kernel + ?Sized>(kernel: &K) -> Self {
        Self::new(kernel.support())
    }
    /// With another pair rule.
    pub fn pair(mut self, pair: PairSmoothing) -> Self {
        self.pair = pair;
        self
    }
}

/// What the partition and the halo search found on one rank.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct HaloStats {
    /// Owned particles.
    pub owned: usize,
    /// Halo particles received.
    pub halo: usize,
    /// Ranks the halo came from.
    pub halo_ranks: usize,
    /// Boxes describing the owned region.
    pub boxes: usize,
    /// Seconds of the partition (splitters and redistribution).
    pub partition_seconds: f64,
    /// Seconds of the halo search and transfer.
    pub halo_seconds: f64,
}

/// A rank's part of a distributed cloud: its owned particles and its halo, together in one
/// local [`Cloud`] numbered in increasing global index (so that the local build sums every
/// row in the single-process order), with the global index and owner rank of each.
#[derive(Clone, Debug)]
pub struct DistributedCloud<const D: usize> {
    rank: usize,
    size: usize,
    n_global: usize,
    halo: Halo,
    local: Cloud<D>,
    global: Vec<usize>,
    owner: Vec<usize>,
    owned: Vec<usize>,
    stats: HaloStats,
}

impl<const D: usize> DistributedCloud<D> {
    /// Partitions a cloud given in pieces: rank `r` passes its piece as a [`Cloud`] and the
    /// global index of each of its particles (the pieces disjoint, their indices together
    /// `0..N`). Collective.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`] if `ids` and the piece differ in length,
    /// [`MsphError::BadParameter`] for a global index repeated or not below `N`, a support radius
    /// that is not positive; on the other ranks [`DistributedError::OnRank`].
    pub fn new<C: Communicator>(
        comm: &C,
        ids: &[usize],
        piece: &Cloud<D>,
        halo: Halo,
    ) -> Result<Self> {
        let t0 = Instant::now();
        let input = Particles {
            ids: ids.to_vec(),
            x: piece.positions().to_vec(),
            v: piece.volumes().to_vec(),
            h: piece.smoothing_lengths().to_vec(),
        };
        let check = if ids.len() != piece.len() {
            Err(MsphError::LengthMismatch {
                what: "global indices (one per particle of the piece)",
                expected: piece.len(),
                found: ids.len(),
            })
        } else if !(halo.support.is_finite() && halo.support > 0.0) {
            Err(MsphError::BadParameter {
                name: "halo support radius",
                value: halo.support,
                why: "must be a positive finite number (the kernel's support in units of h)",
            })
        } else {
            Ok(())
        };
        agree(comm, "the partition's input check", check)?;
        let n_global = sum_u64(comm, ids.len() as u64) as usize;
        let curve = MortonCurve::global(comm, piece.positions());
        let (owned, codes) = partition(comm, &curve, &input);
        let check = match check_ids(comm, &owned.ids, n_global) {
            Some(i) => Err(MsphError::BadParameter {
                name: "global particle index",
                value: i as f64,
                why: "global indices must be distinct and below the number of particles",
            }),
            None => Ok(()),
        };
        agree(comm, "the check of global indices", check)?;
        let partition_seconds = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let (halo_p, from, boxes) = find_halo(comm, &curve, &owned, &codes, halo);
        let halo_ranks = {
            let mut f = from.clone();
            f.dedup();
            f.len()
        };
        let rank = comm.rank() as usize;
        // Owned and halo together, in increasing global index.
        let n_owned = owned.len();
        let mut all: Vec<(usize, usize, usize)> = (0..n_owned)
            .map(|i| (owned.ids[i], rank, i))
            .chain((0..halo_p.len()).map(|k| (halo_p.ids[k], from[k], n_owned + k)))
            .collect();
        all.sort_unstable();
        let pick = |k: usize| {
            if k < n_owned {
                (owned.x[k], owned.v[k], owned.h[k])
            } else {
                let k = k - n_owned;
                (halo_p.x[k], halo_p.v[k], halo_p.h[k])
            }
        };
        let local = Cloud::new(
            all.iter().map(|e| pick(e.2).0).collect(),
            all.iter().map(|e| pick(e.2).1).collect(),
            all.iter().map(|e| pick(e.2).2).collect(),
        )
        .map_err(DistributedError::from)?;
        let stats = HaloStats {
            owned: n_owned,
            halo: halo_p.len(),
            halo_ranks,
            boxes,
            partition_seconds,
            halo_seconds: t1.elapsed().as_secs_f64(),
        };
        Ok(Self {
            rank,
            size: comm.size() as usize,
            n_global,
            halo,
            local,
            global: all.iter().map(|e| e.0).collect(),
            owner: all.iter().map(|e| e.1).collect(),
            owned: (0..all.len()).filter(|&k| all[k].1 == rank).collect(),
            stats,
        })
    }

    /// Partitions a cloud every rank holds in full (for tests and moderate sizes): rank `r`
    /// starts from the `r`-th of `p` equal blocks of indices. Collective.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn from_replicated<C: Communicator>(
        comm: &C,
        cloud: &Cloud<D>,
        halo: Halo,
    ) -> Result<Self> {
        let (r, p, n) = (comm.rank() as usize, comm.size() as usize, cloud.len());
        let range = r * n / p..(r + 1) * n / p;
        let piece = Cloud::new(
            cloud.positions()[range.clone()].to_vec(),
            cloud.volumes()[range.clone()].to_vec(),
            cloud.smoothing_lengths()[range.clone()].to_vec(),
        )?;
        Self::new(comm, &range.collect::<Vec<_>>(), &piece, halo)
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.rank
    }
    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.size
    }
    /// Number of particles over all ranks.
    pub fn global_len(&self) -> usize {
        self.n_global
    }
    /// The halo's reach.
    pub fn halo(&self) -> Halo {
        self.halo
    }
    /// Owned and halo particles, in increasing global index.
    pub fn local(&self) -> &Cloud<D> {
        &self.local
    }
    /// The global index of each local particle (increasing).
    pub fn global_ids(&self) -> &[usize] {
        &self.global
    }
    /// The rank owning each local particle.
    pub fn owners(&self) -> &[usize] {
        &self.owner
    }
    /// The local indices of the owned particles (increasing).
    pub fn owned(&self) -> &[usize] {
        &self.owned
    }
    /// The global indices of the owned particles (increasing).
    pub fn owned_ids(&self) -> Vec<usize> {
        self.owned.iter().map(|&k| self.global[k]).collect()
    }
    /// What the partition and halo search found.
    pub fn stats(&self) -> &HaloStats {
        &self.stats
    }
}

/// A rank's region: its boxes, and their union's bounding box.
type Region<const D: usize> = (Vec<([f64; D], [f64; D])>, [f64; D], [f64; D]);

/// An index that is repeated or out of range, if any: each rank checks a block of the index
/// range, every index sent to the rank checking it.
fn check_ids<C: Communicator>(comm: &C, ids: &[usize], n: usize) -> Option<usize> {
    let p = comm.size() as usize;
    if let Some(&bad) = ids.iter().find(|&&i| i >= n) {
        return Some(bad);
    }
    let block = |i: usize| ((i as u128 * p as u128) / n.max(1) as u128) as usize;
    let mut send: Vec<Vec<u64>> = vec![Vec::new(); p];
    for &i in ids {
        send[block(i).min(p - 1)].push(i as u64);
    }
    let (mut mine, _) = all_to_all_v(comm, &send);
    mine.sort_unstable();
    // With n indices in all, none repeated and all below n, they are 0..n.
    mine.windows(2)
        .find(|w| w[0] == w[1])
        .map(|w| w[0] as usize)
}

/// The halo particles of this rank (with the rank each came from) and the number of boxes of
/// its region.
fn find_halo<C: Communicator, const D: usize>(
    comm: &C,
    curve: &MortonCurve<D>,
    owned: &Particles<D>,
    codes: &[u64],
    halo: Halo,
) -> (Particles<D>, Vec<usize>, usize) {
    let rank = comm.rank() as usize;
    let size = comm.size() as usize;
    let boxes = owned_boxes(curve, &owned.x, codes);
    let h_owned = owned.h.iter().copied().fold(0.0, f64::max);
    let h_all = max_f64(comm, h_owned);
    let radius = halo.support
        * match halo.pair {
            PairSmoothing::Gather => h_owned,
            _ => h_owned.max(h_all),
        };
    // A margin of a few ulps over the exact criterion, which compares squared distances.
    let r2 = radius * radius * (1.0 + 1e-12);
    let flat: Vec<f64> = boxes
        .iter()
        .flat_map(|(lo, hi)| lo.iter().chain(hi).copied())
        .collect();
    let (all_boxes, counts) = all_gather_v(comm, &flat);
    let mut radii = vec![0.0; size];
    comm.all_gather_into(&r2, &mut radii[..]);
    // Per rank: its boxes, and their union's bounding box for a quick rejection.
    let mut regions: Vec<Region<D>> = Vec::new();
    let mut at = 0;
    for &c in &counts {
        let mut list = Vec::new();
        let (mut lo, mut hi) = ([f64::INFINITY; D], [f64::NEG_INFINITY; D]);
        for b in all_boxes[at..at + c].chunks_exact(2 * D) {
            let bl: [f64; D] = std::array::from_fn(|a| b[a]);
            let bh: [f64; D] = std::array::from_fn(|a| b[D + a]);
            for a in 0..D {
                lo[a] = lo[a].min(bl[a]);
                hi[a] = hi[a].max(bh[a]);
            }
            list.push((bl, bh));
        }
        regions.push((list, lo, hi));
        at += c;
    }
    let (received, from) = owned.send(comm, |i, to| {
        let x = &owned.x[i];
        for (r, (list, lo, hi)) in regions.iter().enumerate() {
            if r == rank || list.is_empty() || box_distance2(x, lo, hi) > radii[r] {
                continue;
            }
            if list
                .iter()
                .any(|(bl, bh)| box_distance2(x, bl, bh) <= radii[r])
            {
                to.push(r);
            }
        }
    });
    (received, from, boxes.len())
}
