//! Neighbour search (k-d tree, `kiddo`) and mirror (ghost) particles.
//!
//! Particle `j` is a neighbour of particle `i` when `|x_j - x_i| <= R * h_ij`, with `R` the
//! kernel's support in units of h and `h_ij` the pair's smoothing length ([`PairSmoothing`]).
//! The lists are stored in compressed rows: row `i` of a [`SparsityPattern`] holds the
//! neighbours of real particle `i` (itself included), as indices into the *extended* cloud of
//! real particles followed by ghosts.
//!
//! Ghosts are mirror images of real particles across [`MirrorPlane`]s. Each ghost knows its
//! source particle and its plane; the operators fold a ghost's weight back onto its source with
//! the [`Parity`] the field has across that plane, which is how conditions such as the symmetry
//! of Eq. 3.20 and a held boundary value are imposed without ghost bookkeeping by the user.

use crate::cloud::Cloud;
use crate::error::{MsphError, Result};
use crate::monomorphic::{cast_ref, dispatch};
use crate::sparse::SparsityPattern;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// A plane `x_axis = position` across which real particles are mirrored into ghosts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorPlane {
    /// The axis normal to the plane (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// The plane's coordinate on that axis.
    pub position: f64,
}

impl MirrorPlane {
    /// The plane `x_axis = position`.
    pub fn new(axis: usize, position: f64) -> Self {
        Self { axis, position }
    }
    fn reflect<const D: usize>(&self, p: &[f64; D]) -> [f64; D] {
        let mut q = *p;
        q[self.axis] = 2.0 * self.position - p[self.axis];
        q
    }
}

/// How a field behaves across a mirror plane: its value at a ghost in terms of the value at the
/// ghost's source particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Parity {
    /// `f(ghost) = f(source)`: symmetric, zero normal derivative at the plane.
    Even,
    /// `f(ghost) = -f(source)`: antisymmetric, zero at the plane.
    Odd,
    /// `f(ghost) = 2 b - f(source)`: antisymmetric about the value `b` it is held at on the plane.
    OddAbout(f64),
}

/// The mirror image of a real particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ghost {
    /// The real particle it mirrors.
    pub source: usize,
    /// The index of its plane in the list given to [`ExtendedCloud::new`].
    pub plane: usize,
}

/// How the smoothing length of a pair `(i, j)` is taken.
///
/// With `Gather` particle `i` sees its neighbours through its own kernel; `Scatter` uses each
/// neighbour's kernel; `Mean` the arithmetic mean. On uniform clouds they coincide. On strongly
/// graded clouds the choice changes the semi-discrete operators and their spectra.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PairSmoothing {
    /// `h_ij = h_i` (the paper's reading: W(x_i - xi_j, h) with the particle's own h).
    #[default]
    Gather,
    /// `h_ij = h_j`.
    Scatter,
    /// `h_ij = (h_i + h_j) / 2`.
    Mean,
}

impl PairSmoothing {
    /// `h_ij` from `h_i` and `h_j`.
    #[inline]
    pub fn pair(self, hi: f64, hj: f64) -> f64 {
        match self {
            Self::Gather => hi,
            Self::Scatter => hj,
            Self::Mean => 0.5 * (hi + hj),
        }
    }
}

/// Real particles followed by their ghosts across the given planes.
#[derive(Clone, Debug)]
pub struct ExtendedCloud<const D: usize> {
    n_real: usize,
    positions: Vec<[f64; D]>,
    volumes: Vec<f64>,
    h: Vec<f64>,
    ghosts: Vec<Ghost>,
    planes: Vec<MirrorPlane>,
}

impl<const D: usize> ExtendedCloud<D> {
    /// Mirrors every real particle within `reach` of a plane (and not on it) across it. A reach of
    /// `support * h_max` gives every real particle all the ghosts that can fall in its support.
    /// Only single reflections are made: a corner where two planes meet gets no doubly
    /// reflected ghosts.
    ///
    /// # Errors
    /// [`MsphError::BadAxis`] for a plane axis `>= D`, [`MsphError::BadParameter`] for a
    /// non-finite plane position.
    pub fn new(cloud: &Cloud<D>, planes: &[MirrorPlane], reach: f64) -> Result<Self> {
        let n = cloud.len();
        let mut positions = cloud.positions().to_vec();
        let mut volumes = cloud.volumes().to_vec();
        let mut h = cloud.smoothing_lengths().to_vec();
        let mut ghosts = Vec::new();
        for (k, plane) in planes.iter().enumerate() {
            if plane.axis >= D {
                return Err(MsphError::BadAxis {
                    axis: plane.axis,
                    dim: D,
                });
            }
            if !plane.position.is_finite() {
                return Err(MsphError::BadParameter {
                    name: "mirror plane position",
                    value: plane.position,
                    why: "must be finite",
                });
            }
            // A mirror plane bounds the cloud: particles on both sides of it would meet each
            // other's images.
            let side = |j: usize| {
                let p = cloud.positions()[j][plane.axis];
                let tol = 1e-12 * cloud.smoothing_lengths()[j];
                if p > plane.position + tol {
                    1
                } else if p < plane.position - tol {
                    -1
                } else {
                    0
                }
            };
            let above = (0..n).find(|&j| side(j) > 0);
            let below = (0..n).find(|&j| side(j) < 0);
            if let (Some(a), Some(b)) = (above, below) {
                return Err(MsphError::MirrorInsideCloud {
                    plane: k,
                    axis: plane.axis,
                    position: plane.position,
                    above: a,
                    below: b,
                });
            }
            for j in 0..n {
                let p = &cloud.positions()[j];
                let d = (p[plane.axis] - plane.position).abs();
                let hj = cloud.smoothing_lengths()[j];
                if d <= 1e-12 * hj || d > reach {
                    continue;
                }
                positions.push(plane.reflect(p));
                volumes.push(cloud.volumes()[j]);
                h.push(hj);
                ghosts.push(Ghost {
                    source: j,
                    plane: k,
                });
            }
        }
        Ok(Self {
            n_real: n,
            positions,
            volumes,
            h,
            ghosts,
            planes: planes.to_vec(),
        })
    }

    /// Number of real particles (the first `n_real()` entries).
    pub fn n_real(&self) -> usize {
        self.n_real
    }
    /// Number of real particles and ghosts.
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// Positions, real then ghosts.
    pub fn positions(&self) -> &[[f64; D]] {
        &self.positions
    }
    /// Volumes, real then ghosts.
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }
    /// Smoothing lengths, real then ghosts.
    pub fn smoothing_lengths(&self) -> &[f64] {
        &self.h
    }
    /// Sets the smoothing lengths of the given real particles and of their ghosts.
    pub(crate) fn set_smoothing_lengths(&mut self, updates: &[(usize, f64)]) {
        let mut new_h = vec![None; self.n_real];
        for &(i, h) in updates {
            self.h[i] = h;
            new_h[i] = Some(h);
        }
        for (g, ghost) in self.ghosts.iter().enumerate() {
            if let Some(h) = new_h[ghost.source] {
                self.h[self.n_real + g] = h;
            }
        }
    }
    /// The ghosts; ghost `g` is particle `n_real() + g` of the extended cloud.
    pub fn ghosts(&self) -> &[Ghost] {
        &self.ghosts
    }
    /// The mirror planes.
    pub fn planes(&self) -> &[MirrorPlane] {
        &self.planes
    }
}

/// Neighbour lists of the real particles over the extended cloud.
///
/// The rows are found in parallel (rayon's current pool), the particles visited in a spatial
/// (Morton, Z-curve) order so that consecutive queries touch the same parts of the k-d tree
/// whatever the numbering of the particles; each chunk of queries streams its hits into one flat
/// buffer (no allocation per particle) and sorts each row once, in place; the rows are then
/// copied to their place in the compressed-row arrays. The result does not depend on the number
/// of threads.
///
/// # Errors
/// [`MsphError::CoincidentParticles`] when a neighbour lies within `1e-14 h_i` of particle `i`
/// (the lowest such `i` is reported).
pub fn find_neighbours<const D: usize>(
    cloud: &ExtendedCloud<D>,
    support: f64,
    pair: PairSmoothing,
) -> Result<SparsityPattern> {
    dispatch!(
        D,
        neighbours_1d,
        neighbours_2d,
        neighbours_3d,
        (cast_ref(cloud), support, pair)
    )
}

// `find_neighbours` compiled once per dimension (`crate::monomorphic`).
fn neighbours_1d(c: &ExtendedCloud<1>, r: f64, p: PairSmoothing) -> Result<SparsityPattern> {
    find_neighbours_concrete(c, r, p)
}

fn neighbours_2d(c: &ExtendedCloud<2>, r: f64, p: PairSmoothing) -> Result<SparsityPattern> {
    find_neighbours_concrete(c, r, p)
}

fn neighbours_3d(c: &ExtendedCloud<3>, r: f64, p: PairSmoothing) -> Result<SparsityPattern> {
    find_neighbours_concrete(c, r, p)
}

fn find_neighbours_concrete<const D: usize>(
    cloud: &ExtendedCloud<D>,
    support: f64,
    pair: PairSmoothing,
) -> Result<SparsityPattern> {
    let order = spatial_order(&cloud.positions()[..cloud.n_real()]);
    find_neighbours_in_order(cloud, support, pair, &order)
}

/// [`find_neighbours`], visiting the real particles in the given order (a permutation of
/// `0..n_real`).
pub(crate) fn find_neighbours_in_order<const D: usize>(
    cloud: &ExtendedCloud<D>,
    support: f64,
    pair: PairSmoothing,
    order: &[usize],
) -> Result<SparsityPattern> {
    let tree = build_tree(cloud)?;
    let n = cloud.n_real();
    search_rows(
        &tree,
        cloud,
        &cloud.positions()[..n],
        &cloud.smoothing_lengths()[..n],
        true,
        support,
        pair,
        order,
    )
}

/// The k-d tree over the extended cloud (real particles and ghosts).
pub(crate) fn build_tree<const D: usize>(
    cloud: &ExtendedCloud<D>,
) -> Result<ImmutableKdTree<f64, D>> {
    ImmutableKdTree::new_from_slice(cloud.positions()).map_err(|_| MsphError::LengthMismatch {
        what: "particles (at most u32::MAX)",
        expected: u32::MAX as usize,
        found: cloud.len(),
    })
}

/// Appends to `cols` the points `j` of the extended cloud with `|x_j - x| <= R pair(h, h_j)`,
/// sorted. With `me = Some(i)` (the centre is real particle `i`), returns the lowest-indexed
/// other point within `1e-14 h` of it and its distance, if any.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn gather_row<const D: usize>(
    tree: &ImmutableKdTree<f64, D>,
    h: &[f64],
    h_max: f64,
    x: &[f64; D],
    hc: f64,
    support: f64,
    pair: PairSmoothing,
    me: Option<usize>,
    cols: &mut Vec<usize>,
) -> Option<(usize, f64)> {
    gather_row_counting(tree, h, h_max, x, hc, support, pair, me, cols, 0.0).0
}

/// [`gather_row`], also counting the points other than `me` strictly within `count_r` of `x`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn gather_row_counting<const D: usize>(
    tree: &ImmutableKdTree<f64, D>,
    h: &[f64],
    h_max: f64,
    x: &[f64; D],
    hc: f64,
    support: f64,
    pair: PairSmoothing,
    me: Option<usize>,
    cols: &mut Vec<usize>,
    count_r: f64,
) -> (Option<(usize, f64)>, u32) {
    let count_r2 = count_r * count_r;
    let mut count = 0u32;
    let r = support
        * if pair == PairSmoothing::Gather {
            hc
        } else {
            hc.max(h_max)
        };
    let start = cols.len();
    let mut clash: Option<(usize, f64)> = None;
    tree.query(x)
        .within::<SquaredEuclidean<f64>>(r * r)
        .unsorted()
        .visit(|item| {
            let j = item.item as usize;
            let d2 = item.distance;
            if let Some(i) = me
                && j != i
                && d2 <= (1e-14 * hc) * (1e-14 * hc)
                && clash.is_none_or(|(k, _)| j < k)
            {
                clash = Some((j, d2.sqrt()));
            }
            if d2 < count_r2 && me != Some(j) {
                count += 1;
            }
            // Squared distances compared, as in the brute-force reference.
            let rij = support * pair.pair(hc, h[j]);
            if d2 <= rij * rij {
                cols.push(j);
            }
        });
    cols[start..].sort_unstable();
    (clash, count)
}

/// The support rows of the given centres (row `c` for centre `c`, positions `x[c]`, smoothing
/// lengths `hc[c]`) over the extended cloud, visiting the centres in `order`. With
/// `centres_are_particles`, centre `c` is real particle `c` and a coincident neighbour is an
/// error.
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_rows<const D: usize>(
    tree: &ImmutableKdTree<f64, D>,
    cloud: &ExtendedCloud<D>,
    x: &[[f64; D]],
    hc: &[f64],
    centres_are_particles: bool,
    support: f64,
    pair: PairSmoothing,
    order: &[usize],
) -> Result<SparsityPattern> {
    search_rows_raising(
        tree,
        cloud,
        x,
        hc,
        centres_are_particles,
        support,
        pair,
        order,
        None,
    )
    .map(|(p, _)| p)
}

/// What [`search_rows_raising`] does at a row short of neighbours: the rule
/// [`crate::support::SupportRule::AtLeast`] with gather pairs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Raise {
    /// The number of other points a row must hold strictly within `count_factor * h_c`.
    pub(crate) k: usize,
    /// `1 / margin` times the kernel support `R`: the radius, in units of `h_c`, within which
    /// the `k` points are counted.
    pub(crate) count_factor: f64,
    /// `margin / R`: a short row's `h_c` is raised to `scale * d_k`, `d_k` the distance to its
    /// `k`-th nearest other point of the extended cloud (ghosts count).
    pub(crate) scale: f64,
}

/// The rows of a search, and the rows whose smoothing length was raised, by increasing row,
/// with their new `h`.
pub(crate) type Raised = (SparsityPattern, Vec<(usize, f64)>);

/// [`search_rows`], and with `raise` (gather pairs only), each row that holds fewer than
/// `raise.k` points other than its centre strictly within `raise.count_factor * hc[c]` gathered
/// again with `h_c` raised to `max(h_c, raise.scale * d_k)` in the same pass: the lists come out
/// in their final layout (no second copy), and the raised rows are returned beside them.
///
/// # Errors
/// As [`search_rows`] (a coincident neighbour, reported first), then
/// [`MsphError::Unservable`] at the lowest row whose `k` nearest points all coincide with it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_rows_raising<const D: usize>(
    tree: &ImmutableKdTree<f64, D>,
    cloud: &ExtendedCloud<D>,
    x: &[[f64; D]],
    hc: &[f64],
    centres_are_particles: bool,
    support: f64,
    pair: PairSmoothing,
    order: &[usize],
    raise: Option<Raise>,
) -> Result<Raised> {
    let h = cloud.smoothing_lengths();
    let h_max = h.iter().copied().fold(0.0, f64::max);
    let n = x.len();
    debug_assert_eq!(order.len(), n);
    debug_assert!(raise.is_none() || pair == PairSmoothing::Gather);
    let lowest = |slot: &mut Option<(usize, MsphError)>, i: usize, e: &dyn Fn() -> MsphError| {
        if slot.as_ref().is_none_or(|(k, _)| i < *k) {
            *slot = Some((i, e()));
        }
    };
    let chunks: Vec<Chunk> = order
        .par_chunks(CHUNK)
        .map(|ids| {
            let mut c = Chunk {
                cols: Vec::new(),
                lens: Vec::with_capacity(ids.len()),
                raised: Vec::new(),
                clash: None,
                unservable: None,
            };
            for &i in ids {
                let start = c.cols.len();
                let me = centres_are_particles.then_some(i);
                let count_r = raise.map_or(0.0, |r| r.count_factor * hc[i]);
                let (clash, count) = gather_row_counting(
                    tree,
                    h,
                    h_max,
                    &x[i],
                    hc[i],
                    support,
                    pair,
                    me,
                    &mut c.cols,
                    count_r,
                );
                if let Some((j, d)) = clash {
                    lowest(&mut c.clash, i, &|| coincident(cloud, i, j, d, hc[i]));
                }
                if let Some(r) = raise
                    && (count as usize) < r.k
                {
                    match kth_nearest_in(tree, &x[i], r.k) {
                        Some(dk) => {
                            let raised = hc[i].max(r.scale * dk);
                            c.cols.truncate(start);
                            gather_row(
                                tree,
                                h,
                                0.0,
                                &x[i],
                                raised,
                                support,
                                pair,
                                None,
                                &mut c.cols,
                            );
                            c.raised.push((i, raised));
                        }
                        None => lowest(&mut c.unservable, i, &|| MsphError::Unservable {
                            particle: i,
                            why: format!("its {} nearest neighbours all coincide with it", r.k),
                            fix: "remove coincident particles or merge their volumes",
                        }),
                    }
                }
                c.lens.push((c.cols.len() - start) as u32);
            }
            c
        })
        .collect();
    let first = |f: fn(&Chunk) -> &Option<(usize, MsphError)>| {
        chunks
            .iter()
            .filter_map(|c| f(c).as_ref())
            .min_by_key(|(i, _)| *i)
            .map(|(_, e)| e.clone())
    };
    if let Some(e) = first(|c| &c.clash).or_else(|| first(|c| &c.unservable)) {
        return Err(e);
    }
    Ok(assemble_chunks(order, chunks, cloud.len()))
}

/// The chunk size of [`search_rows_raising`]'s parallel search.
const CHUNK: usize = 1024;

/// Per chunk of the search order: the concatenated rows, the length of each row, the raised
/// rows, the coincidence and the unservable row of lowest particle index found in the chunk.
struct Chunk {
    cols: Vec<usize>,
    lens: Vec<u32>,
    raised: Vec<(usize, f64)>,
    clash: Option<(usize, MsphError)>,
    unservable: Option<(usize, MsphError)>,
}

/// The rows of the chunks of `order` (rows in the order of `order`) placed by row index into
/// one pattern of `ncols` columns, and the raised rows by increasing row.
fn assemble_chunks(order: &[usize], chunks: Vec<Chunk>, ncols: usize) -> Raised {
    let n = order.len();
    let mut row_ptr = vec![0usize; n + 1];
    for (ids, ch) in order.chunks(CHUNK).zip(&chunks) {
        for (&i, &l) in ids.iter().zip(&ch.lens) {
            row_ptr[i + 1] = l as usize;
        }
    }
    for i in 0..n {
        row_ptr[i + 1] += row_ptr[i];
    }
    let mut col_idx = vec![0usize; row_ptr[n]];
    let mut raised = Vec::new();
    for (ids, ch) in order.chunks(CHUNK).zip(chunks) {
        let mut at = 0;
        for (&i, &l) in ids.iter().zip(&ch.lens) {
            let l = l as usize;
            col_idx[row_ptr[i]..row_ptr[i] + l].copy_from_slice(&ch.cols[at..at + l]);
            at += l;
        }
        raised.extend(ch.raised);
    }
    raised.sort_unstable_by_key(|r| r.0);
    // Each row is sorted by its gather and holds distinct points of the tree.
    (
        SparsityPattern::new_trusted(n, ncols, row_ptr, col_idx),
        raised,
    )
}

/// The distance from `x` to its `k`-th nearest other point of the tree (the `k + 1`-th nearest
/// point, `x` being one), `None` when it is zero or not a number (all coincide with `x`).
fn kth_nearest_in<const D: usize>(
    tree: &ImmutableKdTree<f64, D>,
    x: &[f64; D],
    k: usize,
) -> Option<f64> {
    let kk = std::num::NonZero::new(k + 1).expect("k + 1 > 0");
    let found = tree
        .query(x)
        .nearest_n::<SquaredEuclidean<f64>>(kk)
        .execute();
    let dk = found.last().map_or(0.0, |r| r.distance.sqrt());
    (dk > 0.0).then_some(dk)
}

/// The indices `0..positions.len()` sorted along a Morton (Z-order) curve through the bounding
/// box (21 bits per axis in 3D, 31 in 2D, 63 in 1D), ties broken by index: a deterministic order
/// in which consecutive particles are close in space.
pub(crate) fn spatial_order<const D: usize>(positions: &[[f64; D]]) -> Vec<usize> {
    let n = positions.len();
    let mut lo = [f64::INFINITY; D];
    let mut hi = [f64::NEG_INFINITY; D];
    for p in positions {
        for a in 0..D {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let bits: u32 = (63 / D as u32).min(63);
    let top = ((1u64 << bits) - 1) as f64;
    let scale: [f64; D] = std::array::from_fn(|a| {
        let w = hi[a] - lo[a];
        if w > 0.0 {
            top / w
        } else {
            0.0
        }
    });
    let mut keyed: Vec<(u64, usize)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let mut code = 0u64;
            let q: [u64; D] =
                std::array::from_fn(|a| (((p[a] - lo[a]) * scale[a]).clamp(0.0, top)) as u64);
            for b in (0..bits).rev() {
                for qa in &q {
                    code = (code << 1) | ((qa >> b) & 1);
                }
            }
            (code, i)
        })
        .collect();
    keyed.par_sort_unstable();
    debug_assert_eq!(keyed.len(), n);
    keyed.into_iter().map(|(_, i)| i).collect()
}

fn coincident<const D: usize>(
    cloud: &ExtendedCloud<D>,
    i: usize,
    j: usize,
    d: f64,
    h: f64,
) -> MsphError {
    let other = if j < cloud.n_real() {
        j
    } else {
        cloud.ghosts()[j - cloud.n_real()].source
    };
    MsphError::CoincidentParticles {
        particle: i,
        other,
        distance: d,
        h,
    }
}

/// The lists of [`find_neighbours`] by an all-pairs search, `O(n^2)`: a test reference, kept
/// public so that tests outside the crate (and an application's own) can check the k-d tree
/// search against it. Not meant for computations: it is quadratic in the particles and, unlike
/// [`find_neighbours`], does not refuse coincident particles.
pub fn find_neighbours_brute_force<const D: usize>(
    cloud: &ExtendedCloud<D>,
    support: f64,
    pair: PairSmoothing,
) -> SparsityPattern {
    let h = cloud.smoothing_lengths();
    let rows = (0..cloud.n_real()).map(|i| {
        let xi = cloud.positions()[i];
        (0..cloud.len())
            .filter(|&j| {
                let xj = cloud.positions()[j];
                let d2: f64 = (0..D).map(|a| (xj[a] - xi[a]).powi(2)).sum();
                let r = support * pair.pair(h[i], h[j]);
                d2 <= r * r
            })
            .collect::<Vec<_>>()
    });
    SparsityPattern::from_rows(cloud.len(), rows).expect("indices are in range")
}

/// Replaces rows of CSR arrays in place. `row_ptr` (the old layout, updated to the new one)
/// describes every array of `arrays`; `replaced` lists `(row, new length)` by increasing row, and
/// `fill(k, a, dst)` writes the new entries of the `k`-th replaced row into `dst`, its range of
/// array `a`. Where every new row start lies at or after the old one (rows that only grow, as
/// an enlarged support's do) each array is grown and its rows moved back to front: no second
/// copy of the arrays is made. Otherwise each array is rebuilt in turn (one extra array at a
/// time).
pub(crate) fn splice_in_place<T: Copy + Default>(
    row_ptr: &mut [usize],
    arrays: &mut [&mut Vec<T>],
    replaced: &[(usize, usize)],
    mut fill: impl FnMut(usize, usize, &mut [T]),
) {
    let n = row_ptr.len() - 1;
    let old = row_ptr.to_vec();
    let mut slot = vec![usize::MAX; n];
    for (k, &(i, _)) in replaced.iter().enumerate() {
        slot[i] = k;
    }
    for i in 0..n {
        let len = if slot[i] == usize::MAX {
            old[i + 1] - old[i]
        } else {
            replaced[slot[i]].1
        };
        row_ptr[i + 1] = row_ptr[i] + len;
    }
    let growing = (0..=n).all(|i| row_ptr[i] >= old[i]);
    // The untouched rows between two replaced ones move together: one copy per run of them.
    for (a, arr) in arrays.iter_mut().enumerate() {
        if growing {
            arr.resize(row_ptr[n], T::default());
            // Back to front: every row moves towards the end, so a run is copied before the
            // entries it overwrites are needed.
            let mut end = n;
            for k in (0..replaced.len()).rev() {
                let i = replaced[k].0;
                if row_ptr[i + 1] != old[i + 1] {
                    arr.copy_within(old[i + 1]..old[end], row_ptr[i + 1]);
                }
                fill(k, a, &mut arr[row_ptr[i]..row_ptr[i + 1]]);
                end = i;
            }
            // The rows before the first replaced one stay where they are.
        } else {
            let mut new = vec![T::default(); row_ptr[n]];
            let mut start = 0;
            for (k, &(i, _)) in replaced.iter().enumerate() {
                new[row_ptr[start]..row_ptr[i]].copy_from_slice(&arr[old[start]..old[i]]);
                fill(k, a, &mut new[row_ptr[i]..row_ptr[i + 1]]);
                start = i + 1;
            }
            new[row_ptr[start]..row_ptr[n]].copy_from_slice(&arr[old[start]..old[n]]);
            **arr = new;
        }
    }
}
