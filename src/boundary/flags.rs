//! Per-particle boundary flags beside a [`Cloud`], and the unit-box clouds with boundary
//! points.

use crate::cloud::Cloud;
use crate::error::{MsphError, Result};
use crate::validation::{unit_box, CloudKind, Scatter};

/// What a particle is for a boundary-value problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Flag<const D: usize> {
    /// Inside the domain: the PDE holds there.
    Interior,
    /// On the boundary, with the outward unit normal of the domain there (at a corner of a
    /// box: the normalised sum of the faces' normals).
    Boundary {
        /// The outward unit normal.
        normal: [f64; D],
    },
}

/// The [`Flag`] of every particle of a cloud, in the cloud's order: which particles carry a
/// boundary condition, and their normals.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryFlags<const D: usize> {
    flags: Vec<Flag<D>>,
}

impl<const D: usize> BoundaryFlags<D> {
    /// The flags given, with each normal scaled to unit length.
    ///
    /// # Errors
    /// [`MsphError::BadBoundary`] naming the first particle whose normal is zero or not
    /// finite.
    pub fn new(mut flags: Vec<Flag<D>>) -> Result<Self> {
        for (i, f) in flags.iter_mut().enumerate() {
            if let Flag::Boundary { normal } = f {
                let norm = normal.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(MsphError::BadBoundary {
                        particle: i,
                        why: format!("the boundary normal {normal:?} has length {norm}"),
                        fix: "give every boundary particle a finite, nonzero outward normal",
                    });
                }
                for x in normal.iter_mut() {
                    *x /= norm;
                }
            }
        }
        Ok(Self { flags })
    }

    /// Flags from a rule: particle `i` is on the boundary, with outward normal `n`, where
    /// `normal(&positions[i])` is `Some(n)`.
    ///
    /// # Errors
    /// As [`BoundaryFlags::new`].
    pub fn from_fn(
        positions: &[[f64; D]],
        normal: impl Fn(&[f64; D]) -> Option<[f64; D]>,
    ) -> Result<Self> {
        Self::new(
            positions
                .iter()
                .map(|p| normal(p).map_or(Flag::Interior, |normal| Flag::Boundary { normal }))
                .collect(),
        )
    }

    /// Flags for the box `[lo, hi]^D`: a particle within `tol` of a face is on the boundary,
    /// with the face's outward normal (the normalised sum of them on an edge or a corner).
    ///
    /// # Errors
    /// As [`BoundaryFlags::new`] (never, for `lo < hi`).
    pub fn for_box(positions: &[[f64; D]], lo: f64, hi: f64, tol: f64) -> Result<Self> {
        Self::from_fn(positions, |p| box_normal(p, lo, hi, tol))
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.flags.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.flags.is_empty()
    }
    /// The flags.
    pub fn flags(&self) -> &[Flag<D>] {
        &self.flags
    }
    /// The outward unit normal of particle `i`, `None` for an interior particle.
    pub fn normal(&self, i: usize) -> Option<[f64; D]> {
        match self.flags[i] {
            Flag::Interior => None,
            Flag::Boundary { normal } => Some(normal),
        }
    }
    /// Whether particle `i` is on the boundary.
    pub fn is_boundary(&self, i: usize) -> bool {
        matches!(self.flags[i], Flag::Boundary { .. })
    }
    /// `true` at the boundary particles: the `held` mask of a Dirichlet problem on the whole
    /// boundary ([`Dirichlet::new`](super::Dirichlet::new)).
    pub fn boundary_mask(&self) -> Vec<bool> {
        (0..self.len()).map(|i| self.is_boundary(i)).collect()
    }
    /// The indices of the boundary particles.
    pub fn boundary(&self) -> Vec<usize> {
        (0..self.len()).filter(|&i| self.is_boundary(i)).collect()
    }
    /// The indices of the interior particles.
    pub fn interior(&self) -> Vec<usize> {
        (0..self.len()).filter(|&i| !self.is_boundary(i)).collect()
    }
    /// `Ok` if there is one flag per particle of `cloud`.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`].
    pub fn check(&self, cloud: &Cloud<D>) -> Result<()> {
        crate::error::check_len("boundary flags (one per particle)", cloud.len(), self.len())
    }
}

/// The outward normal of the box `[lo, hi]^D` at `p` if `p` is within `tol` of a face.
fn box_normal<const D: usize>(p: &[f64; D], lo: f64, hi: f64, tol: f64) -> Option<[f64; D]> {
    let mut n = [0.0; D];
    let mut on = false;
    for a in 0..D {
        if p[a] - lo <= tol {
            n[a] = -1.0;
            on = true;
        } else if hi - p[a] <= tol {
            n[a] = 1.0;
            on = true;
        }
    }
    on.then_some(n)
}

/// A cloud with its boundary flags: what a boundary-value problem is solved on.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryCloud<const D: usize> {
    /// The particles (positions, volumes, smoothing lengths).
    pub cloud: Cloud<D>,
    /// One flag per particle.
    pub flags: BoundaryFlags<D>,
    /// The nominal spacing: of the boundary points, and the mean spacing inside.
    pub spacing: f64,
}

/// The distance from the faces of the unit box below which [`BoundaryCloud::unit_box`] drops
/// scattered interior points, in boundary spacings: the interior of a lattice starts one
/// spacing in; half of one keeps the scattered points' density up to the faces' own points,
/// and no interior point almost on top of a boundary point.
pub const FACE_MARGIN: f64 = 0.5;

impl<const D: usize> BoundaryCloud<D> {
    /// The unit box `[0, 1]^D` with `n` scattered interior points of `scatter` and boundary
    /// points on its faces at spacing `s = 1 / m`, `m = ceil(n^(1/D)) + 1`, that is
    /// `n^(-1/D)` up to the rounding: every point of the lattice `{0, s, ..., 1}^D` with a
    /// coordinate 0 or 1 (`(m + 1)^D - (m - 1)^D` of them). For `n = k^D` these are the
    /// boundary points of the lattice of `k + 2` points per axis, whose interior has `n`
    /// points (`n = 1521`: 160 boundary points in 2D).
    ///
    /// The interior points are the first `n` points of [`Scatter::points`] at least
    /// [`FACE_MARGIN`] `s` from every face (drawn in growing batches, so the same for the same
    /// arguments on every machine). Particles `0..n` are the interior ones, the boundary
    /// points follow; the volumes and smoothing lengths are those of
    /// [`Cloud::from_positions`] (the crate's k-nearest-neighbour rule), and the boundary
    /// normals those of the box ([`BoundaryFlags::for_box`]).
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] for a dimension other than 2 or 3, or `n = 0`; the errors
    /// of [`Cloud::from_positions`].
    pub fn unit_box(scatter: Scatter, n: usize) -> Result<Self> {
        if !(D == 2 || D == 3) {
            return Err(MsphError::BadParameter {
                name: "dimension of a boundary cloud",
                value: D as f64,
                why: "must be 2 or 3",
            });
        }
        if n == 0 {
            return Err(MsphError::BadParameter {
                name: "interior points",
                value: 0.0,
                why: "must be at least 1",
            });
        }
        let m = (n as f64).powf(1.0 / D as f64).ceil() as usize + 1;
        let s = 1.0 / m as f64;
        let margin = FACE_MARGIN * s;
        let inside = |p: &[f64; D]| p.iter().all(|&x| x >= margin && x <= 1.0 - margin);
        let mut draw = n;
        let mut positions: Vec<[f64; D]> = loop {
            let kept: Vec<[f64; D]> = scatter
                .points::<D>(draw)
                .into_iter()
                .filter(inside)
                .take(n)
                .collect();
            if kept.len() == n {
                break kept;
            }
            draw = draw * 5 / 4 + 64;
        };
        positions.extend(box_lattice_faces::<D>(m));
        let flags = BoundaryFlags::for_box(&positions, 0.0, 1.0, 1e-12)?;
        let cloud = Cloud::from_positions(positions)?;
        Ok(Self {
            cloud,
            flags,
            spacing: s,
        })
    }

    /// The validation's lattice clouds of [`unit_box`] (uniform, jittered, graded; `n` points
    /// per axis), their volumes, smoothing lengths `h = c d_{2D}` ([`BoxCloud::cloud`]), and the
    /// flags of the particles on the faces.
    ///
    /// [`BoxCloud::cloud`]: crate::validation::BoxCloud::cloud
    ///
    /// # Errors
    /// As [`unit_box`] and [`BoxCloud::cloud`](crate::validation::BoxCloud::cloud).
    pub fn lattice(n: usize, kind: CloudKind, c: f64) -> Result<Self> {
        let bc = unit_box::<D>(n, kind)?;
        let cloud = bc.cloud(c)?;
        let flags = BoundaryFlags::new(
            bc.positions
                .iter()
                .zip(&bc.on_boundary)
                .map(|(p, &b)| match (b, box_normal(p, 0.0, 1.0, 0.0)) {
                    (true, Some(normal)) => Flag::Boundary { normal },
                    _ => Flag::Interior,
                })
                .collect(),
        )?;
        Ok(Self {
            cloud,
            flags,
            spacing: bc.spacing,
        })
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.cloud.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.cloud.is_empty()
    }
    /// The positions.
    pub fn positions(&self) -> &[[f64; D]] {
        self.cloud.positions()
    }
}

/// The points of the lattice `{0, 1/m, ..., 1}^D` with a coordinate 0 or 1, x fastest.
fn box_lattice_faces<const D: usize>(m: usize) -> Vec<[f64; D]> {
    let k = m + 1;
    let s = 1.0 / m as f64;
    (0..k.pow(D as u32))
        .filter_map(|idx| {
            let mut r = idx;
            let mut p = [0.0; D];
            let mut face = false;
            for x in p.iter_mut() {
                let i = r % k;
                r /= k;
                face |= i == 0 || i == m;
                *x = if i == m { 1.0 } else { i as f64 * s };
            }
            face.then_some(p)
        })
        .collect()
}
