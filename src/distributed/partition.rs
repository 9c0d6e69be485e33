//! The partition of a cloud over ranks along a Morton (Z-order) curve.
//!
//! Each particle gets the key `(m(x), id)`: `m` the Morton code of its position in the global
//! bounding box (21 bits per axis in 3D, 31 in 2D, 63 in 1D, as the neighbour search's visiting
//! order), `id` its global index, which breaks ties. Sorting all keys gives one curve through the
//! cloud; rank `r` owns the keys at sorted positions `floor(r N / p) .. floor((r + 1) N / p)`,
//! so the owned counts differ by at most one, and the partition depends on the cloud only, not
//! on how the particles were first spread over the ranks. The splitters are found exactly by a
//! bisection on the key (at most 128 rounds, each one all-reduce of `p - 1` counts), and the
//! particles then move to their owners in one all-to-all.
//!
//! A piece of the curve is a union of aligned Morton blocks (cubes of the quantised grid);
//! `owned_boxes` describes a rank's region by the bounding boxes of its particles in each
//! block, tight enough for the halo search whatever the number of ranks.

use super::{all_to_all_v, sum_u64};
use mpi::traits::*;

/// The Morton code of positions in a fixed bounding box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MortonCurve<const D: usize> {
    lo: [f64; D],
    scale: [f64; D],
    bits: u32,
}

impl<const D: usize> MortonCurve<D> {
    /// The curve through the box `[lo, hi]`.
    pub(crate) fn new(lo: [f64; D], hi: [f64; D]) -> Self {
        let bits: u32 = (63 / D as u32).min(63);
        let top = ((1u64 << bits) - 1) as f64;
        let scale = std::array::from_fn(|a| {
            let w = hi[a] - lo[a];
            if w > 0.0 {
                top / w
            } else {
                0.0
            }
        });
        Self { lo, scale, bits }
    }

    /// The curve through the bounding box of all ranks' positions.
    pub(crate) fn global<C: Communicator>(comm: &C, positions: &[[f64; D]]) -> Self {
        let mut lo = [f64::INFINITY; D];
        let mut hi = [f64::NEG_INFINITY; D];
        for p in positions {
            for a in 0..D {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let (mut glo, mut ghi) = ([0.0; D], [0.0; D]);
        comm.all_reduce_into(
            &lo[..],
            &mut glo[..],
            mpi::collective::SystemOperation::min(),
        );
        comm.all_reduce_into(
            &hi[..],
            &mut ghi[..],
            mpi::collective::SystemOperation::max(),
        );
        Self::new(glo, ghi)
    }

    /// Bits of the code: `D` times the bits per axis.
    pub(crate) fn code_bits(&self) -> u32 {
        self.bits * D as u32
    }

    /// The Morton code of `p` (bits interleaved from the most significant, axis 0 first).
    pub(crate) fn code(&self, p: &[f64; D]) -> u64 {
        let top = ((1u64 << self.bits) - 1) as f64;
        let q: [u64; D] =
            std::array::from_fn(|a| (((p[a] - self.lo[a]) * self.scale[a]).clamp(0.0, top)) as u64);
        let mut code = 0u64;
        for b in (0..self.bits).rev() {
            for qa in &q {
                code = (code << 1) | ((qa >> b) & 1);
            }
        }
        code
    }
}

/// The sort key of a particle: its Morton code above its global index.
pub(crate) fn key(code: u64, id: usize) -> u128 {
    ((code as u128) << 64) | id as u128
}

/// The `p + 1` splitters of the sorted global key sequence: rank `r` owns the keys `k` with
/// `s[r] <= k < s[r + 1]`, that is the sorted positions `floor(r N / p) .. floor((r + 1) N / p)`.
/// `sorted` is this rank's keys in increasing order; every rank gets the same splitters.
pub(crate) fn splitters<C: Communicator>(comm: &C, sorted: &[u128]) -> Vec<u128> {
    let p = comm.size() as usize;
    let n = sum_u64(comm, sorted.len() as u64) as u128;
    // Splitter k (0 < k < p) is the key at sorted position t_k: the smallest key K with
    // #{keys <= K} > t_k.
    let target: Vec<u128> = (1..p).map(|k| k as u128 * n / p as u128).collect();
    let mut lo = vec![0u128; p - 1];
    let mut hi = vec![u128::MAX; p - 1];
    loop {
        let active: Vec<bool> = lo.iter().zip(&hi).map(|(l, h)| l < h).collect();
        // The same on every rank: lo, hi and the reduced counts are.
        if !active.iter().any(|&a| a) {
            break;
        }
        let mid: Vec<u128> = lo.iter().zip(&hi).map(|(&l, &h)| l + (h - l) / 2).collect();
        let local: Vec<u64> = mid
            .iter()
            .map(|m| sorted.partition_point(|k| k <= m) as u64)
            .collect();
        let mut count = vec![0u64; p - 1];
        comm.all_reduce_into(
            &local[..],
            &mut count[..],
            mpi::collective::SystemOperation::sum(),
        );
        for k in 0..p - 1 {
            if !active[k] {
                continue;
            }
            if count[k] as u128 > target[k] {
                hi[k] = mid[k];
            } else {
                lo[k] = mid[k] + 1;
            }
        }
    }
    let mut s = Vec::with_capacity(p + 1);
    s.push(0);
    s.extend(lo);
    s.push(u128::MAX);
    s
}

/// Particles of a rank in flat arrays: global index, position, volume, smoothing length.
#[derive(Clone, Debug, Default)]
pub(crate) struct Particles<const D: usize> {
    pub(crate) ids: Vec<usize>,
    pub(crate) x: Vec<[f64; D]>,
    pub(crate) v: Vec<f64>,
    pub(crate) h: Vec<f64>,
}

impl<const D: usize> Particles<D> {
    pub(crate) fn len(&self) -> usize {
        self.ids.len()
    }

    fn pack(&self, i: usize, out: &mut Vec<f64>) {
        out.push(f64::from_bits(self.ids[i] as u64));
        out.extend_from_slice(&self.x[i]);
        out.push(self.v[i]);
        out.push(self.h[i]);
    }

    fn unpack(flat: &[f64]) -> Self {
        let stride = D + 3;
        let mut p = Self::default();
        for c in flat.chunks_exact(stride) {
            p.ids.push(c[0].to_bits() as usize);
            p.x.push(std::array::from_fn(|a| c[1 + a]));
            p.v.push(c[1 + D]);
            p.h.push(c[2 + D]);
        }
        p
    }

    /// Sorted by global index.
    pub(crate) fn sorted(self) -> Self {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_unstable_by_key(|&i| self.ids[i]);
        Self {
            ids: order.iter().map(|&i| self.ids[i]).collect(),
            x: order.iter().map(|&i| self.x[i]).collect(),
            v: order.iter().map(|&i| self.v[i]).collect(),
            h: order.iter().map(|&i| self.h[i]).collect(),
        }
    }

    /// Sends each particle to the ranks `dest` lists for it; returns those received, with the
    /// rank each came from.
    pub(crate) fn send<C: Communicator>(
        &self,
        comm: &C,
        dest: impl Fn(usize, &mut Vec<usize>),
    ) -> (Self, Vec<usize>) {
        let size = comm.size() as usize;
        let mut bufs: Vec<Vec<f64>> = vec![Vec::new(); size];
        let mut to = Vec::new();
        for i in 0..self.len() {
            to.clear();
            dest(i, &mut to);
            for &r in &to {
                self.pack(i, &mut bufs[r]);
            }
        }
        let (flat, counts) = all_to_all_v(comm, &bufs);
        let from: Vec<usize> = counts
            .iter()
            .enumerate()
            .flat_map(|(r, &c)| std::iter::repeat_n(r, c / (D + 3)))
            .collect();
        (Self::unpack(&flat), from)
    }
}

/// Moves the particles to their owners along the curve; returns the owned particles sorted by
/// global index, and their Morton codes.
pub(crate) fn partition<C: Communicator, const D: usize>(
    comm: &C,
    curve: &MortonCurve<D>,
    input: &Particles<D>,
) -> (Particles<D>, Vec<u64>) {
    let keys: Vec<u128> = input
        .x
        .iter()
        .zip(&input.ids)
        .map(|(x, &id)| key(curve.code(x), id))
        .collect();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    let s = splitters(comm, &sorted);
    let (owned, _) = input.send(comm, |i, to| {
        // The owner r has s[r] <= key < s[r + 1].
        to.push(s.partition_point(|&b| b <= keys[i]) - 1);
    });
    let owned = owned.sorted();
    let codes = owned.x.iter().map(|x| curve.code(x)).collect();
    (owned, codes)
}

/// The boxes of a rank's region: the code range of its particles cut into aligned Morton blocks
/// (at most `2 (2^D - 1)` per level), each shrunk to the bounding box of the particles in it;
/// empty blocks are dropped.
pub(crate) fn owned_boxes<const D: usize>(
    curve: &MortonCurve<D>,
    x: &[[f64; D]],
    codes: &[u64],
) -> Vec<([f64; D], [f64; D])> {
    let (Some(&c_lo), Some(&c_hi)) = (codes.iter().min(), codes.iter().max()) else {
        return Vec::new();
    };
    let (mut a, end) = (c_lo as u128, c_hi as u128 + 1);
    let (bits, d) = (curve.code_bits(), D as u32);
    let mut starts = Vec::new();
    while a < end {
        let mut l = 0;
        while d * (l + 1) <= bits {
            let size = 1u128 << (d * (l + 1));
            if a % size == 0 && a + size <= end {
                l += 1;
            } else {
                break;
            }
        }
        starts.push(a);
        a += 1u128 << (d * l);
    }
    let mut boxes = vec![([f64::INFINITY; D], [f64::NEG_INFINITY; D]); starts.len()];
    for (p, &c) in x.iter().zip(codes) {
        let b = starts.partition_point(|&s| s <= c as u128) - 1;
        for k in 0..D {
            boxes[b].0[k] = boxes[b].0[k].min(p[k]);
            boxes[b].1[k] = boxes[b].1[k].max(p[k]);
        }
    }
    boxes.retain(|(lo, hi)| lo[0] <= hi[0]);
    boxes
}

/// The squared distance from `p` to the box `[lo, hi]` (zero inside).
pub(crate) fn box_distance2<const D: usize>(p: &[f64; D], lo: &[f64; D], hi: &[f64; D]) -> f64 {
    let mut d2 = 0.0;
    for a in 0..D {
        let g = (lo[a] - p[a]).max(p[a] - hi[a]).max(0.0);
        d2 += g * g;
    }
    d2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::random_points;

    #[test]
    fn morton_blocks_cover_every_particle_of_a_code_range() {
        let pts = random_points::<3>(3000, 4);
        let curve = MortonCurve::new([0.0; 3], [1.0; 3]);
        let mut keyed: Vec<(u64, usize)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (curve.code(p), i))
            .collect();
        keyed.sort_unstable();
        // A piece of the curve, as a rank of three would own.
        let piece = &keyed[1000..2000];
        let x: Vec<[f64; 3]> = piece.iter().map(|&(_, i)| pts[i]).collect();
        let codes: Vec<u64> = piece.iter().map(|&(c, _)| c).collect();
        let boxes = owned_boxes(&curve, &x, &codes);
        assert!(
            !boxes.is_empty() && boxes.len() <= 2 * 7 * 21,
            "{}",
            boxes.len()
        );
        for p in &x {
            assert!(boxes.iter().any(|(lo, hi)| box_distance2(p, lo, hi) == 0.0));
        }
        // The boxes are tight: together far smaller than the piece's bounding box.
        let vol = |(lo, hi): &([f64; 3], [f64; 3])| (0..3).map(|a| hi[a] - lo[a]).product::<f64>();
        let total: f64 = boxes.iter().map(vol).sum();
        assert!(total < 0.6, "boxes cover {total} of the unit cube");
    }

    #[test]
    fn box_distance_is_zero_inside_and_euclidean_outside() {
        let (lo, hi) = ([0.0, 0.0], [1.0, 2.0]);
        assert_eq!(box_distance2(&[0.5, 1.0], &lo, &hi), 0.0);
        assert_eq!(box_distance2(&[4.0, 6.0], &lo, &hi), 9.0 + 16.0);
        assert_eq!(box_distance2(&[-2.0, 1.0], &lo, &hi), 4.0);
    }
}
