//! Operators between two point sets: sources (the particles) to targets (arbitrary points),
//! with mirror planes and parities, on uniformly random clouds.
//!
//! # Tolerance
//! As in `reproduction`: the weights of a stencil whose condition estimate is `kappa` carry a
//! relative error of order `kappa eps`, so the estimate of a quadratic field, reproduced exactly
//! in exact arithmetic at order 2, is within `(50 kappa + n) eps (sum_j |w_j|) max_j |f_j|` of
//! the exact derivative (`n` the neighbours of the stencil, for the rounding of the sums).
//! A wrong weight shows as a truncation error of the size of the neglected terms instead.

use msph::prelude::*;
use msph::validation::random_points;

/// A quadratic `f(x) = c0 + sum_a b_a x_a + sum_{a <= b} A_ab x_a x_b` and its exact
/// derivatives.
struct Quad<const D: usize> {
    c0: f64,
    b: [f64; D],
    a: [[f64; D]; D],
}

impl<const D: usize> Quad<D> {
    fn value(&self, x: &[f64; D]) -> f64 {
        let mut s = self.c0;
        for i in 0..D {
            s += self.b[i] * x[i];
            for j in i..D {
                s += self.a[i][j] * x[i] * x[j];
            }
        }
        s
    }
    fn d(&self, x: &[f64; D], k: usize) -> f64 {
        let mut s = self.b[k];
        for i in 0..D {
            for j in i..D {
                if i == k {
                    s += self.a[i][j] * x[j];
                }
                if j == k {
                    s += self.a[i][j] * x[i];
                }
            }
        }
        s
    }
    fn laplacian(&self) -> f64 {
        (0..D).map(|i| 2.0 * self.a[i][i]).sum()
    }
    fn exact(&self, d: Derivative, x: &[f64; D]) -> f64 {
        match d {
            Derivative::Value => self.value(x),
            Derivative::D(k) => self.d(x, k),
            Derivative::Laplacian => self.laplacian(),
            Derivative::Partial(_) => unreachable!("not requested here"),
            Derivative::D2(i, j) if i == j => 2.0 * self.a[i][i],
            Derivative::D2(i, j) => self.a[i.min(j)][i.max(j)],
        }
    }
}

/// Builds source-to-target operators for the field of parities `parity` and checks every
/// requested output at every target; returns the largest error in units of its tolerance.
fn check<const D: usize>(
    sources: &Cloud<D>,
    targets: &[[f64; D]],
    h: &[f64],
    planes: &[MirrorPlane],
    parity: &[Parity],
    f: &Quad<D>,
) -> f64 {
    let mut reqs = vec![Derivative::Value, Derivative::Laplacian];
    reqs.extend((0..D).map(Derivative::D));
    let mut b = OperatorBuilder::new(sources, &GaussianPolynomial)
        .targets(targets, h)
        .requests(reqs.iter().copied());
    for &p in planes {
        b = b.mirror(p);
    }
    let ops = b.build().expect("targets build");
    assert_eq!(ops.len(), targets.len());
    assert_eq!(ops.n_sources(), sources.len());
    let fv: Vec<f64> = sources.positions().iter().map(|x| f.value(x)).collect();
    let fmax = fv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for d in reqs {
        let op = ops.operator(d, parity).unwrap();
        assert_eq!(op.matrix.nrows(), targets.len());
        assert_eq!(op.matrix.ncols(), sources.len());
        let est = op.apply(&fv);
        for (t, x) in targets.iter().enumerate() {
            let rep = ops.reports()[t];
            let (_, w) = op.matrix.row(t);
            let wsum: f64 = w.iter().map(|v| v.abs()).sum::<f64>()
                + ops
                    .raw(d)
                    .unwrap()
                    .row(t)
                    .1
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>();
            let tol = (50.0 * rep.condition + rep.neighbours as f64)
                * f64::EPSILON
                * wsum
                * (fmax + op.offset[t].abs());
            let e = (est[t] - f.exact(d, x)).abs();
            assert!(
                e <= tol,
                "{D}D {d} at target {t} {x:?}: {} vs {} (error {e:e}, tolerance {tol:e})",
                est[t],
                f.exact(d, x)
            );
            worst = worst.max(e / tol);
        }
    }
    worst
}

fn random_cloud<const D: usize>(n: usize, seed: u64) -> Cloud<D> {
    let p = random_points::<D>(n, seed);
    let h = smoothing_lengths_knn(&p, 1.3).unwrap();
    Cloud::new(p, vec![1.0 / n as f64; n], h).unwrap()
}

/// Targets: random points in the box, and the midpoints between consecutive sources.
fn targets<const D: usize>(c: &Cloud<D>, m: usize, seed: u64) -> (Vec<[f64; D]>, Vec<f64>) {
    let mut t = random_points::<D>(m, seed);
    let p = c.positions();
    for k in 0..m.min(p.len() - 1) {
        t.push(std::array::from_fn(|a| 0.5 * (p[k][a] + p[k + 1][a])));
    }
    let hm = c.smoothing_lengths().iter().sum::<f64>() / c.len() as f64;
    let h = vec![hm; t.len()];
    (t, h)
}

#[test]
fn quadratics_are_exact_at_targets_in_1d_with_mirrors() {
    // Staggered points of a 1D line: sources on [0, 1] with both ends on mirror planes, targets
    // at the midpoints and at random places, h by the paper's rule.
    let n = 60;
    let mut x: Vec<f64> = random_points::<1>(n - 2, 11).iter().map(|p| p[0]).collect();
    x.push(0.0);
    x.push(1.0);
    x.sort_by(f64::total_cmp);
    let h = smoothing_lengths_1d(&x, 1.5).unwrap();
    let v = volumes_1d(&x, 0.0, 1.0).unwrap();
    let c = Cloud::new(x.iter().map(|&v| [v]).collect(), v, h.clone()).unwrap();
    let mid: Vec<[f64; 1]> = x.windows(2).map(|w| [0.5 * (w[0] + w[1])]).collect();
    let hm: Vec<f64> = h.windows(2).map(|w| w[0].max(w[1])).collect();
    let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)];
    // Even at x = 0: a + c x^2 is reproduced there; at x = 1 only the plane at 0 has a parity
    // a quadratic can satisfy, so the second check uses the plane at 0 alone.
    let even = Quad::<1> {
        c0: 2.0,
        b: [0.0],
        a: [[3.0]],
    };
    let w = check(&c, &mid, &hm, &planes[..1], &[Parity::Even], &even);
    assert!(w <= 1.0);
    // Odd at x = 0 and odd about 1.5 at x = 1: f = 1.5 x.
    let odd = Quad::<1> {
        c0: 0.0,
        b: [1.5],
        a: [[0.0]],
    };
    let w = check(
        &c,
        &mid,
        &hm,
        &planes,
        &[Parity::Odd, Parity::OddAbout(1.5)],
        &odd,
    );
    assert!(w <= 1.0);
}

#[test]
fn quadratics_are_exact_at_targets_in_2d_with_a_mirror() {
    let c = random_cloud::<2>(3000, 5);
    let (t, h) = targets(&c, 500, 6);
    // Even across y = 0: no odd powers of y.
    let f = Quad::<2> {
        c0: 1.0,
        b: [0.7, 0.0],
        a: [[2.0, 0.0], [0.0, -1.5]],
    };
    check(&c, &t, &h, &[MirrorPlane::new(1, 0.0)], &[Parity::Even], &f);
    // No planes, a full quadratic.
    let f = Quad::<2> {
        c0: -0.3,
        b: [0.7, 1.1],
        a: [[2.0, 0.9], [0.0, -1.5]],
    };
    check(&c, &t, &h, &[], &[], &f);
}

#[test]
fn quadratics_are_exact_at_targets_in_3d_with_mirrors() {
    let c = random_cloud::<3>(6000, 9);
    let (t, h) = targets(&c, 400, 10);
    // Even across z = 0 and x = 0: no odd powers of x or z.
    let f = Quad::<3> {
        c0: 1.0,
        b: [0.0, 0.4, 0.0],
        a: [[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 0.5]],
    };
    let planes = [MirrorPlane::new(2, 0.0), MirrorPlane::new(0, 0.0)];
    check(&c, &t, &h, &planes, &[Parity::Even, Parity::Even], &f);
}

#[test]
fn targets_at_the_particles_reproduce_the_square_operators() {
    // Targets placed on the particles, with their smoothing lengths, give the particles' rows.
    // Eq. 2.5 everywhere: the boundary fit chooses by the first moment at the rule's h, which a
    // target given the fit's enlarged h does not see; and no positive refit, which serves the
    // particles' square operators only (a target row has no diagonal).
    let c = random_cloud::<2>(800, 21);
    let sq = OperatorBuilder::new(&c, &GaussianPolynomial)
        .moment_system(msph::operators::MomentSystem::Kernel)
        .stability(msph::operators::Stability::Report)
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    let h = sq.reports().iter().map(|r| r.h).collect::<Vec<_>>();
    let rect = OperatorBuilder::new(&c, &GaussianPolynomial)
        .targets(c.positions(), &h)
        .adaptive(None)
        .moment_system(msph::operators::MomentSystem::Kernel)
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    let a = sq.matrix(Derivative::Laplacian).unwrap();
    let b = rect.matrix(Derivative::Laplacian).unwrap();
    for i in 0..c.len() {
        let (ca, wa) = a.row(i);
        let (cb, wb) = b.row(i);
        assert_eq!(ca, cb, "row {i}");
        for (x, y) in wa.iter().zip(wb) {
            // The same arithmetic up to the order of the columns: round-off.
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                "row {i}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn a_bad_target_is_named() {
    let c = random_cloud::<2>(200, 3);
    let t = vec![[0.5, 0.5], [f64::NAN, 0.1]];
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .targets(&t, &[0.1, 0.1])
        .request(Derivative::Value)
        .build()
        .unwrap_err();
    assert!(matches!(e, MsphError::AtTarget { target: 1, .. }), "{e}");
}

/// Whether `p` lies in the convex hull of `pts` (2D: Andrew's monotone chain, then the sign of
/// every edge's cross product).
fn in_hull(pts: &[[f64; 2]], p: &[f64; 2]) -> bool {
    let mut s: Vec<[f64; 2]> = pts.to_vec();
    s.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(s.iter())
        } else {
            Box::new(s.iter().rev())
        };
        for q in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    (0..hull.len()).all(|k| cross(&hull[k], &hull[(k + 1) % hull.len()], p) >= 0.0)
}

/// A 50 x 50 grid of targets over the bounding box of 2,500 uniformly random sources builds
/// with the defaults, the targets outside the sources' convex hull included (there the
/// stencils extrapolate; a stencil whose quality stays above the limit is kept, marked poor
/// and counted). The errors of the value, the x derivative and the Laplacian of
/// `f = sin(pi x) cos(pi y)` are measured apart inside and outside the hull.
///
/// Tolerances: the truncation of the order-2 fit at the mean smoothing length `h` (about 0.03
/// here), `pi^3 h^3` for the value, `pi^3 h^2` for the first derivative and `pi^4 h` for the
/// Laplacian (first order on scattered points); outside the hull ten times these (one-sided,
/// extrapolating stencils). Measured: inside 1.4e-4 / 1.2e-2 / 0.97, outside 1.7e-3 / 7.4e-2 /
/// 3.2 (of 2,303 and 197 targets), 2 targets poor.
#[test]
fn a_grid_over_the_bounding_box_builds_with_the_defaults() {
    let src = random_points::<2>(2500, 11);
    let cloud = Cloud::from_positions(src.clone()).expect("cloud");
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &src {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let m = 50;
    let grid: Vec<[f64; 2]> = (0..m * m)
        .map(|k| {
            let (i, j) = (k % m, k / m);
            [
                lo[0] + (hi[0] - lo[0]) * i as f64 / (m - 1) as f64,
                lo[1] + (hi[1] - lo[1]) * j as f64 / (m - 1) as f64,
            ]
        })
        .collect();
    let hm = cloud.smoothing_lengths().iter().sum::<f64>() / cloud.len() as f64;
    let h = vec![hm; grid.len()];
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .targets(&grid, &h)
        .request(Derivative::Value)
        .request(Derivative::D(0))
        .request(Derivative::D(1))
        .request(Derivative::Laplacian)
        .build()
        .expect("a grid over the bounding box builds with the defaults");
    let pi = std::f64::consts::PI;
    let f = |x: &[f64; 2]| (pi * x[0]).sin() * (pi * x[1]).cos();
    let fx = |x: &[f64; 2]| pi * (pi * x[0]).cos() * (pi * x[1]).cos();
    let u: Vec<f64> = src.iter().map(f).collect();
    let apply = |d: Derivative| ops.matrix(d).expect("requested").mul_vec(&u);
    let (v, gx, lap) = (
        apply(Derivative::Value),
        apply(Derivative::D(0)),
        apply(Derivative::Laplacian),
    );
    // [value, d/dx, laplacian] worst errors inside and outside the hull.
    let mut err = [[0.0f64; 3]; 2];
    let mut counts = [0usize; 2];
    for (k, x) in grid.iter().enumerate() {
        let side = usize::from(!in_hull(&src, x));
        counts[side] += 1;
        let e = [
            (v[k] - f(x)).abs(),
            (gx[k] - fx(x)).abs(),
            (lap[k] + 2.0 * pi * pi * f(x)).abs(),
        ];
        for c in 0..3 {
            assert!(e[c].is_finite(), "target {k} at {x:?}: error {}", e[c]);
            err[side][c] = err[side][c].max(e[c]);
        }
    }
    eprintln!(
        "inside {} targets: max errors value/dx/lap {:?}; outside {}: {:?}; poor {}",
        counts[0],
        err[0],
        counts[1],
        err[1],
        ops.summary().poor
    );
    assert!(counts[1] > 0, "the grid's corners lie outside the hull");
    let tol = [
        pi.powi(3) * hm.powi(3),
        pi.powi(3) * hm * hm,
        pi.powi(4) * hm,
    ];
    for c in 0..3 {
        assert!(
            err[0][c] <= tol[c],
            "inside, output {c}: {:?} vs {tol:?}",
            err[0]
        );
        assert!(
            err[1][c] <= 10.0 * tol[c],
            "outside, output {c}: {:?} vs {tol:?}",
            err[1]
        );
    }
    // Only extrapolating targets are poor, and the summary counts them.
    let poor: Vec<usize> = (0..grid.len()).filter(|&k| ops.reports()[k].poor).collect();
    assert_eq!(poor.len(), ops.summary().poor);
    for &k in &poor {
        assert!(
            !in_hull(&src, &grid[k]),
            "target {k} at {:?} is poor inside the hull",
            grid[k]
        );
    }
}
