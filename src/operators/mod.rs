//! MSPH operators as sparse weight matrices.
//!
//! [`OperatorBuilder`] solves the moment system (Eqs. 2.5-2.10, see [`crate::moments`]) at every
//! particle for the outputs the problem asks for and nothing else, and stores each as the values
//! of a CSR matrix on the neighbour pattern: applying an operator is a sparse mat-vec.
//!
//! ```
//! use msph::prelude::*;
//!
//! // 41 equally spaced particles on [0, 1], h = 1.5 Delta, order 2 (MSPH).
//! let x: Vec<f64> = (0..41).map(|i| i as f64 / 40.0).collect();
//! let h = smoothing_lengths_1d(&x, 1.5)?;
//! let v = volumes_1d(&x, 0.0, 1.0)?;
//! let cloud = Cloud::new(x.iter().map(|&xi| [xi]).collect(), v, h)?;
//! let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
//!     .request(Derivative::D(0))
//!     .request(Derivative::Laplacian)
//!     .build()?;
//! // A quadratic is differentiated exactly, up to round-off, boundary particles included.
//! let f: Vec<f64> = x.iter().map(|&x| 1.0 + 2.0 * x + 3.0 * x * x).collect();
//! let fxx = ops.matrix(Derivative::Laplacian)?.mul_vec(&f);
//! assert!(fxx.iter().all(|&v| (v - 6.0).abs() < 1e-8));
//! # Ok::<(), msph::MsphError>(())
//! ```
//!
//! With mirror planes, ask for an operator *for a field of given parity*
//! ([`Operators::operator`]): the ghosts' weights are folded back onto their sources, and a field
//! held at a value `b` on a plane ([`Parity::OddAbout`]) gives an affine operator `W f + c`.
//!
//! # Sources and targets
//! [`OperatorBuilder::targets`] builds the same operators at arbitrary points (probes, points
//! between particles, stress points, a plotting grid, another cloud) from the particles, which
//! carry the field: `n_targets x n_sources` matrices, by the same moment system, kernel, mirror
//! planes, parities and quality rules. A staggered pair in 1D, velocity on the particles and its
//! gradient at the midpoints, with the velocity odd at `y = 0` and held at 1 on `y = 1`:
//!
//! ```
//! use msph::prelude::*;
//!
//! let y: Vec<f64> = (0..21).map(|i| i as f64 / 20.0).collect();
//! let h = smoothing_lengths_1d(&y, 1.5)?;
//! let cloud = Cloud::new(y.iter().map(|&v| [v]).collect(), volumes_1d(&y, 0.0, 1.0)?, h.clone())?;
//! // The stress points: midpoints, with the larger h of their two particles.
//! let mid: Vec<[f64; 1]> = y.windows(2).map(|w| [0.5 * (w[0] + w[1])]).collect();
//! let h_mid: Vec<f64> = h.windows(2).map(|w| w[0].max(w[1])).collect();
//! let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
//!     .mirror(MirrorPlane::new(0, 0.0))
//!     .mirror(MirrorPlane::new(0, 1.0))
//!     .targets(&mid, &h_mid)
//!     .request(Derivative::D(0))
//!     .build()?;
//! assert_eq!((ops.len(), ops.n_sources()), (20, 21));
//! let dv = ops.operator(Derivative::D(0), &[Parity::Odd, Parity::OddAbout(1.0)])?;
//! // v = y is odd at 0 and equals 1 at y = 1: its gradient, 1, is exact at every midpoint.
//! let v_y = dv.apply(&y);
//! assert!(v_y.iter().all(|&g| (g - 1.0).abs() < 1e-10));
//! # Ok::<(), msph::MsphError>(())
//! ```
//!
//! # Stages
//! The support stage ([`crate::support::Support`]) can be built once and reused for several
//! builds ([`OperatorBuilder::support`]); each build reports what it did per stencil
//! ([`Operators::reports`]) and in a summary ([`Operators::summary`]): the stencils whose support
//! the adaptive step enlarged ([`Adaptive`]), those that fell back to a lower order
//! ([`IllConditioned::FallBack`], only for outputs a lower order can estimate), those whose
//! quality still exceeds the limit, and the worst quality and where.
//!
//! ```
//! use msph::prelude::*;
//! use msph::validation::random_points;
//!
//! // 2000 uniformly random points in the unit square, volumes 1/n, h by the k-nearest rule.
//! let p = random_points::<2>(2000, 1);
//! let h = smoothing_lengths_knn(&p, 1.3)?;
//! let cloud = Cloud::new(p, vec![1.0 / 2000.0; 2000], h)?;
//! // Neighbour lists once (the default rule: at least 9 neighbours in 2D), mirror plane y = 0.
//! let opts = SupportOptions::default().mirror(MirrorPlane::new(1, 0.0));
//! let support = Support::new(&cloud, GaussianPolynomial.support(), &opts)?;
//! assert!(support.mean_neighbours() >= 10.0);
//! // Two builds on the same lists, on two threads.
//! let grad = OperatorBuilder::new(&cloud, &GaussianPolynomial).support(&support)
//!     .gradient().threads(2).build()?;
//! let lap = OperatorBuilder::new(&cloud, &GaussianPolynomial).support(&support)
//!     .request(Derivative::Laplacian).build()?;
//! println!("{}", lap.summary());
//! // A field even across y = 0 (zero normal derivative there): x^2 + y^2.
//! let f: Vec<f64> = cloud.positions().iter().map(|x| x[0] * x[0] + x[1] * x[1]).collect();
//! let l = lap.operator(Derivative::Laplacian, &[Parity::Even])?.apply(&f);
//! assert!(l.iter().all(|&v| (v - 4.0).abs() < 1e-6));
//! let g = grad.gradient(&[Parity::Even])?;
//! assert_eq!(g.len(), 2);
//! # Ok::<(), msph::MsphError>(())
//! ```

//! # Stability
//! Pointwise accuracy does not make an operator a PDE can use: a Laplacian whose spectrum
//! reaches into the right half-plane blows up a heat equation and stalls a Krylov solve. On
//! scattered clouds the moment system's Laplacian rows have negative neighbour weights at
//! almost every stencil, and the Dirichlet Laplacian of a uniformly random cloud has growing
//! modes. The stability pass of every 2D and 3D build ([`Stability::Positive`], the default)
//! replaces each row whose Gershgorin disc reaches into the right half-plane
//! ([`ParticleReport::gershgorin`]) by the positive least-norm stencil on its support, which
//! reproduces the cubics where a positive stencil can (second order on a scattered support)
//! and the quadratics elsewhere; with every interior row positive the Dirichlet Laplacian is
//! minus an M-matrix, with no eigenvalue in the right half-plane. Rows on a wall, whose
//! supports are one-sided, have no positive stencil and keep their weights (a boundary
//! condition replaces them); [`BuildSummary::not_positive_interior`] counts any other row left.
//! The measurements behind the choice are in `docs/STABILITY.md`
//! (`cargo run --release --example stability_table`).
//!
//! ```
//! use msph::audit::eigenvalues;
//! use msph::prelude::*;
//! use msph::validation::Scatter;
//!
//! // 400 uniformly random points inside the unit square and 84 points on its edges.
//! let mut p: Vec<[f64; 2]> = Scatter::Random { seed: 4 }.points(400);
//! p.retain(|x| x.iter().all(|&v| (0.005..=0.995).contains(&v)));
//! let n_inner = p.len();
//! for k in 0..21 {
//!     let s = k as f64 / 21.0;
//!     p.extend([[s, 0.0], [1.0, s], [1.0 - s, 1.0], [0.0, 1.0 - s]]);
//! }
//! let cloud = Cloud::from_positions(p)?;
//! let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
//!     .request(Derivative::Laplacian)
//!     .build()?;
//! assert_eq!(ops.summary().not_positive_interior, 0);
//! // The Dirichlet Laplacian: the edge points eliminated (their rows and columns dropped).
//! let l = ops.matrix(Derivative::Laplacian)?;
//! let rows: Vec<Vec<usize>> = (0..n_inner)
//!     .map(|i| l.row(i).0.iter().copied().filter(|&j| j < n_inner).collect())
//!     .collect();
//! let vals: Vec<f64> = (0..n_inner)
//!     .flat_map(|i| {
//!         let (c, w) = l.row(i);
//!         c.iter().zip(w).filter(|(j, _)| **j < n_inner).map(|(_, v)| *v).collect::<Vec<_>>()
//!     })
//!     .collect();
//! let pattern = SparsityPattern::from_rows(n_inner, rows).unwrap();
//! let inner = CsrMatrix::new(std::sync::Arc::new(pattern), vals);
//! let rightmost = eigenvalues(&inner)?.iter().map(|e| e.0).fold(f64::MIN, f64::max);
//! // No growing mode, and the rightmost eigenvalue near the continuous -2 pi^2 = -19.74.
//! assert!(rightmost < 0.0 && (rightmost / (-2.0 * std::f64::consts::PI.powi(2)) - 1.0).abs() < 0.05);
//! # Ok::<(), msph::MsphError>(())
//! ```

mod assemble;
mod builder;
mod derivative;
mod dispatch;
mod fit;
mod layer;
mod positive;
mod precision;
mod report;
mod settings;
mod stability;
mod stencil;

pub use builder::{OperatorBuilder, Serial};
pub use derivative::Derivative;
pub use report::{BuildSummary, ParticleReport};
pub use settings::{BuildSettings, Builder, Stage};
pub use stability::Stability;

use crate::error::{MsphError, Result};
use crate::neighbours::{Ghost, MirrorPlane, Parity};
use crate::sparse::{CsrMatrix, Scalar, SparsityPattern};
use rayon::prelude::*;
use std::sync::Arc;

/// What to do with a stencil whose moment matrix is singular, ill-conditioned, or short of
/// neighbours at the requested order, once the adaptive enlargement ([`Adaptive`]) has done
/// what it can.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum IllConditioned {
    /// Fail with [`MsphError::IllConditioned`] or [`MsphError::TooFewNeighbours`].
    #[default]
    Error,
    /// Build each output at that stencil at the highest lower Taylor order whose moment matrix
    /// passes and that can still estimate it: a first derivative from order 1 (CSPM), the value
    /// from order 1 or 0. An output no lower order can estimate (a second derivative or
    /// Laplacian below order 2, a first derivative below order 1) is an error
    /// ([`MsphError::FallBackImpossible`]), never a silent estimate. Reported per stencil
    /// ([`ParticleReport::order`]) and counted in [`Operators::summary`].
    FallBack,
}

/// The moment system a stencil solves: the paper's (Eq. 2.5), its weighted least-squares (GMLS)
/// form, or Eq. 2.5 in the interior with a least-squares fit one order higher where a boundary
/// truncates the support.
///
/// The least-squares form replaces the kernel's derivatives as test functions by the kernel
/// times the Taylor monomials, `Phi_alpha(j) = W_ij Theta_alpha(j)`: `F` then minimises
/// `sum_j W_ij V_j (f_j - Theta(j) . F)^2`. Both reproduce the basis exactly (Eq. 2.10) at the
/// same cost.
///
/// Where a support is truncated is told by its normalised first moment
/// `m_i = |sum_j W_ij V_j (x_j - x_i)| / (h_i sum_j W_ij V_j)`, the kernel-weighted centroid of
/// the support in units of `h_i` ([`ParticleReport::first_moment`]): 0 at an interior lattice
/// particle, about 0.55 for the Gaussian kernel on a flat wall, up to about 0.25 in the interior
/// of a uniformly random cloud. There a second derivative at order `p` is a one-sided difference
/// with an error `O(h^{p-1})`, one order below a lattice interior's, whatever the weights on
/// those points; the boundary fit ([`Self::BoundaryFit`]) solves the least-squares fit of order
/// `p + 1` there, enlarging the support by the adaptive step's factors until the fit has at
/// least 1.5 times as many points as unknowns and passes the condition and quality limits.
///
/// ```
/// use msph::operators::{MomentSystem, Stability};
/// use msph::prelude::*;
/// use msph::validation::{unit_box, CloudKind};
///
/// let b = unit_box::<2>(30, CloudKind::Uniform)?;
/// let h = smoothing_lengths_knn(&b.positions, 1.3)?;
/// let cloud = Cloud::new(b.positions, b.volumes, h)?;
/// // The 2D default: the wall particles (first moment above 0.3, third moment above 4) get
/// // the cubic fit, and so do the two rows inside them (the boundary layer). The moment
/// // system's own weights: the stability pass's positive refit off.
/// let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
///     .stability(Stability::Report)
///     .request(Derivative::Laplacian)
///     .build()?;
/// let s = ops.summary();
/// assert_eq!(s.system, MomentSystem::default_for(2));
/// assert!(s.least_squares > 4 * 29 && s.unfitted == 0);
/// // The first-moment test alone: the wall particles only.
/// let wall = OperatorBuilder::new(&cloud, &GaussianPolynomial)
///     .moment_system(MomentSystem::BoundaryFit { first_moment: MomentSystem::TRUNCATED })
///     .request(Derivative::Laplacian)
///     .build()?;
/// assert_eq!(wall.summary().least_squares, 4 * 29);
/// // A cubic's Laplacian is exact at the fitted particles, a quadratic's everywhere.
/// let f: Vec<f64> = cloud.positions().iter().map(|x| x[0] * x[0] * x[0] + x[1] * x[1]).collect();
/// let l = ops.matrix(Derivative::Laplacian)?.mul_vec(&f);
/// for (i, r) in ops.reports().iter().enumerate() {
///     if r.least_squares {
///         assert!((l[i] - (6.0 * cloud.positions()[i][0] + 2.0)).abs() < 1e-6);
///     }
/// }
/// // The paper's Eq. 2.5 everywhere.
/// let paper = OperatorBuilder::new(&cloud, &GaussianPolynomial)
///     .moment_system(MomentSystem::Kernel)
///     .request(Derivative::Laplacian)
///     .build()?;
/// assert_eq!(paper.summary().least_squares, 0);
/// # Ok::<(), msph::MsphError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum MomentSystem {
    /// Eq. 2.5 at every stencil (the paper's MSPH).
    Kernel,
    /// The least-squares form of order `p` at every stencil.
    LeastSquares,
    /// Eq. 2.5 where the first moment is at most `first_moment`; the least-squares fit of order
    /// `p + 1` (for `p = 1, 2`) where it exceeds it. A stencil where no such fit passes within
    /// the adaptive step's limit keeps Eq. 2.5 and is counted in
    /// [`BuildSummary::unfitted`].
    BoundaryFit {
        /// The threshold on [`ParticleReport::first_moment`].
        first_moment: f64,
    },
    /// [`Self::BoundaryFit`], and the fit also where the Laplacian's leading truncation term,
    /// the third moment of its Eq. 2.5 weights ([`ParticleReport::third_moment`]), exceeds
    /// `third_moment`: the walls of scattered clouds, whose first moment a local cluster can
    /// hide, and the worst interior stencils of random clouds.
    TruncationFit {
        /// The threshold on [`ParticleReport::first_moment`].
        first_moment: f64,
        /// The threshold on [`ParticleReport::third_moment`].
        third_moment: f64,
        /// The boundary layer: the fit also at the particles whose support holds a particle
        /// whose first moment exceeds `layer` (a wall particle); infinite: no layer. Built
        /// only for the particles' own operators (not at target points).
        layer: f64,
    },
}

impl MomentSystem {
    /// The default first-moment threshold of [`Self::BoundaryFit`]: 0.3, above the interior of
    /// every validation cloud (random clouds reach about 0.25) and below a particle on a flat
    /// wall (0.55).
    pub const TRUNCATED: f64 = 0.3;

    /// The default third-moment threshold of [`Self::TruncationFit`]: 4. A lattice wall has
    /// 4.5-6.4 (2D) and above 6 (3D); one row in 0.75-1 (2D) and 0.3-0.5 (3D). The interiors
    /// of uniformly random clouds have an RMS of about 1.1 and exceed 4 at about 1 stencil in
    /// 100; their largest Laplacian errors sit at 5-18. Measured on the validation clouds at
    /// 1e5 points (docs/VALIDATION.md Sec. 5): a threshold of 3 fits 2-3 times as many
    /// stencils as 5 for max/RMS ratios of 6-12 against 9-18.
    pub const THIRD_MOMENT: f64 = 4.0;

    /// The default of a `dim`-dimensional build: [`Self::Kernel`] in 1D (the paper's scheme and
    /// its numbers); in 2D and 3D [`Self::TruncationFit`] with the thresholds
    /// [`Self::TRUNCATED`] and [`Self::THIRD_MOMENT`], and in 2D the boundary layer around the
    /// particles whose first moment exceeds [`Self::TRUNCATED`]. 3D builds have no layer: one
    /// row in from a 3D lattice wall the third moment is at most 0.5 and the max/RMS ratio of
    /// the lattice at 1e6 is 11 without it, while on random clouds the layer triples the fits.
    pub fn default_for(dim: usize) -> Self {
        match dim {
            1 => Self::Kernel,
            2 => Self::TruncationFit {
                first_moment: Self::TRUNCATED,
                third_moment: Self::THIRD_MOMENT,
                layer: Self::TRUNCATED,
            },
            _ => Self::TruncationFit {
                first_moment: Self::TRUNCATED,
                third_moment: Self::THIRD_MOMENT,
                layer: f64::INFINITY,
            },
        }
    }

    /// This system without the boundary layer of [`Self::TruncationFit`] (the others
    /// unchanged): for builds whose rows' neighbours may lack part of their own supports, such
    /// as a rank's owned and halo particles in a distributed build, where a halo particle's
    /// first moment depends on particles beyond the halo.
    pub fn without_layer(self) -> Self {
        match self {
            Self::TruncationFit {
                first_moment,
                third_moment,
                ..
            } => Self::TruncationFit {
                first_moment,
                third_moment,
                layer: f64::INFINITY,
            },
            s => s,
        }
    }

    /// The first- and third-moment thresholds of the fit, if any.
    pub(super) fn fit_thresholds(&self) -> Option<(f64, f64)> {
        match *self {
            Self::BoundaryFit { first_moment } => Some((first_moment, f64::INFINITY)),
            Self::TruncationFit {
                first_moment,
                third_moment,
                ..
            } => Some((first_moment, third_moment)),
            _ => None,
        }
    }

    /// The first-moment threshold of the boundary layer's wall particles, if any.
    pub(super) fn layer_threshold(&self) -> Option<f64> {
        match *self {
            Self::TruncationFit { layer, .. } if layer.is_finite() => Some(layer),
            _ => None,
        }
    }

    pub(crate) fn check(&self) -> Result<()> {
        match self.fit_thresholds() {
            Some((t, _)) if t.is_nan() || t < 0.0 => Err(MsphError::BadParameter {
                name: "first-moment threshold",
                value: t,
                why: "must be a number at least 0 (a centroid offset in units of h)",
            }),
            Some((_, t)) if t.is_nan() || t < 0.0 => Err(MsphError::BadParameter {
                name: "third-moment threshold",
                value: t,
                why:
                    "must be a number at least 0 (a truncation coefficient, 0.6 on a lattice wall)",
            }),
            _ => match self.layer_threshold() {
                Some(t) if t < 0.0 => Err(MsphError::BadParameter {
                    name: "boundary-layer threshold",
                    value: t,
                    why: "must be at least 0 (a first moment), or infinite for no layer",
                }),
                _ if matches!(self, Self::TruncationFit { layer, .. } if layer.is_nan()) => {
                    Err(MsphError::BadParameter {
                        name: "boundary-layer threshold",
                        value: f64::NAN,
                        why: "must be at least 0 (a first moment), or infinite for no layer",
                    })
                }
                _ => Ok(()),
            },
        }
    }
}

/// What to do with a stencil that passes the condition test but whose quality
/// ([`ParticleReport::quality`]) still exceeds the limit after enlargement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum PoorQuality {
    /// Keep the stencil of least predicted truncation bound among those tried, mark it
    /// ([`ParticleReport::poor`]) and count it in [`Operators::summary`].
    #[default]
    Report,
    /// Fail with [`MsphError::PoorStencil`].
    Error,
}

impl PoorQuality {
    /// The default of a `dim`-dimensional build: [`Self::Report`] in 1D (the paper's clouds
    /// build as they always did, a poor stencil counted in the summary), [`Self::Error`] in 2D
    /// and 3D, where the adaptive step has already enlarged the stencil up to its limit (no
    /// stencil of the validation clouds, random, Halton, clustered, lattice, jittered, 1e3 to
    /// 1e6, gets there).
    pub fn default_for(dim: usize) -> Self {
        if dim == 1 {
            Self::Report
        } else {
            Self::Error
        }
    }
}

/// The adaptive step of the support: where a stencil fails (too few neighbours, an
/// ill-conditioned moment matrix, or a quality above the limit), its `h_i` is multiplied by
/// `growth` and its support gathered again, up to `max_growth` times the rule's `h_i`. The rule's
/// lists are kept everywhere else; each stencil's growth is in [`ParticleReport::growth`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Adaptive {
    /// The factor per step (default 1.25).
    pub growth: f64,
    /// The largest total growth (default 2).
    pub max_growth: f64,
}

impl Default for Adaptive {
    fn default() -> Self {
        Self {
            growth: 1.25,
            max_growth: 2.0,
        }
    }
}

impl Adaptive {
    /// The default of a `dim`-dimensional build: off in 1D (the paper's clouds keep the
    /// paper's h, and a failing stencil is an error that names it), [`Adaptive::default`] in 2D
    /// and 3D.
    pub fn default_for(dim: usize) -> Option<Self> {
        (dim > 1).then(Self::default)
    }
    /// Steps of `growth` up to `max_growth`.
    pub fn new(growth: f64, max_growth: f64) -> Self {
        Self { growth, max_growth }
    }
    fn check(&self) -> Result<()> {
        if !(self.growth.is_finite() && self.growth > 1.0) {
            return Err(MsphError::BadParameter {
                name: "adaptive growth",
                value: self.growth,
                why: "must exceed 1",
            });
        }
        if !(self.max_growth.is_finite() && self.max_growth >= 1.0) {
            return Err(MsphError::BadParameter {
                name: "adaptive max growth",
                value: self.max_growth,
                why: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// The particle an error names (`usize::MAX` for errors that name none), to report the lowest.
pub(crate) fn error_particle(e: &MsphError) -> usize {
    match e {
        MsphError::NonFinitePosition { particle, .. }
        | MsphError::BadSmoothingLength { particle, .. }
        | MsphError::BadVolume { particle, .. }
        | MsphError::CoincidentParticles { particle, .. }
        | MsphError::TooFewNeighbours { particle, .. }
        | MsphError::IllConditioned { particle, .. }
        | MsphError::PoorStencil { particle, .. }
        | MsphError::FallBackImpossible { particle, .. }
        | MsphError::Unservable { particle, .. } => *particle,
        MsphError::AtTarget { target, .. } => *target,
        _ => usize::MAX,
    }
}

/// Operator weights on the neighbour pattern of the real particles over the extended cloud,
/// stored in `T`: `f64` as built, `f32` through [`Self::to_scalar`] (solved in `f64`, rounded
/// once; see [`crate::sparse`] for the memory and the error this costs).
#[derive(Clone, Debug)]
pub struct Operators<const D: usize, T = f64> {
    n_rows: usize,
    n_real: usize,
    ghosts: Vec<Ghost>,
    planes: Vec<MirrorPlane>,
    pattern: Arc<SparsityPattern>,
    weights: Vec<(Derivative, Vec<T>)>,
    reports: Vec<ParticleReport>,
    order: usize,
    summary: BuildSummary,
}

/// An operator from the real particles (the sources) to the stencils' centres (the particles
/// themselves, or target points): `apply(f) = matrix f + offset`. The offset is zero unless a
/// field is held at a nonzero value on a mirror plane ([`Parity::OddAbout`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Operator {
    /// The weights, `n_rows x n_sources`.
    pub matrix: CsrMatrix,
    /// The affine part, one entry per row (all zero when no field value is held).
    pub offset: Vec<f64>,
}

impl Operator {
    /// `out = matrix f + offset`.
    ///
    /// # Panics
    /// If `f` does not have one entry per source or `out` one per row (a wrong length is a
    /// programming error in the caller's time loop, where a `Result` per product would cost
    /// every caller a branch; [`Operators::apply_into`] is the checked form).
    pub fn apply_into(&self, f: &[f64], out: &mut [f64]) {
        self.matrix.mul_vec_into(f, out);
        for (o, c) in out.iter_mut().zip(&self.offset) {
            *o += c;
        }
    }
    /// `matrix f + offset` as a new vector.
    ///
    /// # Panics
    /// If `f` does not have one entry per source.
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.matrix.nrows()];
        self.apply_into(f, &mut out);
        out
    }
}

impl<const D: usize, T: Scalar> Operators<D, T> {
    /// Number of rows: the particles, or the target points of
    /// [`OperatorBuilder::targets`].
    pub fn len(&self) -> usize {
        self.n_rows
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.n_rows == 0
    }
    /// Number of sources (real particles): the columns of [`Self::operator`].
    pub fn n_sources(&self) -> usize {
        self.n_real
    }
    /// The counts of the build: stencils enlarged, fallen back, of poor quality, the worst
    /// quality and condition and where (print it: its `Display` is one paragraph).
    pub fn summary(&self) -> &BuildSummary {
        &self.summary
    }
    /// The Taylor order requested.
    pub fn order(&self) -> usize {
        self.order
    }
    /// The neighbour pattern: real particles by extended cloud (real then ghosts).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The ghosts, in the order of the extended cloud's columns after the real particles.
    pub fn ghosts(&self) -> &[Ghost] {
        &self.ghosts
    }
    /// What the build found at each stencil (particle or target).
    pub fn reports(&self) -> &[ParticleReport] {
        &self.reports
    }
    /// The outputs built.
    pub fn derivatives(&self) -> impl Iterator<Item = Derivative> + '_ {
        self.weights.iter().map(|(d, _)| *d)
    }

    /// The raw weights of `d` over the extended cloud, on [`Self::pattern`].
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] if `d` was not requested.
    pub fn raw(&self, d: Derivative) -> Result<CsrMatrix<T>> {
        Ok(CsrMatrix::from_values(
            self.pattern.clone(),
            self.values(d)?.to_vec(),
        ))
    }

    fn values(&self, d: Derivative) -> Result<&[T]> {
        let d = d.canonical();
        self.weights
            .iter()
            .find(|(k, _)| *k == d)
            .map(|(_, v)| v.as_slice())
            .ok_or(MsphError::BadParameter {
                name: "derivative not requested at build",
                value: d.degree() as f64,
                why: "request it from the OperatorBuilder",
            })
    }

    /// The operator for a field whose parity across mirror plane `k` is `parity[k]`: each
    /// ghost's weight is added to its source (times -1 for odd parity), and `2 b` times it to the
    /// offset for [`Parity::OddAbout`]`(b)`. The fold is summed in `f64` (from `f32` weights,
    /// the rounded weights widened); for an `f32` operator rounded once after the fold, fold
    /// the `f64` weights and round the result ([`CsrMatrix::to_scalar`]).
    ///
    /// # Errors
    /// `d` not requested, or `parity.len()` not the number of planes.
    pub fn operator(&self, d: Derivative, parity: &[Parity]) -> Result<Operator> {
        if parity.len() != self.planes.len() {
            return Err(MsphError::LengthMismatch {
                what: "parities (one per mirror plane)",
                expected: self.planes.len(),
                found: parity.len(),
            });
        }
        let w = self.values(d)?;
        let n = self.n_real;
        let mut row_ptr = Vec::with_capacity(self.n_rows + 1);
        row_ptr.push(0);
        let mut col_idx = Vec::with_capacity(self.pattern.nnz());
        let mut values = Vec::with_capacity(self.pattern.nnz());
        let mut offset = vec![0.0; self.n_rows];
        let mut folded: Vec<(usize, f64)> = Vec::new();
        for (i, off) in offset.iter_mut().enumerate() {
            folded.clear();
            for k in self.pattern.row_range(i) {
                let (c, wk) = (self.pattern.col_idx()[k], w[k].into_f64());
                if c < n {
                    folded.push((c, wk));
                } else {
                    let g = self.ghosts[c - n];
                    match parity[g.plane] {
                        Parity::Even => folded.push((g.source, wk)),
                        Parity::Odd => folded.push((g.source, -wk)),
                        Parity::OddAbout(bv) => {
                            folded.push((g.source, -wk));
                            *off += 2.0 * bv * wk;
                        }
                    }
                }
            }
            folded.sort_by_key(|e| e.0);
            for &(c, v) in folded.iter() {
                if col_idx.len() > row_ptr[i] && *col_idx.last().expect("nonempty") == c {
                    *values.last_mut().expect("nonempty") += v;
                } else {
                    col_idx.push(c);
                    values.push(v);
                }
            }
            row_ptr.push(col_idx.len());
        }
        let pattern = SparsityPattern::new(self.n_rows, n, row_ptr, col_idx)
            .expect("folded rows are sorted and unique");
        Ok(Operator {
            matrix: CsrMatrix::new(Arc::new(pattern), values),
            offset,
        })
    }

    /// The weights of `d`, one per entry of [`Self::pattern`] (row `i` holds the weights of
    /// particle `i` on its neighbours over the extended cloud), without copying them.
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] if `d` was not requested.
    pub fn weights(&self, d: Derivative) -> Result<&[T]> {
        self.values(d)
    }

    /// `out = W f` for the output `d`, without forming a [`CsrMatrix`] (no copy of the weights),
    /// when the operators were built without mirror planes. `f` has one entry per source, `out`
    /// one per row; the sum is in `f64` whatever the weights' scalar.
    ///
    /// # Errors
    /// `d` not requested, mirror planes present (use [`Self::operator`]), or lengths of `f` or
    /// `out` not the number of particles.
    pub fn apply_into(&self, d: Derivative, f: &[f64], out: &mut [f64]) -> Result<()> {
        self.no_planes()?;
        let w = self.values(d)?;
        for (what, len, expected) in [
            ("field values (one per source)", f.len(), self.n_real),
            ("output values (one per row)", out.len(), self.n_rows),
        ] {
            if len != expected {
                return Err(MsphError::LengthMismatch {
                    what,
                    expected,
                    found: len,
                });
            }
        }
        let p = &*self.pattern;
        let (row_ptr, col_idx) = (p.row_ptr(), p.col_idx());
        const CHUNK: usize = 4096;
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
            let start = c * CHUNK;
            for (k, oi) in o.iter_mut().enumerate() {
                let r = row_ptr[start + k]..row_ptr[start + k + 1];
                *oi = col_idx[r.clone()]
                    .iter()
                    .zip(&w[r])
                    .map(|(&j, &wj)| wj.into_f64() * f[j])
                    .sum();
            }
        });
        Ok(())
    }

    /// All outputs as `n x n` matrices sharing one pattern, consuming the operators so that the
    /// weights are moved, not copied (for operators built without mirror planes).
    ///
    /// # Errors
    /// Mirror planes present (use [`Self::operator`] with parities).
    pub fn into_matrices(self) -> Result<Vec<(Derivative, CsrMatrix<T>)>> {
        self.no_planes()?;
        let pattern = self.pattern;
        Ok(self
            .weights
            .into_iter()
            .map(|(d, w)| (d, CsrMatrix::from_values(pattern.clone(), w)))
            .collect())
    }

    fn no_planes(&self) -> Result<()> {
        if self.planes.is_empty() {
            Ok(())
        } else {
            Err(MsphError::LengthMismatch {
                what: "parities (use Operators::operator with one per mirror plane)",
                expected: self.planes.len(),
                found: 0,
            })
        }
    }

    /// The gradient operators (the `D` first derivatives, requested together with
    /// [`OperatorBuilder::gradient`]) for a field of the given parities.
    ///
    /// # Errors
    /// As [`Self::operator`].
    pub fn gradient(&self, parity: &[Parity]) -> Result<Vec<Operator>> {
        (0..D)
            .map(|a| self.operator(Derivative::D(a), parity))
            .collect()
    }

    /// The `n_rows x n_sources` weight matrix of `d` when the operators were built without
    /// mirror planes.
    ///
    /// # Errors
    /// `d` not requested, or mirror planes present (use [`Self::operator`] with parities).
    pub fn matrix(&self, d: Derivative) -> Result<CsrMatrix<T>> {
        self.no_planes()?;
        let w = self.values(d)?;
        Ok(CsrMatrix::from_values(self.pattern.clone(), w.to_vec()))
    }
}
