//! The refinement and the remap: on a line the grading bound and the kept particles; in 2D the
//! error of a Laplacian falls where particles are added; the remap reproduces the
//! polynomials of its order, with the parities at mirror planes.

use super::*;
use crate::cloud::{lattice, smoothing_lengths_1d, volumes_1d, Cloud};
use crate::kernel::GaussianPolynomial;
use crate::neighbours::{MirrorPlane, Parity};
use crate::operators::{Derivative, OperatorBuilder};

fn line_cloud(x: &[f64]) -> Cloud<1> {
    Cloud::new(
        x.iter().map(|&p| [p]).collect(),
        volumes_1d(x, 0.0, 1.0).unwrap(),
        smoothing_lengths_1d(x, 1.5).unwrap(),
    )
    .unwrap()
}

/// A uniform layout of 101 particles asked for a tenth of its spacing on `[0.4, 0.45]`: the
/// particles outside the stretch are kept, the ratio of neighbouring spacings stays within the
/// grading 1.1 plus the rounding `1 / (2 M)` (measured: 1.105, 91 added), the finest spacing is the
/// request's, and nothing is added where nothing is asked.
#[test]
fn a_line_is_refined_where_asked_and_graded() {
    let x: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
    let target: Vec<f64> = x
        .iter()
        .map(|&p| if (0.4..=0.45).contains(&p) { 1e-3 } else { 1.0 })
        .collect();
    let r = refine_line(&x, &target, &LineOptions::default()).unwrap();
    assert!(r.added > 40, "{}", r.added);
    let dx: Vec<f64> = r.positions.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(dx.iter().all(|&d| d > 0.0));
    let finest = dx.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((finest / 1e-3 - 1.0).abs() < 0.05, "{finest}");
    let ratio = dx
        .windows(2)
        .map(|w| (w[1] / w[0]).max(w[0] / w[1]))
        .fold(0.0, f64::max);
    eprintln!(
        "line refinement: {} added, finest {finest:.3e}, largest neighbour ratio {ratio:.4}",
        r.added
    );
    assert!(ratio < 1.1 * 1.02, "{ratio}");
    for (p, o) in r.positions.iter().zip(&r.origin) {
        if let Some(i) = o {
            assert_eq!(*p, x[*i]);
        }
    }
    assert!(r.origin.iter().filter(|o| o.is_some()).count() > 60);
    let none = refine_line(&x, &vec![1.0; x.len()], &LineOptions::default()).unwrap();
    assert_eq!((none.added, none.positions), (0, x));
}

/// Bad requests are refused naming what is wrong.
#[test]
fn a_bad_request_is_refused() {
    let x = [0.0, 0.5, 1.0];
    let e = refine_line(&x, &[1.0, 0.0, 1.0], &LineOptions::default()).unwrap_err();
    assert!(e.to_string().contains("target spacing"), "{e}");
    let e = refine_line(&[0.0, 0.5, 0.4], &[1.0; 3], &LineOptions::default()).unwrap_err();
    assert!(e.to_string().contains("increasing"), "{e}");
}

/// The remap on a line with mirror planes at 0 and 1 reproduces the quadratics with the
/// parities (`1 + (x - 0.5)^2`-like even fields are not even at both planes, so: an even field
/// at 0 that is even about 1 is constant plus `x^2 (1 - x)^2`-like; at order 2 the constants
/// and, with odd parity at 0 and odd about 2 at 1, the line `2 x`) to round-off (1e-12 of the
/// field: the moment solves' condition ~1e4 times eps), and keeps the kept particles' values.
#[test]
fn the_remap_reproduces_its_order_with_parities() {
    let x: Vec<f64> = (0..=60).map(|i| (i as f64 / 60.0).powf(1.3)).collect();
    let mut target = vec![1.0; x.len()];
    target[..8].iter_mut().for_each(|t| *t = 2e-3);
    let r = refine_line(&x, &target, &LineOptions::default()).unwrap();
    let (old, new) = (line_cloud(&x), line_cloud(&r.positions));
    let opts = RemapOptions {
        planes: vec![MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)],
        ..RemapOptions::default()
    };
    let k = GaussianPolynomial;
    let even = remap_operator(&old, &new, &k, &[Parity::Even, Parity::Even], &opts).unwrap();
    let f: Vec<f64> = x.iter().map(|_| 3.0).collect();
    for v in even.apply(&f) {
        assert!((v - 3.0).abs() < 1e-12, "{v}");
    }
    let odd = remap_operator(&old, &new, &k, &[Parity::Odd, Parity::OddAbout(2.0)], &opts).unwrap();
    let g: Vec<f64> = x.iter().map(|&p| 2.0 * p).collect();
    for (v, p) in odd.apply(&g).iter().zip(&r.positions) {
        assert!((v - 2.0 * p).abs() < 1e-12, "{v} at {p}");
    }
    // Without planes, a quadratic anywhere (order 2), kept particles exactly.
    let free = remap_operator(&old, &new, &k, &[], &RemapOptions::default()).unwrap();
    let q = |p: f64| 1.0 - 2.0 * p + 5.0 * p * p;
    let out = free.apply(&x.iter().map(|&p| q(p)).collect::<Vec<_>>());
    for ((v, p), o) in out.iter().zip(&r.positions).zip(&r.origin) {
        assert!((v - q(*p)).abs() < 1e-10, "{v} at {p}");
        if let Some(i) = o {
            assert_eq!(*v, q(x[*i]));
        }
    }
}

/// A 2D problem with an exact solution: `u = exp(-|x - c|^2 / s^2)` (`s = 0.08`) on a
/// 21 x 21 lattice of `[0, 1]^2`, its MSPH Laplacian against `(4 r^2 / s^4 - 4 / s^2) u`. The
/// request asks for half the spacing within 0.2 of the centre; one pass of midpoint insertion
/// adds the edge midpoints and cell centres there, and the largest error within 0.12 of the
/// centre falls (measured: 2.6e2 to 4.2e1, 436 particles added; asserted: by 2). The remap from the
/// lattice to the refined cloud reproduces a quadratic to 1e-9 relative (round-off of the
/// moment solves).
#[test]
fn refining_a_2d_cloud_lowers_the_error_where_it_refines() {
    let (points, _) = lattice::<2>(0.0, 1.0, 21);
    let lat = Cloud::from_positions(points.clone()).unwrap();
    let (c, s) = ([0.5, 0.5], 0.08);
    let r2 = |p: &[f64; 2]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
    let u = |p: &[f64; 2]| (-r2(p) / (s * s)).exp();
    let lap = |p: &[f64; 2]| (4.0 * r2(p) / s.powi(4) - 4.0 / (s * s)) * u(p);
    let error = |cloud: &Cloud<2>| {
        let k = GaussianPolynomial;
        let ops = OperatorBuilder::new(cloud, &k)
            .request(Derivative::Laplacian)
            .build()
            .unwrap();
        let f: Vec<f64> = cloud.positions().iter().map(u).collect();
        let l = ops.operator(Derivative::Laplacian, &[]).unwrap().apply(&f);
        cloud
            .positions()
            .iter()
            .zip(&l)
            .filter(|(p, _)| r2(p).sqrt() < 0.12)
            .map(|(p, v)| (v - lap(p)).abs())
            .fold(0.0, f64::max)
    };
    let target: Vec<f64> = points
        .iter()
        .map(|p| if r2(p).sqrt() < 0.2 { 0.025 } else { 1.0 })
        .collect();
    let refined = refine_cloud(&lat, &target, &InsertOptions::default(), &|p| {
        Cloud::from_positions(p)
    })
    .unwrap();
    assert!(refined.added > 100, "{}", refined.added);
    let (before, after) = (error(&lat), error(&refined.cloud));
    eprintln!(
        "2D Laplacian error near the centre: {before:.3e} -> {after:.3e}, {} added",
        refined.added
    );
    assert!(after < 0.5 * before, "{before} -> {after}");
    let k = GaussianPolynomial;
    let remap = remap_operator(&lat, &refined.cloud, &k, &[], &RemapOptions::default()).unwrap();
    let q = |p: &[f64; 2]| 1.0 + p[0] - 2.0 * p[1] + 3.0 * p[0] * p[1] + p[1] * p[1];
    let out = remap.apply(&points.iter().map(q).collect::<Vec<_>>());
    for (v, p) in out.iter().zip(refined.cloud.positions()) {
        assert!(
            (v - q(p)).abs() < 1e-9 * q(p).abs().max(1.0),
            "{v} at {p:?}"
        );
    }
}

/// The graded request grows by at most the slope per unit distance from the particles that
/// ask, and leaves the others' own requests where they are finer.
#[test]
fn a_graded_request_grows_by_its_slope() {
    let p: Vec<[f64; 1]> = (0..11).map(|i| [i as f64 / 10.0]).collect();
    let mut t = vec![1.0; 11];
    t[0] = 0.01;
    let g = grade_request(&p, &t, &[0.1; 11], 0.2);
    for (i, &gi) in g.iter().enumerate() {
        let expected = (0.01 + 0.2 * i as f64 / 10.0).min(1.0);
        assert!((gi - expected).abs() < 1e-15, "{i}: {gi}");
    }
}
