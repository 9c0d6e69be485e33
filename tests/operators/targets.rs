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
