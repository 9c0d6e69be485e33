//! Support selection: who the neighbours of each particle are, as a stage of its own.
//!
//! A [`Support`] holds the extended cloud (real particles and their mirror ghosts), the
//! smoothing lengths the chosen [`SupportRule`] gives, the k-d tree and the neighbour lists in
//! compressed rows. It is built once, can be inspected ([`Support::neighbours`],
//! [`Support::pattern`], [`Support::search_seconds`]) and handed to several
//! [`OperatorBuilder`](crate::operators::OperatorBuilder)s
//! ([`OperatorBuilder::support`](crate::operators::OperatorBuilder::support)).
//!
//! The rules, with `R` the kernel's support in units of h (2 for the crate's kernels), so that
//! particle `i` sees the points within `R h_i`:
//! - [`SupportRule::Given`]: the cloud's own smoothing lengths, unchanged.
//! - [`SupportRule::Spacing1d`]: the paper's rule `h_i = c Delta_i` (Sec. 3.2, 1D only, see
//!   [`smoothing_lengths_1d`]).
//! - [`SupportRule::Radius`]: one support radius `r` for every particle, `h_i = r / R`.
//! - [`SupportRule::NeighbourCount`]: the rule of least-squares meshless codes (GMLS,
//!   Compadre): `R h_i = margin * d_k(i)`, `d_k(i)` the distance from `i` to its `k`-th nearest
//!   other particle, so that every support holds at least `k` points strictly inside it.
//! - [`SupportRule::AtLeast`]: the cloud's `h_i`, raised where needed to
//!   `R h_i >= margin * d_k(i)`: on clouds where the given rule already gives `k` neighbours
//!   nothing changes, and clustered particles get the neighbours they lack. This is the default
//!   in 2D and 3D ([`SupportRule::default_for`]), with `k = ceil(1.5 n_basis)` (9 in 2D, 15 in
//!   3D at order 2) and `margin = 1.1`: on lattices and the README's k-nearest rule
//!   (`c = 1.3` in 2D, 1.0 in 3D) no h changes, on uniformly random clouds the clustered
//!   particles, which had as few as 5 neighbours for 6 unknowns, get at least 9.
//!
//! The count `k` uses the real particles only: near a mirror plane the ghosts only add to it.

use crate::cloud::{smoothing_lengths_1d, Cloud};
use crate::error::{MsphError, Result};
use crate::knn::knn_distances;
use crate::moments::system_size;
use crate::monomorphic::{cast_ref, dispatch};
use crate::neighbours::{
    build_tree, search_rows, search_rows_raising, spatial_order, ExtendedCloud, MirrorPlane,
    PairSmoothing, Raise,
};
use crate::sparse::SparsityPattern;
use kiddo::ImmutableKdTree;
use std::sync::Arc;
use std::time::Instant;

/// How the smoothing lengths, and with them the supports, are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SupportRule {
    /// The cloud's smoothing lengths as given.
    Given,
    /// The paper's 1D rule `h_i = c Delta_i` (1D clouds only).
    Spacing1d {
        /// The factor `c` (1.5 in the paper).
        c: f64,
    },
    /// The same support radius `r` (in length units) for every particle: `h_i = r / R`.
    Radius(f64),
    /// `R h_i = margin * d_k(i)`, the cloud's h ignored.
    NeighbourCount {
        /// The number of other particles every support must hold.
        k: usize,
        /// The factor on the distance to the `k`-th neighbour (at least 1; above 1 puts the
        /// `k`-th neighbour strictly inside, where the kernel does not vanish).
        margin: f64,
    },
    /// The cloud's `h_i`, raised to `margin * d_k(i) / R` where that is larger.
    AtLeast {
        /// The number of other particles every support must hold.
        k: usize,
        /// The factor on the distance to the `k`-th neighbour.
        margin: f64,
    },
}

impl SupportRule {
    /// The default for a `dim`-dimensional cloud at Taylor order `order`: [`Self::Given`] in 1D
    /// (the paper's clouds, whose h the user gives by [`smoothing_lengths_1d`]); in 2D and 3D
    /// [`Self::AtLeast`] with `k = ceil(1.5 n_basis)` (a safety factor 1.5 on the unknowns of the
    /// moment system, as least-squares codes use) and `margin = 1.1`.
    ///
    /// Chosen on uniformly random clouds of 1e4 and 1e5 points (docs/VALIDATION.md): with
    /// `k = n_basis` some clustered stencils stay poor; with `k = 2 n_basis`, `margin = 1.25`
    /// the h of lattice and graded clouds grows too (3D lattice interior Laplacian error
    /// 6.1e-3 against 5.2e-3, the graded boundary value order falls below 2.7), while
    /// `1.5 n_basis`, `1.1` leaves them exactly as they were.
    pub fn default_for(dim: usize, order: usize) -> Self {
        if dim == 1 {
            Self::Given
        } else {
            Self::AtLeast {
                k: (3 * system_size(dim, order)).div_ceil(2),
                margin: 1.1,
            }
        }
    }

    /// The smoothing lengths this rule gives the cloud, for a kernel of support `R = support`.
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] for a non-positive radius or margin below 1, or
    /// [`SupportRule::Spacing1d`] outside 1D; [`MsphError::Unservable`] when the cloud has no
    /// more than `k` particles or a particle's `k`-th neighbour coincides with it.
    pub fn smoothing_lengths<const D: usize>(
        &self,
        cloud: &Cloud<D>,
        support: f64,
    ) -> Result<Vec<f64>> {
        match *self {
            Self::Given => Ok(cloud.smoothing_lengths().to_vec()),
            Self::Spacing1d { c } => {
                if D != 1 {
                    return Err(MsphError::BadParameter {
                        name: "SupportRule::Spacing1d dimension",
                        value: D as f64,
                        why: "the paper's spacing rule is for 1D clouds; use NeighbourCount or AtLeast",
                    });
                }
                let x: Vec<f64> = cloud.positions().iter().map(|p| p[0]).collect();
                smoothing_lengths_1d(&x, c)
            }
            Self::Radius(r) => {
                if !(r.is_finite() && r > 0.0) {
                    return Err(MsphError::BadParameter {
                        name: "support radius",
                        value: r,
                        why: "must be a positive finite length",
                    });
                }
                Ok(vec![r / support; cloud.len()])
            }
            Self::NeighbourCount { k, margin } | Self::AtLeast { k, margin } => {
                if !(margin.is_finite() && margin >= 1.0) {
                    return Err(MsphError::BadParameter {
                        name: "support margin",
                        value: margin,
                        why: "must be at least 1 (the k-th neighbour inside the support)",
                    });
                }
                let d = knn_distances(cloud.positions(), k)?;
                let keep = matches!(self, Self::AtLeast { .. });
                Ok(d.iter()
                    .zip(cloud.smoothing_lengths())
                    .map(|(&dk, &h)| {
                        let need = margin * dk / support;
                        if keep {
                            h.max(need)
                        } else {
                            need
                        }
                    })
                    .collect())
            }
        }
    }
}

/// The support stage: extended cloud, smoothing lengths, k-d tree and neighbour lists.
#[derive(Clone, Debug)]
pub struct Support<const D: usize> {
    ext: ExtendedCloud<D>,
    tree: Arc<ImmutableKdTree<f64, D>>,
    pattern: Arc<SparsityPattern>,
    visit: Vec<usize>,
    radius: f64,
    pair: PairSmoothing,
    rule: SupportRule,
    reach_growth: f64,
    search_seconds: f64,
}

/// What a [`Support`] is built with.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SupportOptions {
    /// The smoothing-length rule (default [`SupportRule::default_for`] the cloud's dimension at
    /// order 2).
    pub rule: Option<SupportRule>,
    /// The mirror planes.
    pub planes: Vec<MirrorPlane>,
    /// The pair smoothing length rule.
    pub pair: PairSmoothing,
    /// The largest growth of any `h_i` later steps may ask for (the adaptive enlargement of the
    /// operator builder): ghosts are made within `R h_max` times it of each plane (default 2,
    /// the default [`Adaptive`](crate::operators::Adaptive) limit; a build on this support caps
    /// its growth at it).
    pub reach_growth: f64,
}

impl Default for SupportOptions {
    fn default() -> Self {
        Self {
            rule: None,
            planes: Vec::new(),
            pair: PairSmoothing::Gather,
            reach_growth: 2.0,
        }
    }
}

impl SupportOptions {
    /// Default options with the given rule.
    pub fn with_rule(rule: SupportRule) -> Self {
        Self {
            rule: Some(rule),
            ..Self::default()
        }
    }
    /// Adds a mirror plane.
    pub fn mirror(mut self, plane: MirrorPlane) -> Self {
        self.planes.push(plane);
        self
    }
    /// The pair smoothing rule.
    pub fn pair_smoothing(mut self, pair: PairSmoothing) -> Self {
        self.pair = pair;
        self
    }
}

impl<const D: usize> Support<D> {
    /// Applies the rule, mirrors the cloud across the planes and gathers the neighbour lists
    /// (k-d tree, in parallel on rayon's current pool) for a kernel of support `R = support`.
    ///
    /// # Errors
    /// As [`SupportRule::smoothing_lengths`], [`ExtendedCloud::new`] (including a mirror plane
    /// inside the cloud) and [`crate::neighbours::find_neighbours`] (coincident particles).
    pub fn new(cloud: &Cloud<D>, support: f64, options: &SupportOptions) -> Result<Self> {
        dispatch!(
            D,
            new_1d,
            new_2d,
            new_3d,
            (cast_ref(cloud), support, options)
        )
    }

    /// [`Self::new`] at the concrete dimension (compiled once here: `crate::monomorphic`).
    pub(crate) fn new_concrete(
        cloud: &Cloud<D>,
        support: f64,
        options: &SupportOptions,
    ) -> Result<Self> {
        let t0 = Instant::now();
        let rule = options.rule.unwrap_or(SupportRule::default_for(D, 2));
        let growth = options.reach_growth.max(1.0);
        let n = cloud.len();
        let visit = spatial_order(cloud.positions());
        // AtLeast with gather pairs: search with the given h, and raise h only at the rows that
        // hold fewer than k other points within R h_i / margin (no k-nearest query elsewhere).
        let quick = match rule {
            SupportRule::AtLeast { k, margin } if options.pair == PairSmoothing::Gather => {
                if !(margin.is_finite() && margin >= 1.0) {
                    return Err(MsphError::BadParameter {
                        name: "support margin",
                        value: margin,
                        why: "must be at least 1 (the k-th neighbour inside the support)",
                    });
                }
                if n > 0 && n <= k {
                    // The typed error of a cloud too small for k neighbours.
                    knn_distances(cloud.positions(), k)?;
                }
                let reach = support * cloud.h_max() * growth;
                let mut ext = ExtendedCloud::new(cloud, &options.planes, reach)?;
                let tree = build_tree(&ext)?;
                let h0 = cloud.smoothing_lengths();
                let raise = Raise {
                    k,
                    count_factor: support / margin,
                    scale: margin / support,
                };
                let (pattern, raised) = search_rows_raising(
                    &tree,
                    &ext,
                    &ext.positions()[..n],
                    h0,
                    true,
                    support,
                    options.pair,
                    &visit,
                    Some(raise),
                )?;
                // Without planes there are no ghosts to reach; with planes the ghosts were made
                // for the largest given h.
                let reach_ok =
                    options.planes.is_empty() || raised.iter().all(|&(_, h)| h <= cloud.h_max());
                if reach_ok {
                    ext.set_smoothing_lengths(&raised);
                    Some((ext, tree, pattern))
                } else {
                    // A raised h beyond the largest given one: the ghosts' reach must grow; the
                    // full path below.
                    None
                }
            }
            _ => None,
        };
        let (ext, tree, pattern) = match quick {
            Some(t) => t,
            None => {
                let h = rule.smoothing_lengths(cloud, support)?;
                let cloud_h = if rule == SupportRule::Given {
                    std::borrow::Cow::Borrowed(cloud)
                } else {
                    std::borrow::Cow::Owned(Cloud::new(
                        cloud.positions().to_vec(),
                        cloud.volumes().to_vec(),
                        h,
                    )?)
                };
                let reach = support * cloud_h.h_max() * growth;
                let ext = ExtendedCloud::new(&cloud_h, &options.planes, reach)?;
                let tree = build_tree(&ext)?;
                let pattern = search_rows(
                    &tree,
                    &ext,
                    &ext.positions()[..n],
                    &ext.smoothing_lengths()[..n],
                    true,
                    support,
                    options.pair,
                    &visit,
                )?;
                (ext, tree, pattern)
            }
        };
        Ok(Self {
            ext,
            tree: Arc::new(tree),
            pattern: Arc::new(pattern),
            visit,
            radius: support,
            pair: options.pair,
            rule,
            reach_growth: growth,
            search_seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// The real particles followed by their ghosts, with the smoothing lengths of the rule.
    pub fn extended(&self) -> &ExtendedCloud<D> {
        &self.ext
    }
    /// The smoothing lengths of the real particles after the rule.
    pub fn smoothing_lengths(&self) -> &[f64] {
        &self.ext.smoothing_lengths()[..self.ext.n_real()]
    }
    /// The neighbour lists: row `i` holds the neighbours of real particle `i` (itself included)
    /// over the extended cloud.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    pub(crate) fn pattern_arc(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }
    /// Moves the neighbour lists out (a build that owns its support edits them in place),
    /// leaving rows without neighbours.
    pub(crate) fn take_pattern(&mut self) -> Arc<SparsityPattern> {
        let n = self.pattern.nrows();
        let empty = SparsityPattern::new(n, self.pattern.ncols(), vec![0; n + 1], Vec::new())
            .expect("empty rows");
        std::mem::replace(&mut self.pattern, Arc::new(empty))
    }
    pub(crate) fn tree(&self) -> &ImmutableKdTree<f64, D> {
        &self.tree
    }
    pub(crate) fn visit_order(&self) -> &[usize] {
        &self.visit
    }
    /// The neighbours of real particle `i` over the extended cloud.
    pub fn neighbours(&self, i: usize) -> &[usize] {
        self.pattern.row(i)
    }
    /// The kernel support `R` (in units of h) the lists were gathered for.
    pub fn kernel_support(&self) -> f64 {
        self.radius
    }
    /// The pair smoothing rule the lists were gathered with.
    pub fn pair(&self) -> PairSmoothing {
        self.pair
    }
    /// The rule applied.
    pub fn rule(&self) -> SupportRule {
        self.rule
    }
    /// The largest later growth of an `h_i` the ghosts were made for.
    pub fn reach_growth(&self) -> f64 {
        self.reach_growth
    }
    /// Wall time of the rule, the mirroring and the neighbour search, in seconds.
    pub fn search_seconds(&self) -> f64 {
        self.search_seconds
    }
    /// Mean number of neighbours per particle (itself and ghosts included).
    pub fn mean_neighbours(&self) -> f64 {
        self.pattern.nnz() as f64 / self.pattern.nrows().max(1) as f64
    }
}

// `Support::new` compiled once per dimension (`crate::monomorphic`).
fn new_1d(c: &Cloud<1>, r: f64, o: &SupportOptions) -> Result<Support<1>> {
    Support::new_concrete(c, r, o)
}

fn new_2d(c: &Cloud<2>, r: f64, o: &SupportOptions) -> Result<Support<2>> {
    Support::new_concrete(c, r, o)
}

fn new_3d(c: &Cloud<3>, r: f64, o: &SupportOptions) -> Result<Support<3>> {
    Support::new_concrete(c, r, o)
}
