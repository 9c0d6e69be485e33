//! Validation fixtures, public so that users can rerun the crate's own studies: sample clouds
//! and a smooth test function. The unit box `[0, 1]^D` filled with uniform, jittered or graded particles, with their volumes, which of them lie on
//! the boundary, and how far each is from it (to tell particles with truncated supports from
//! interior ones).
//!
//! - [`CloudKind::Uniform`]: the lattice of `n` points per axis, spacing `1 / (n - 1)`.
//! - [`CloudKind::Jittered`]: each lattice coordinate that is not on the boundary moved by a
//!   uniform random offset in `[-a/2, a/2] * spacing` (a fixed-seed generator, so runs
//!   repeat); particles on a face move within the face only, so the boundary stays populated.
//! - [`CloudKind::Graded`]: each axis mapped by `x = s - g sin(2 pi s) / (2 pi)`, which keeps
//!   `0` and `1` fixed and makes the spacing `(1 - g cos(2 pi s)) / (n - 1)`: finest at the faces,
//!   coarsest in the middle, with ratio `(1 + g) / (1 - g)` (3 at `g = 0.5`).
//!
//! Volumes are products of per-axis cell widths (the midpoints between adjacent lattice
//! coordinates, closed at the faces) for uniform and graded clouds, and the lattice volumes for
//! jittered clouds; they sum to one in every case.

use crate::cloud::{smoothing_lengths_knn, Cloud};
use crate::error::{MsphError, Result};

/// How the particles of [`unit_box`] are placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CloudKind {
    /// The uniform lattice.
    Uniform,
    /// The lattice with random offsets of up to `amplitude / 2` spacings per coordinate.
    Jittered {
        /// The offset range in spacings (less than 1 keeps particles distinct; 0.4 is typical).
        amplitude: f64,
        /// The seed of the generator.
        seed: u64,
    },
    /// The lattice mapped by `s - g sin(2 pi s) / (2 pi)` on every axis, `0 <= g < 1`.
    Graded {
        /// The grading `g`.
        strength: f64,
    },
}

impl CloudKind {
    /// A short name: `uniform`, `jittered` or `graded`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Jittered { .. } => "jittered",
            Self::Graded { .. } => "graded",
        }
    }
}

/// Particles in the unit box.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxCloud<const D: usize> {
    /// Positions.
    pub positions: Vec<[f64; D]>,
    /// Volumes, summing to one.
    pub volumes: Vec<f64>,
    /// Whether each particle lies on the boundary of the box.
    pub on_boundary: Vec<bool>,
    /// The nominal spacing `1 / (n - 1)`.
    pub spacing: f64,
}

impl<const D: usize> BoxCloud<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// The distance from each particle to the boundary of the box.
    pub fn boundary_distance(&self) -> Vec<f64> {
        self.positions
            .iter()
            .map(|p| {
                p.iter()
                    .map(|&x| x.min(1.0 - x))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }
    /// A [`Cloud`] with smoothing lengths `h_i = c * d_{2D}(i)` ([`smoothing_lengths_knn`]).
    ///
    /// # Errors
    /// As [`smoothing_lengths_knn`] and [`Cloud::new`].
    pub fn cloud(&self, c: f64) -> Result<Cloud<D>> {
        let h = smoothing_lengths_knn(&self.positions, c)?;
        Cloud::new(self.positions.clone(), self.volumes.clone(), h)
    }
}

/// The unit box `[0, 1]^D` with `n` particles per axis (`n^D` in all), placed as `kind` says;
/// particle `k` has lattice indices `k % n, (k / n) % n, ...` (x fastest).
///
/// # Errors
/// [`MsphError::BadParameter`] for `n < 2`, a jitter amplitude outside `[0, 1)` or a grading
/// outside `[0, 1)`.
pub fn unit_box<const D: usize>(n: usize, kind: CloudKind) -> Result<BoxCloud<D>> {
    if n < 2 {
        return Err(MsphError::BadParameter {
            name: "particles per axis",
            value: n as f64,
            why: "at least 2",
        });
    }
    match kind {
        CloudKind::Jittered { amplitude: a, .. } if !(0.0..1.0).contains(&a) => {
            return Err(MsphError::BadParameter {
                name: "jitter amplitude",
                value: a,
                why: "must lie in [0, 1) spacings",
            })
        }
        CloudKind::Graded { strength: g } if !(0.0..1.0).contains(&g) => {
            return Err(MsphError::BadParameter {
                name: "grading strength",
                value: g,
                why: "must lie in [0, 1)",
            })
        }
        _ => {}
    }
    let dx = 1.0 / (n - 1) as f64;
    // Per-axis coordinates and cell widths.
    let coord: Vec<f64> = (0..n)
        .map(|i| {
            let s = i as f64 * dx;
            match kind {
                CloudKind::Graded { strength: g } if i > 0 && i + 1 < n => {
                    s - g * (2.0 * std::f64::consts::PI * s).sin() / (2.0 * std::f64::consts::PI)
                }
                _ if i + 1 == n => 1.0,
                _ => s,
            }
        })
        .collect();
    let width: Vec<f64> = (0..n)
        .map(|i| {
            let lo = if i == 0 {
                0.0
            } else {
                0.5 * (coord[i - 1] + coord[i])
            };
            let hi = if i + 1 == n {
                1.0
            } else {
                0.5 * (coord[i] + coord[i + 1])
            };
            hi - lo
        })
        .collect();
    let total = n.pow(D as u32);
    let mut positions = Vec::with_capacity(total);
    let mut volumes = Vec::with_capacity(total);
    let mut on_boundary = Vec::with_capacity(total);
    let mut state = match kind {
        CloudKind::Jittered { seed, .. } => seed,
        _ => 0,
    };
    for k in 0..total {
        let mut p = [0.0; D];
        let mut v = 1.0;
        let mut b = false;
        let mut r = k;
        for x in p.iter_mut() {
            let i = r % n;
            r /= n;
            *x = coord[i];
            v *= width[i];
            let face = i == 0 || i + 1 == n;
            b |= face;
            if let CloudKind::Jittered { amplitude, .. } = kind {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                if !face {
                    *x += amplitude * dx * u;
                }
            }
        }
        positions.push(p);
        volumes.push(v);
        on_boundary.push(b);
    }
    Ok(BoxCloud {
        positions,
        volumes,
        on_boundary,
        spacing: dx,
    })
}

/// The smooth, non-separable test function `f(x) = exp(q . x) sin(k . x + phi)` with
/// `k = (1.7, -1.1, 0.9)`, `q = (0.5, 0.3, -0.4)`, `phi = 0.4` (the first `D` components), and its
/// exact derivatives. Its derivatives of every order are of order one on the unit box, so
/// errors measure the operators, not the function's scale.
#[derive(Clone, Copy, Debug, Default)]
pub struct TestFunction;

const K: [f64; 3] = [1.7, -1.1, 0.9];
const Q: [f64; 3] = [0.5, 0.3, -0.4];
const PHI: f64 = 0.4;

impl TestFunction {
    fn parts<const D: usize>(x: &[f64; D]) -> (f64, f64, f64) {
        let (mut kx, mut qx) = (PHI, 0.0);
        for a in 0..D {
            kx += K[a % 3] * x[a];
            qx += Q[a % 3] * x[a];
        }
        (qx.exp(), kx.sin(), kx.cos())
    }
    /// `f(x)`.
    pub fn value<const D: usize>(&self, x: &[f64; D]) -> f64 {
        let (e, s, _) = Self::parts(x);
        e * s
    }
    /// `df/dx_a`.
    pub fn derivative<const D: usize>(&self, x: &[f64; D], a: usize) -> f64 {
        let (e, s, c) = Self::parts(x);
        e * (Q[a % 3] * s + K[a % 3] * c)
    }
    /// The Laplacian of `f`.
    pub fn laplacian<const D: usize>(&self, x: &[f64; D]) -> f64 {
        let (e, s, c) = Self::parts(x);
        let (mut qq, mut kk, mut qk) = (0.0, 0.0, 0.0);
        for a in 0..D {
            qq += Q[a % 3] * Q[a % 3];
            kk += K[a % 3] * K[a % 3];
            qk += Q[a % 3] * K[a % 3];
        }
        e * ((qq - kk) * s + 2.0 * qk * c)
    }
}

/// The least-squares slope of `log(err)` against `log(spacing)`: the measured order of
/// convergence. Pairs with a non-positive entry are skipped; `NaN` if fewer than two remain.
pub fn fitted_order(spacing: &[f64], err: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = spacing
        .iter()
        .zip(err)
        .filter(|(h, e)| **h > 0.0 && **e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let (mut num, mut den) = (0.0, 0.0);
    for (x, y) in &pts {
        num += (x - mx) * (y - my);
        den += (x - mx) * (x - mx);
    }
    num / den
}

/// `n` points uniformly distributed in the unit cube `[0, 1)^D`, from the SplitMix64 generator
/// seeded with `seed`: the same points for the same seed on every machine (for benchmarks and
/// tests).
pub fn random_points<const D: usize>(n: usize, seed: u64) -> Vec<[f64; D]> {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| std::array::from_fn(|_| next())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volumes_sum_to_one_and_boundary_is_marked() {
        for kind in [
            CloudKind::Uniform,
            CloudKind::Jittered {
                amplitude: 0.4,
                seed: 3,
            },
            CloudKind::Graded { strength: 0.5 },
        ] {
            let b = unit_box::<3>(6, kind).unwrap();
            assert_eq!(b.len(), 216);
            assert!((b.volumes.iter().sum::<f64>() - 1.0).abs() < 1e-13);
            // 6^3 - 4^3 particles on the faces; they are at distance 0 from the boundary.
            assert_eq!(b.on_boundary.iter().filter(|&&x| x).count(), 216 - 64);
            for (d, &on) in b.boundary_distance().iter().zip(&b.on_boundary) {
                assert_eq!(*d == 0.0, on, "{kind:?}");
            }
        }
    }

    #[test]
    fn test_function_derivatives_match_differences() {
        let f = TestFunction;
        let x = [0.3, 0.6, 0.2];
        let e = 1e-5;
        let mut lap = 0.0;
        for a in 0..3 {
            let (mut p, mut m) = (x, x);
            p[a] += e;
            m[a] -= e;
            let d = (f.value(&p) - f.value(&m)) / (2.0 * e);
            assert!((d - f.derivative(&x, a)).abs() < 1e-8);
            lap += (f.value(&p) - 2.0 * f.value(&x) + f.value(&m)) / (e * e);
        }
        assert!((lap - f.laplacian(&x)).abs() < 1e-4);
    }

    #[test]
    fn order_of_a_power_law() {
        let h = [0.1, 0.05, 0.025];
        let e: Vec<f64> = h.iter().map(|x: &f64| 3.0 * x.powi(2)).collect();
        assert!((fitted_order(&h, &e) - 2.0).abs() < 1e-12);
    }
}

/// Scattered sample clouds of the unit box `[0, 1)^D`, for the studies on clouds that are not
/// lattices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Scatter {
    /// Independent uniformly random points ([`random_points`]).
    Random {
        /// The generator's seed.
        seed: u64,
    },
    /// The Halton sequence in bases 2, 3, 5 (quasi-random: uniform without clusters or holes
    /// beyond those of its construction), from its 20th point on.
    Halton,
    /// Random points of density `1 + 9 g(x)`, `g(x) = prod_a sin^2(2 pi x_a)` (a 10:1 variation
    /// between the centres of `2^D` blobs and the lines between them), by rejection.
    Clustered {
        /// The generator's seed.
        seed: u64,
    },
}

impl Scatter {
    /// `random`, `halton` or `clustered`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Random { .. } => "random",
            Self::Halton => "halton",
            Self::Clustered { .. } => "clustered",
        }
    }

    /// `n` points of this kind.
    pub fn points<const D: usize>(&self, n: usize) -> Vec<[f64; D]> {
        match *self {
            Self::Random { seed } => random_points(n, seed),
            Self::Halton => halton_points(n),
            Self::Clustered { seed } => clustered_points(n, seed),
        }
    }
}

/// The radical inverse of `i` in base `b`.
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut x, mut f) = (0.0, 1.0 / b as f64);
    while i > 0 {
        x += (i % b) as f64 * f;
        i /= b;
        f /= b as f64;
    }
    x
}

/// The first `n` points of the Halton sequence in bases 2, 3, 5 after skipping 20.
pub fn halton_points<const D: usize>(n: usize) -> Vec<[f64; D]> {
    const BASES: [u64; 3] = [2, 3, 5];
    (0..n as u64)
        .map(|i| std::array::from_fn(|a| radical_inverse(i + 20, BASES[a % 3])))
        .collect()
}

/// `n` points of density proportional to `1 + 9 prod_a sin^2(2 pi x_a)` in `[0, 1)^D` (see
/// [`Scatter::Clustered`]), by rejection from the uniform points of [`random_points`].
pub fn clustered_points<const D: usize>(n: usize, seed: u64) -> Vec<[f64; D]> {
    let mut out = Vec::with_capacity(n);
    let mut round = 0u64;
    while out.len() < n {
        let batch = random_points::<D>(4 * (n - out.len()) + 64, seed ^ (round << 48));
        let accept = random_points::<1>(batch.len(), !seed ^ (round << 48));
        round += 1;
        for (p, u) in batch.into_iter().zip(accept) {
            let g: f64 = p
                .iter()
                .map(|&x| (2.0 * std::f64::consts::PI * x).sin().powi(2))
                .product();
            if u[0] * 10.0 <= 1.0 + 9.0 * g && out.len() < n {
                out.push(p);
            }
        }
    }
    out
}
