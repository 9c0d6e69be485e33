//! Particle clouds: positions, volumes `V_j = m_j / rho_j` (Eq. 2.6) and smoothing lengths.
//!
//! The smoothing-length rules:
//! - [`smoothing_lengths_1d`]: the paper's rule `h_i = c * Delta_i` (Sec. 3.2), with `Delta_i`
//!   the larger of the distances from particle `i` to its two adjacent particles (the one
//!   adjacent distance at an end of the line).
//! - [`smoothing_lengths_knn`]: the analogue in `D` dimensions, `h_i = c * d_{2D}(i)`, with
//!   `d_{2D}(i)` the distance from `i` to its `2D`-th nearest other particle. On a uniform
//!   Cartesian lattice of spacing `Delta` the `2D` nearest particles are the axis neighbours at
//!   `Delta`, so the rule gives `c * Delta` as in 1D; on jittered and graded clouds it follows the
//!   local spacing.

use crate::error::{MsphError, Result};
use crate::monomorphic::check_dimension;

/// A cloud of particles in `D` dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Cloud<const D: usize> {
    positions: Vec<[f64; D]>,
    volumes: Vec<f64>,
    h: Vec<f64>,
}

impl<const D: usize> Cloud<D> {
    /// A cloud from positions, volumes (`m/rho`) and smoothing lengths, one of each per particle.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`], [`MsphError::NonFinitePosition`],
    /// [`MsphError::BadVolume`] or [`MsphError::BadSmoothingLength`], naming the particle;
    /// [`MsphError::BadParameter`] for a dimension other than 1, 2 or 3.
    pub fn new(positions: Vec<[f64; D]>, volumes: Vec<f64>, h: Vec<f64>) -> Result<Self> {
        check_dimension(D)?;
        let n = positions.len();
        if volumes.len() != n {
            return Err(MsphError::LengthMismatch {
                what: "volumes",
                expected: n,
                found: volumes.len(),
            });
        }
        if h.len() != n {
            return Err(MsphError::LengthMismatch {
                what: "smoothing lengths",
                expected: n,
                found: h.len(),
            });
        }
        for (i, p) in positions.iter().enumerate() {
            check_position(i, p)?;
        }
        for (i, &v) in volumes.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(MsphError::BadVolume {
                    particle: i,
                    value: v,
                });
            }
        }
        for (i, &hi) in h.iter().enumerate() {
            if !(hi.is_finite() && hi > 0.0) {
                return Err(MsphError::BadSmoothingLength {
                    particle: i,
                    value: hi,
                });
            }
        }
        Ok(Self {
            positions,
            volumes,
            h,
        })
    }

    /// A cloud from positions alone, with estimated volumes and smoothing lengths:
    /// - 1D: the Voronoi volumes of [`volumes_1d`] on `[x_min, x_max]` and the paper's
    ///   `h = 1.5 Delta` ([`smoothing_lengths_1d`]);
    /// - 2D and 3D: the k-nearest-neighbour volumes of [`volumes_knn`] with
    ///   [`VOLUME_NEIGHBOURS`] neighbours, and `h = c d_{2D}` ([`smoothing_lengths_knn`]) with
    ///   `c = 1.3` (2D) or `1.0` (3D); the operator builder's default support rule then raises
    ///   `h` where a particle has too few neighbours.
    ///
    /// # Errors
    /// As the rules it calls: non-finite positions, too few particles;
    /// [`MsphError::CoincidentParticles`] naming two particles closer than `1e-12 h` (in
    /// 1D: at the same place); [`MsphError::BadParameter`] for a dimension other than 1, 2 or 3.
    pub fn from_positions(positions: Vec<[f64; D]>) -> Result<Self> {
        // Before the estimates, which index their parameters by the dimension.
        check_dimension(D)?;
        let (v, h) = if D == 1 {
            let x: Vec<f64> = positions.iter().map(|p| p[0]).collect();
            let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (volumes_1d(&x, lo, hi)?, smoothing_lengths_1d(&x, 1.5)?)
        } else {
            let c = if D == 2 { 1.3 } else { 1.0 };
            let h = smoothing_lengths_knn(&positions, c)?;
            // Coincident particles: a nearest other particle closer than round-off relative to
            // h, named with the closest other one (found by a scan: this is the error path).
            let d1 = crate::knn::kth_nearest_distance(&positions, 1);
            if let Some(i) = (0..positions.len()).find(|&i| d1[i].is_nan() || d1[i] <= 1e-12 * h[i])
            {
                let dist = |j: usize| -> f64 {
                    (0..D)
                        .map(|a| (positions[i][a] - positions[j][a]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                };
                let (other, distance) = (0..positions.len())
                    .filter(|&j| j != i)
                    .map(|j| (j, dist(j)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("smoothing_lengths_knn has checked there are other particles");
                return Err(MsphError::CoincidentParticles {
                    particle: i.min(other),
                    other: i.max(other),
                    distance,
                    h: h[i.min(other)],
                });
            }
            (volumes_knn(&positions, VOLUME_NEIGHBOURS[D - 1])?, h)
        };
        Self::new(positions, v, h)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    /// Whether the cloud has no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// Positions.
    pub fn positions(&self) -> &[[f64; D]] {
        &self.positions
    }
    /// Volumes `m_j / rho_j`.
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }
    /// Smoothing lengths.
    pub fn smoothing_lengths(&self) -> &[f64] {
        &self.h
    }
    /// The largest smoothing length.
    pub fn h_max(&self) -> f64 {
        self.h.iter().copied().fold(0.0, f64::max)
    }
}

pub(crate) fn check_position<const D: usize>(i: usize, p: &[f64; D]) -> Result<()> {
    for (axis, &x) in p.iter().enumerate() {
        if !x.is_finite() {
            return Err(MsphError::NonFinitePosition {
                particle: i,
                axis,
                value: x,
            });
        }
    }
    Ok(())
}

/// Sorts 1D positions and checks them: finite and strictly increasing after sorting.
fn sorted_1d(x: &[f64]) -> Result<Vec<(f64, usize)>> {
    for (i, &xi) in x.iter().enumerate() {
        check_position(i, &[xi])?;
    }
    let mut s: Vec<(f64, usize)> = x.iter().copied().zip(0..).collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in s.windows(2) {
        if w[1].0 <= w[0].0 {
            return Err(MsphError::CoincidentParticles {
                particle: w[1].1,
                other: w[0].1,
                distance: w[1].0 - w[0].0,
                h: 0.0,
            });
        }
    }
    Ok(s)
}

/// The paper's smoothing lengths in 1D: `h_i = c * Delta_i`, `Delta_i` the larger distance from
/// `x_i` to its two adjacent particles (at the ends of the line, the one adjacent distance).
/// The positions need not be sorted.
///
/// # Errors
/// Non-finite or coincident positions, fewer than two particles, or `c <= 0`.
pub fn smoothing_lengths_1d(x: &[f64], c: f64) -> Result<Vec<f64>> {
    if !(c.is_finite() && c > 0.0) {
        return Err(MsphError::BadParameter {
            name: "h factor c",
            value: c,
            why: "must be a positive finite number",
        });
    }
    if x.len() < 2 {
        return Err(MsphError::LengthMismatch {
            what: "positions (at least two for a spacing)",
            expected: 2,
            found: x.len(),
        });
    }
    let s = sorted_1d(x)?;
    let n = s.len();
    let mut h = vec![0.0; n];
    for k in 0..n {
        let left = if k > 0 { s[k].0 - s[k - 1].0 } else { 0.0 };
        let right = if k + 1 < n { s[k + 1].0 - s[k].0 } else { 0.0 };
        h[s[k].1] = c * left.max(right);
    }
    Ok(h)
}

/// Volumes of 1D particles by their Voronoi cells: half the distance between the two adjacent
/// particles; at an end `a` (resp. `b`) of the interval `[a, b]`, the cell is closed at that end.
/// With `a = x_min`, `b = x_max`, the volumes sum to `b - a`.
///
/// # Errors
/// Non-finite or coincident positions, or particles outside `[a, b]`.
pub fn volumes_1d(x: &[f64], a: f64, b: f64) -> Result<Vec<f64>> {
    let s = sorted_1d(x)?;
    let n = s.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    if s[0].0 < a || s[n - 1].0 > b {
        return Err(MsphError::BadParameter {
            name: "interval end",
            value: if s[0].0 < a { a } else { b },
            why: "every particle must lie in [a, b]",
        });
    }
    let mut v = vec![0.0; n];
    for k in 0..n {
        let lo = if k > 0 {
            0.5 * (s[k].0 + s[k - 1].0)
        } else {
            a
        };
        let hi = if k + 1 < n {
            0.5 * (s[k].0 + s[k + 1].0)
        } else {
            b
        };
        v[s[k].1] = hi - lo;
    }
    Ok(v)
}

/// Smoothing lengths in `D` dimensions: `h_i = c * d_{2D}(i)`, the distance to the `2D`-th nearest
/// other particle (see the module docs), found with a k-d tree.
///
/// # Errors
/// Non-finite positions, fewer than `2D + 1` particles, `c <= 0`, or a particle whose `2D`-th
/// neighbour coincides with it.
pub fn smoothing_lengths_knn<const D: usize>(positions: &[[f64; D]], c: f64) -> Result<Vec<f64>> {
    if !(c.is_finite() && c > 0.0) {
        return Err(MsphError::BadParameter {
            name: "h factor c",
            value: c,
            why: "must be a positive finite number",
        });
    }
    check_dimension(D)?;
    let k = 2 * D;
    if positions.len() < k + 1 {
        return Err(MsphError::LengthMismatch {
            what: "positions (at least 2D + 1 for a spacing)",
            expected: k + 1,
            found: positions.len(),
        });
    }
    for (i, p) in positions.iter().enumerate() {
        check_position(i, p)?;
    }
    let d = crate::knn::kth_nearest_distance(positions, k);
    d.iter()
        .enumerate()
        .map(|(i, &di)| {
            if di > 0.0 {
                Ok(c * di)
            } else {
                // The k-th nearest at distance 0: at least k others sit on particle i; name
                // one (a scan: this is the error path).
                let other = (0..positions.len())
                    .find(|&j| j != i && positions[j] == positions[i])
                    .unwrap_or(i);
                Err(MsphError::CoincidentParticles {
                    particle: i.min(other),
                    other: i.max(other),
                    distance: 0.0,
                    h: 0.0,
                })
            }
        })
        .collect()
}

/// The neighbour counts `k` of the volume estimate of [`Cloud::from_positions`] in 1D, 2D and
/// 3D (the 1D entry is unused: 1D volumes are Voronoi cells).
pub const VOLUME_NEIGHBOURS: [usize; 3] = [2, 12, 24];

/// Volumes from the k-nearest-neighbour density estimate: `V_i = omega_D d_k(i)^D / k`, the
/// volume of the ball through the `k`-th nearest other particle shared among the `k` particles
/// inside it (`omega_D = 2, pi, 4 pi / 3`). On a uniform Poisson cloud of density `rho`,
/// `omega_D d_k^D rho` is Gamma(k)-distributed, so the estimate has mean `1 / rho` and a relative
/// spread of `1 / sqrt(k)`; it follows density variations on the scale `d_k`. At the boundary of
/// the cloud the ball is cut off and the volume overestimated (by up to 2 on a face, 4 on an
/// edge in 3D): when the domain's volume is known, rescale so that they sum to it.
///
/// # Errors
/// Non-finite positions, `k = 0`, no more than `k` particles, or a particle whose `k`-th
/// neighbour coincides with it ([`MsphError::Unservable`], naming it).
pub fn volumes_knn<const D: usize>(positions: &[[f64; D]], k: usize) -> Result<Vec<f64>> {
    if k == 0 {
        return Err(MsphError::BadParameter {
            name: "volume neighbours k",
            value: 0.0,
            why: "must be at least 1",
        });
    }
    check_dimension(D)?;
    for (i, p) in positions.iter().enumerate() {
        check_position(i, p)?;
    }
    let omega = match D {
        1 => 2.0,
        2 => std::f64::consts::PI,
        _ => 4.0 * std::f64::consts::PI / 3.0,
    };
    let d = crate::knn::knn_distances(positions, k)?;
    Ok(d.iter()
        .map(|&dk| omega * dk.powi(D as i32) / k as f64)
        .collect())
}

/// A uniform Cartesian lattice in the box `[lo, hi]^D` with `n` points per axis (ends included),
/// with the volume of each point's cell (half and quarter cells on faces and edges, so the
/// volumes sum to the box volume). For tests, benchmarks and examples.
pub fn lattice<const D: usize>(lo: f64, hi: f64, n: usize) -> (Vec<[f64; D]>, Vec<f64>) {
    let dx = (hi - lo) / (n - 1) as f64;
    let total = n.pow(D as u32);
    let mut pos = Vec::with_capacity(total);
    let mut vol = Vec::with_capacity(total);
    for k in 0..total {
        let mut p = [0.0; D];
        let mut v = 1.0;
        let mut r = k;
        for a in 0..D {
            let ia = r % n;
            r /= n;
            p[a] = lo + ia as f64 * dx;
            v *= if ia == 0 || ia == n - 1 { 0.5 * dx } else { dx };
        }
        pos.push(p);
        vol.push(v);
    }
    (pos, vol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_rule_takes_the_larger_spacing() {
        let x = [0.0, 1.0, 3.0, 3.5];
        let h = smoothing_lengths_1d(&x, 1.5).unwrap();
        assert_eq!(h, vec![1.5, 3.0, 3.0, 0.75]);
    }

    #[test]
    fn voronoi_volumes_sum_to_length() {
        let x = [0.3, 0.0, 1.0, 0.5];
        let v = volumes_1d(&x, 0.0, 1.0).unwrap();
        assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((v[1] - 0.15).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_named() {
        let e =
            Cloud::<1>::new(vec![[0.0], [f64::NAN]], vec![1.0, 1.0], vec![1.0, 1.0]).unwrap_err();
        assert!(
            matches!(e, MsphError::NonFinitePosition { particle: 1, axis: 0, value } if value.is_nan())
        );
        let e = Cloud::<1>::new(vec![[0.0], [1.0]], vec![1.0, 1.0], vec![1.0, -2.0]).unwrap_err();
        assert_eq!(
            e,
            MsphError::BadSmoothingLength {
                particle: 1,
                value: -2.0
            }
        );
        assert!(matches!(
            smoothing_lengths_1d(&[0.0, 1.0, 1.0], 1.5),
            Err(MsphError::CoincidentParticles { .. })
        ));
    }

    #[test]
    fn estimates_in_an_unserved_dimension_are_an_error() {
        let e = Cloud::<4>::from_positions(vec![[0.0; 4]; 10]).unwrap_err();
        assert!(
            matches!(e, MsphError::BadParameter { name: "dimension", value, .. } if value == 4.0)
        );
    }

    #[test]
    fn from_positions_refuses_coincident_particles() {
        let (mut p, _) = lattice::<2>(0.0, 1.0, 6);
        p[31] = p[8];
        let e = Cloud::from_positions(p).unwrap_err();
        assert!(
            matches!(e, MsphError::CoincidentParticles { particle: 8, other: 31, distance, .. } if distance == 0.0),
            "{e}"
        );
        let (mut p, _) = lattice::<3>(0.0, 1.0, 4);
        p[5][1] += 1e-15;
        p[2] = p[5];
        p[2][0] += 1e-16;
        assert!(matches!(
            Cloud::from_positions(p),
            Err(MsphError::CoincidentParticles {
                particle: 2,
                other: 5,
                ..
            })
        ));
        let e = Cloud::<1>::from_positions(vec![[0.0], [0.5], [0.5], [1.0]]).unwrap_err();
        assert!(matches!(e, MsphError::CoincidentParticles { .. }), "{e}");
    }

    #[test]
    fn knn_rule_on_a_lattice_is_the_spacing() {
        let (p, _) = lattice::<2>(0.0, 1.0, 11);
        let h = smoothing_lengths_knn(&p, 1.0).unwrap();
        for hi in h {
            assert!(
                (hi - 0.1).abs() < 1e-12
                    || (hi - 0.1 * 2f64.sqrt()).abs() < 1e-12
                    || (hi - 0.2).abs() < 1e-12
            );
        }
    }
}
