//! Cloud layouts and fields shared by the reproduction, invariance and convergence tests.
#![allow(dead_code, clippy::needless_range_loop)]

use msph::prelude::*;

/// A small deterministic generator (PCG-style LCG), so that the layouts need no extra crate.
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

/// The kinds of layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Equal spacing, both ends included.
    Uniform,
    /// Equal spacing, interior points moved by up to [`JITTER_1D`] spacings in 1D and 0.4
    /// spacings along each axis in 2D and 3D.
    Jittered,
    /// Strongly graded as in Eq. 3.25: 1D, `a` spacings of `d0`, then spacings growing by 1.05
    /// from one to the next, then constant; in 2D/3D, an isotropic exponential grading with
    /// the same ratio 1.05 between adjacent spacings (see [`graded_map`]).
    Graded,
}

/// The jitter amplitude `J` of 1D layouts. With the paper's rule `h = c * Delta`, the end
/// particle of a line sees its second neighbour only if `2c h / c > g_1 + g_2`, with `g_1`,
/// `g_2` its first two gaps, i.e. `(2c - 1) g_1 > g_2`; the worst jittered gaps
/// `g_1 = (1 - J) Delta`, `g_2 = (1 + 2J) Delta` need `c > (1 + (1 + 2J)/(1 - J)) / 2`: 1.375
/// for `J = 0.2` (2 for `J = 0.4`).
pub const JITTER_1D: f64 = 0.2;

/// A 1D layout on [0, 1] (both ends included), `n` points. Graded: the Eq. 3.25 pattern with
/// `n/4` fine spacings, then `n/2` spacings growing by 1.05, then constant, all scaled so that
/// the last point is at 1 (the closing choice of NOTES.md: the layout is rescaled rather than
/// trimmed); the spacings then range over a factor 1.05^(n/2) (11.5 for n = 100).
pub fn layout_1d(kind: Layout, n: usize, rng: &mut Rng) -> Vec<f64> {
    let dx = 1.0 / (n - 1) as f64;
    match kind {
        Layout::Uniform => (0..n).map(|i| i as f64 * dx).collect(),
        Layout::Jittered => (0..n)
            .map(|i| {
                let j = if i == 0 || i == n - 1 {
                    0.0
                } else {
                    rng.range(-JITTER_1D, JITTER_1D)
                };
                (i as f64 + j) * dx
            })
            .collect(),
        Layout::Graded => {
            let (a, b) = (n / 4, n / 4 + n / 2);
            let mut d = Vec::with_capacity(n - 1);
            let mut s = 1.0;
            for i in 0..n - 1 {
                if i >= a && i < b {
                    s *= 1.05;
                }
                d.push(s);
            }
            let total: f64 = d.iter().sum();
            let mut x = vec![0.0];
            let mut acc = 0.0;
            for di in &d[..n - 2] {
                acc += di;
                x.push(acc / total);
            }
            x.push(1.0);
            x
        }
    }
}

/// The isotropic graded map of the unit box, `x = u exp(alpha (|u| - |u|_max))` along the ray
/// through `u`, with `alpha = ln(1.05) / du`, so that adjacent spacings along a ray differ by a
/// factor of about 1.05 (and the cell aspect ratio `1 + alpha |u|` stays bounded, unlike a
/// tensor product of graded 1D layouts, whose cells become needles). The image is a box with
/// curved far faces; the corner `(1, ..., 1)` is fixed.
pub fn graded_map<const D: usize>(u: [f64; D], du: f64) -> [f64; D] {
    graded_map_alpha(u, 1.05f64.ln() / du)
}

/// [`graded_map`] with a given `alpha`: spacings vary by `exp(alpha |u|_max)` across the box.
pub fn graded_map_alpha<const D: usize>(u: [f64; D], alpha: f64) -> [f64; D] {
    let r = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    let rmax = (D as f64).sqrt();
    let s = (alpha * (r - rmax)).exp();
    u.map(|v| v * s)
}

/// `|det d map / du|` at `u`, by central differences (relative error ~1e-10, ample for a
/// volume).
pub fn jacobian<const D: usize>(map: impl Fn([f64; D]) -> [f64; D], u: [f64; D]) -> f64 {
    let e = 1e-6;
    let mut jac = [[0.0; D]; D];
    for a in 0..D {
        let (mut up, mut um) = (u, u);
        up[a] += e;
        um[a] -= e;
        let (xp, xm) = (map(up), map(um));
        for (row, (p, m)) in jac.iter_mut().zip(xp.iter().zip(&xm)) {
            row[a] = (p - m) / (2.0 * e);
        }
    }
    det(&jac).abs()
}

/// A layout of `n^D` points in `[0, 1]^D` (faces and corners included), with volumes: Voronoi
/// volumes on tensor layouts, and the Jacobian of the map times the lattice cell on graded ones.
pub fn layout<const D: usize>(kind: Layout, n: usize, rng: &mut Rng) -> (Vec<[f64; D]>, Vec<f64>) {
    if D == 1 {
        let x = layout_1d(kind, n, rng);
        let v = volumes_1d(&x, 0.0, 1.0).unwrap();
        return (x.iter().map(|&xi| std::array::from_fn(|_| xi)).collect(), v);
    }
    let (p, v) = lattice::<D>(0.0, 1.0, n);
    let du = 1.0 / (n - 1) as f64;
    match kind {
        Layout::Uniform => (p, v),
        Layout::Jittered => {
            let p = p
                .into_iter()
                .map(|x| {
                    x.map(|c| {
                        if c == 0.0 || c == 1.0 {
                            c
                        } else {
                            c + rng.range(-0.4, 0.4) * du
                        }
                    })
                })
                .collect();
            (p, v)
        }
        Layout::Graded => {
            let mapped: Vec<[f64; D]> = p.iter().map(|&u| graded_map(u, du)).collect();
            // Volume: the lattice cell times the local Jacobian.
            let vol = p
                .iter()
                .zip(&v)
                .map(|(&u, &vu)| vu * jacobian(|w| graded_map(w, du), u))
                .collect();
            (mapped, vol)
        }
    }
}

fn det<const D: usize>(m: &[[f64; D]; D]) -> f64 {
    match D {
        1 => m[0][0],
        2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
        _ => {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        }
    }
}

/// Smoothing lengths: the paper's rule in 1D, the k-nearest rule in 2D/3D, factor `c`.
pub fn smoothing<const D: usize>(p: &[[f64; D]], c: f64) -> Vec<f64> {
    if D == 1 {
        let x: Vec<f64> = p.iter().map(|q| q[0]).collect();
        smoothing_lengths_1d(&x, c).unwrap()
    } else {
        smoothing_lengths_knn(p, c).unwrap()
    }
}

/// A quadratic `f(x) = c + g . (x - x0) + (x - x0)^T H (x - x0) / 2`.
#[derive(Clone, Debug)]
pub struct Quadratic<const D: usize> {
    pub c: f64,
    pub g: [f64; D],
    pub hess: [[f64; D]; D],
    pub x0: [f64; D],
}

impl<const D: usize> Quadratic<D> {
    /// Random coefficients in [-1, 1], centre in the unit box; `degree` 0, 1 or 2 zeroes the
    /// terms above it.
    pub fn random(rng: &mut Rng, degree: usize) -> Self {
        let c = rng.range(-1.0, 1.0);
        let g = std::array::from_fn(|_| {
            if degree >= 1 {
                rng.range(-1.0, 1.0)
            } else {
                0.0
            }
        });
        let mut hess = [[0.0; D]; D];
        if degree >= 2 {
            for a in 0..D {
                for b in a..D {
                    let v = rng.range(-1.0, 1.0);
                    hess[a][b] = v;
                    hess[b][a] = v;
                }
            }
        }
        let x0 = std::array::from_fn(|_| rng.uniform());
        Self { c, g, hess, x0 }
    }
    pub fn value(&self, x: &[f64; D]) -> f64 {
        let d: [f64; D] = std::array::from_fn(|a| x[a] - self.x0[a]);
        let mut s = self.c;
        for a in 0..D {
            s += self.g[a] * d[a];
            for b in 0..D {
                s += 0.5 * self.hess[a][b] * d[a] * d[b];
            }
        }
        s
    }
    pub fn gradient(&self, x: &[f64; D], a: usize) -> f64 {
        let mut s = self.g[a];
        for b in 0..D {
            s += self.hess[a][b] * (x[b] - self.x0[b]);
        }
        s
    }
    pub fn laplacian(&self) -> f64 {
        (0..D).map(|a| self.hess[a][a]).sum()
    }
}

/// All the derivatives up to `order` (value, each first, each second, the Laplacian).
pub fn all_derivatives(dim: usize, order: usize) -> Vec<Derivative> {
    let mut out = vec![Derivative::Value];
    if order >= 1 {
        out.extend((0..dim).map(Derivative::D));
    }
    if order >= 2 {
        for a in 0..dim {
            for b in a..dim {
                out.push(Derivative::D2(a, b));
            }
        }
        out.push(Derivative::Laplacian);
    }
    out
}
