//! Convergence of the order-2 (MSPH) estimates of a smooth, non-polynomial field as the spacing
//! halves, on uniform, smoothly graded and jittered clouds, interior and boundary particles
//! measured separately.
//!
//! # Prediction (truncation analysis)
//! Write `f(x_j) = P_2(x_j - x_i) + R_ij`, `P_2` the Taylor polynomial of degree 2 and `R_ij =
//! O(|x_j - x_i|^3) = O(h^3)` on the support. Since the order-2 system reproduces `P_2`
//! exactly, the error of the scaled unknowns `h^|beta| F_beta` is `B^{-1} sum_j Phi(j) R_ij V_j
//! = O(h^3)` (`B` and `Phi` are O(1) in scaled coordinates), so
//! - on a general cloud: value `O(h^3)`, gradient `O(h^2)`, second derivatives `O(h)` (the
//!   paper's "second-, first- and zeroth-order consistent": one order above the consistency,
//!   in the max norm, as `h = c Delta` with `c` fixed);
//! - on a symmetric stencil (uniform interior) the cubic part of `R` is odd in `xi`, so it
//!   reaches only the (odd) gradient rows of the system, and the even rows (value, second
//!   derivatives) see the quartic part first: value `O(h^4)`, gradient `O(h^2)`, second
//!   derivatives `O(h^2)`;
//! - on a smoothly graded cloud (a fixed smooth map of a uniform lattice) the stencil's
//!   asymmetry is itself `O(h)`, so the cubic part enters the even rows one order down:
//!   again `O(h^4)`, `O(h^2)`, `O(h^2)` asymptotically;
//! - at the boundary (one-sided supports) no cancellation: `O(h^3)`, `O(h^2)`, `O(h)`;
//! - on a jittered cloud (fresh random offsets of up to 0.3 spacings at each level) no
//!   cancellation anywhere: `O(h^3)`, `O(h^2)`, `O(h)`.
//!
//! # What is asserted
//! The observed order (least-squares slope over all levels but the coarsest) must reach the
//! *guaranteed* order (3, 2, 1) less a margin of 0.3 everywhere, and, in the interior of the
//! uniform clouds, the superconvergent orders (4, 2, 2) less 0.3. Round-off (of order
//! `kappa eps / h^k`, below 1e-9 here) stays far below the errors measured. The table is
//! printed with `--nocapture`.
//!
//! # What is measured (interior / boundary)
//! Uniform: value 4.0 / 3.0, gradient 2.0 / 2.0, second derivatives 2.0 / 1.0 in 1D and 2D
//! (3D, coarser levels: 3.9 / 2.9, 1.9 / 2.0, 1.9 / 1.0). Graded: the same within 0.2
//! (value 3.6 to 3.9 in the interior: the superconvergence is reached slowly). Jittered: value
//! 2.8 to 3.6, gradient 1.9 to 2.0, second derivatives 0.9 to 1.9 in the interior, where the
//! `O(h)` jitter term takes over from the `O(h^2)` symmetric one only on fine levels (2D:
//! 1.7, 1.4, 1.2 from level to level), and 1.0 at the boundary.
use crate::common::*;
use msph::prelude::*;
use std::f64::consts::PI;

/// The field `prod_a sin(2 pi x_a + phi_a)` and its derivatives.
fn field<const D: usize>(x: &[f64; D], d: Derivative) -> f64 {
    const PHASE: [f64; 3] = [0.3, 1.1, 2.0];
    let k = 2.0 * PI;
    let s: [f64; D] = std::array::from_fn(|a| (k * x[a] + PHASE[a]).sin());
    let c: [f64; D] = std::array::from_fn(|a| (k * x[a] + PHASE[a]).cos());
    let prod_except =
        |skip: &[usize]| -> f64 { (0..D).filter(|a| !skip.contains(a)).map(|a| s[a]).product() };
    match d {
        Derivative::Value => prod_except(&[]),
        Derivative::D(a) => k * c[a] * prod_except(&[a]),
        Derivative::D2(a, b) if a == b => -k * k * prod_except(&[]),
        Derivative::D2(a, b) => k * k * c[a] * c[b] * prod_except(&[a, b]),
        Derivative::Laplacian => -(D as f64) * k * k * prod_except(&[]),
        Derivative::Partial(_) => unreachable!("not requested here"),
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Family {
    Uniform,
    Graded,
    Jittered,
}

/// `u` on the uniform lattice of `n` points per axis, and the cloud: `x = u` (uniform); a fixed
/// smooth graded map of `u` (graded): in 1D `x = (exp(3u) - 1) / (exp(3) - 1)`, spacings varying
/// by a factor e^3 = 20 across the line, adjacent spacings differing by `exp(3 du)` (1.16 at
/// du = 1/40 down to 1.005 at du = 1/640); in 2D/3D the isotropic map
/// `x = u exp(|u| - |u|_max)` of [`common::graded_map_alpha`], spacings varying by a factor
/// 4.1 (2D) or 5.7 (3D) and cell aspect ratios up to `1 + |u|_max` (2.4, 2.7); or `u` plus fresh random offsets of up to 0.3 spacings on interior
/// coordinates (jittered).
fn cloud<const D: usize>(family: Family, n: usize, seed: u64) -> (Vec<[f64; D]>, Cloud<D>) {
    let (u, cell) = lattice::<D>(0.0, 1.0, n);
    let du = 1.0 / (n - 1) as f64;
    let mut rng = Rng(seed);
    let phi = |t: f64| ((3.0 * t).exp() - 1.0) / (3.0f64.exp() - 1.0);
    let map = |p: [f64; D]| {
        if D == 1 {
            p.map(phi)
        } else {
            graded_map_alpha(p, 1.0)
        }
    };
    let x: Vec<[f64; D]> = u
        .iter()
        .map(|&p| match family {
            Family::Uniform => p,
            Family::Graded => map(p),
            Family::Jittered => p.map(|c| {
                if c == 0.0 || c == 1.0 {
                    c
                } else {
                    c + rng.range(-0.3, 0.3) * du
                }
            }),
        })
        .collect();
    // Volumes: the lattice cell (halved on faces), times the map's Jacobian when graded.
    let v: Vec<f64> = u
        .iter()
        .zip(&cell)
        .map(|(&p, &c)| {
            if family == Family::Graded {
                c * jacobian(map, p)
            } else {
                c
            }
        })
        .collect();
    // Smoothing lengths: the paper's rule in 1D and the k-nearest rule on the uniform and
    // jittered 2D/3D clouds; on the graded 2D/3D clouds `h = 1.5 du s`, with `s` the largest
    // stretch of the map (the longest column of its Jacobian), a smooth h field that covers
    // 1.5 spacings in the most stretched direction. (The geometric-mean stretch `J^(1/D)` is
    // too short across the anisotropic cells near the far faces, where one-sided supports then
    // hold fewer than two layers: condition estimates of 1e5 and boundary gradient errors of
    // order one that barely converge.) (The k-nearest rule gives there an h that is only
    // piecewise smooth: which neighbour is the 2D-th nearest switches across the cloud and
    // between levels as the cells' aspect ratio varies, so the error constant at the boundary
    // jumps from level to level and the observed orders scatter, 1.6 to 3.1 for the value.)
    let h = if family == Family::Graded && D > 1 {
        u.iter().map(|&p| 1.5 * du * stretch(map, p)).collect()
    } else {
        smoothing(&x, 1.5)
    };
    (u, Cloud::new(x, v, h).unwrap())
}

/// The longest column of the Jacobian of `map` at `u` (central differences).
fn stretch<const D: usize>(map: impl Fn([f64; D]) -> [f64; D], u: [f64; D]) -> f64 {
    let e = 1e-6;
    (0..D)
        .map(|a| {
            let (mut up, mut um) = (u, u);
            up[a] += e;
            um[a] -= e;
            let (xp, xm) = (map(up), map(um));
            (0..D)
                .map(|b| ((xp[b] - xm[b]) / (2.0 * e)).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// The error measure: the max norm, except on jittered clouds, where it is the root mean
/// square: the max over ever more random stencils samples ever rarer unfavourable ones (an
/// extreme-value effect on top of the truncation order, which makes the max-norm orders
/// fluctuate between about 2 and 3.5 for the value in 1D).
fn norm(family: Family, e: &[f64]) -> f64 {
    if family == Family::Jittered {
        (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
    } else {
        e.iter().copied().fold(0.0, f64::max)
    }
}

/// Errors (interior, boundary) of each derivative in `ds`, in the measure of [`norm`].
fn errors<const D: usize>(family: Family, n: usize, ds: &[Derivative]) -> Vec<(f64, f64)> {
    let (u, cloud) = cloud::<D>(family, n, 17 + n as u64);
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .requests(ds.iter().copied())
        .build()
        .unwrap();
    let f: Vec<f64> = cloud
        .positions()
        .iter()
        .map(|x| field(x, Derivative::Value))
        .collect();
    let du = 1.0 / (n - 1) as f64;
    ds.iter()
        .map(|&d| {
            let mut est = vec![0.0; cloud.len()];
            ops.apply_into(d, &f, &mut est).unwrap();
            // Interior: a fixed region of the lattice; boundary: the three layers of lattice
            // points nearest a face (their supports, 2h = 3 spacings, are cut).
            let (mut ei, mut eb) = (Vec::new(), Vec::new());
            for (k, x) in cloud.positions().iter().enumerate() {
                let e = (est[k] - field(x, d)).abs();
                if u[k].iter().all(|&c| (0.3..=0.7).contains(&c)) {
                    ei.push(e);
                }
                if u[k].iter().any(|&c| c < 2.5 * du || c > 1.0 - 2.5 * du) {
                    eb.push(e);
                }
            }
            (norm(family, &ei), norm(family, &eb))
        })
        .collect()
}

/// Runs the levels, prints the table, and checks the orders of the finest pair.
fn study<const D: usize>(family: Family, levels: &[usize], ds: &[Derivative]) {
    let errs: Vec<Vec<(f64, f64)>> = levels.iter().map(|&n| errors::<D>(family, n, ds)).collect();
    for (k, &d) in ds.iter().enumerate() {
        let mut line = format!("{D}D {family:?} {d}:");
        for (l, &n) in levels.iter().enumerate() {
            let (ei, eb) = errs[l][k];
            line += &format!(" n={n} int {ei:.2e} bnd {eb:.2e}");
            if l > 0 {
                let ratio = (levels[l] - 1) as f64 / (levels[l - 1] - 1) as f64;
                let (pi, pb) = errs[l - 1][k];
                line += &format!(
                    " [{:.2} {:.2}]",
                    (pi / ei).ln() / ratio.ln(),
                    (pb / eb).ln() / ratio.ln()
                );
            }
        }
        // The observed order: least-squares slope of log(error) against log(spacing) over all
        // levels but the coarsest (pre-asymptotic).
        let slope = |sel: fn(&(f64, f64)) -> f64| {
            let pts: Vec<(f64, f64)> = levels[1..]
                .iter()
                .zip(&errs[1..])
                .map(|(&n, e)| ((1.0 / (n - 1) as f64).ln(), sel(&e[k]).ln()))
                .collect();
            let m = pts.len() as f64;
            let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
            let (mx, my) = (sx / m, sy / m);
            let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
            num / den
        };
        let orders = (slope(|e| e.0), slope(|e| e.1));
        println!("{line} => orders int {:.2} bnd {:.2}", orders.0, orders.1);
        let guaranteed = 3.0 - d.degree() as f64;
        let symmetric = match d.degree() {
            0 => 4.0,
            _ => 2.0,
        };
        // The superconvergence is asserted on the uniform clouds; on the graded ones it is
        // asymptotic only (the asymmetry term has a large constant: measured 3.6 to 3.9 for
        // the value on the levels run), so the guaranteed order is asserted there.
        let interior = if family == Family::Uniform {
            symmetric
        } else {
            guaranteed
        };
        let margin = 0.3;
        assert!(
            orders.0 >= interior - margin,
            "{D}D {family:?} {d}: interior order {:.2} below {interior}",
            orders.0
        );
        assert!(
            orders.1 >= guaranteed - margin,
            "{D}D {family:?} {d}: boundary order {:.2} below {guaranteed}",
            orders.1
        );
    }
}

#[test]
fn convergence_1d() {
    let ds = [Derivative::Value, Derivative::D(0), Derivative::D2(0, 0)];
    for family in [Family::Uniform, Family::Graded, Family::Jittered] {
        study::<1>(family, &[41, 81, 161, 321, 641], &ds);
    }
}

#[test]
fn convergence_2d() {
    let ds = [
        Derivative::Value,
        Derivative::D(0),
        Derivative::D(1),
        Derivative::D2(0, 0),
        Derivative::D2(0, 1),
        Derivative::Laplacian,
    ];
    for family in [Family::Uniform, Family::Graded, Family::Jittered] {
        study::<2>(family, &[21, 41, 81, 161], &ds);
    }
}

#[test]
fn convergence_3d() {
    let ds = [
        Derivative::Value,
        Derivative::D(2),
        Derivative::D2(1, 2),
        Derivative::Laplacian,
    ];
    for family in [Family::Uniform, Family::Graded, Family::Jittered] {
        study::<3>(family, &[11, 21, 41], &ds);
    }
}
