//! Polynomial reproduction on random clouds (proptest).
//!
//! Clouds: uniform, jittered and strongly graded layouts ([`common::Layout`]) of the unit
//! interval, square or cube, always truncated by the domain boundary, so that the particles on
//! faces, edges and corners have one-sided supports. Smoothing lengths by the paper's rule in
//! 1D and the k-nearest rule in 2D/3D, factor `c`, with all four kernels.
//!
//! # Which h factors keep the moment matrix regular
//! The survey (`cargo test --release --test reproduction -- --ignored --nocapture`) gives, for
//! the largest condition estimate over 16 clouds (Gaussian kernel, order 2):
//! - 1D, uniform and graded: `c = 1` is singular at the two ends of the line (the end
//!   particle's second neighbour sits at `q = 2`, where every kernel vanishes, leaving two
//!   points for three unknowns); `c >= 1.05` is regular with condition below 6e2.
//! - 1D, jittered by `J = 0.2` spacings: regular for `c >= 1.4` (the end-particle bound
//!   `c > (1 + (1 + 2J)/(1 - J)) / 2 = 1.375` of [`common::JITTER_1D`]), singular at some
//!   ends below.
//! - 2D and 3D with the k-nearest rule: regular on every layout for `c` in [1, 2.5], condition
//!   below 2e5 (jittered by 0.4 spacings at c near 1) and below 3e3 otherwise.
//!
//! The properties therefore draw `c` from [1.05, 2.5] in 1D (uniform, graded), [1.4, 2.5]
//! in 1D (jittered) and [1, 2.5] in 2D and 3D.
//!
//! # Tolerance
//! The computed weights of particle `i` solve a moment system whose (row-equilibrated, scaled)
//! condition estimate is `kappa_i` (`ParticleReport::condition`), so they carry a relative
//! error of order `kappa_i eps`, and the estimate `sum_j w_ij f_j` an absolute error bounded by
//! `kappa_i eps sum_j |w_ij| max_j |f_j|`, plus `n_i eps sum_j |w_ij| max_j |f_j|` for the
//! rounding of the `n_i`-term sums (assembly and mat-vec). The properties assert
//! `|estimate - exact| <= (50 kappa_i + n_i) eps (sum_j |w_ij|) max_j |f_j|`; the factor 50
//! covers the size of the system (up to 10), the factor-3 looseness of Hager's estimate and
//! the rounding of the field values. Over the cases run, the largest error is 0.03 to 0.3 of
//! this tolerance. A wrong weight would show as a truncation
//! error of the size of the neglected Taylor terms, orders of magnitude above (see
//! `cubic_is_not_reproduced`).
use crate::common::*;
use msph::prelude::*;
use proptest::prelude::*;

const KERNELS: [&str; 4] = ["gaussian", "exponential", "quartic", "cubic"];

/// Builds at `order` on the cloud and checks every derivative of `f` up to `degree` at every
/// particle; returns the largest error in units of its tolerance.
fn check<const D: usize>(
    cloud: &Cloud<D>,
    kernel: &str,
    order: usize,
    f: &Quadratic<D>,
) -> std::result::Result<f64, TestCaseError> {
    let k = kernel_by_name(kernel).unwrap();
    let reqs = all_derivatives(D, order);
    let ops = OperatorBuilder::new(cloud, &k)
        .order(order)
        .requests(reqs.iter().copied())
        .build()
        .map_err(|e| TestCaseError::fail(format!("build failed: {e}")))?;
    let fv: Vec<f64> = cloud.positions().iter().map(|x| f.value(x)).collect();
    let fmax = fv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for d in reqs {
        let w = ops.weights(d).unwrap();
        let mut est = vec![0.0; cloud.len()];
        ops.apply_into(d, &fv, &mut est).unwrap();
        for (i, x) in cloud.positions().iter().enumerate() {
            let exact = match d {
                Derivative::Value => fv[i],
                Derivative::D(a) => f.gradient(x, a),
                Derivative::D2(a, b) => f.hess[a][b],
                Derivative::Laplacian => f.laplacian(),
                Derivative::Partial(_) => unreachable!("not requested here"),
            };
            let rep = ops.reports()[i];
            prop_assert_eq!(rep.order, order);
            let wsum: f64 = w[ops.pattern().row_range(i)].iter().map(|v| v.abs()).sum();
            let tol = (50.0 * rep.condition + rep.neighbours as f64) * f64::EPSILON * wsum * fmax;
            let err = (est[i] - exact).abs();
            prop_assert!(
                err <= tol,
                "{}D order {} {} {}: particle {} at {:?}: {} vs {} (error {:e}, tol {:e}, kappa {:e})",
                D, order, kernel, d, i, x, est[i], exact, err, tol, rep.condition
            );
            worst = worst.max(err / tol);
        }
    }
    Ok(worst)
}

fn kind_of(k: usize) -> Layout {
    [Layout::Uniform, Layout::Jittered, Layout::Graded][k]
}

fn run<const D: usize>(
    kind: usize,
    n: usize,
    c01: f64,
    kernel: usize,
    seed: u64,
) -> std::result::Result<(), TestCaseError> {
    let kind = kind_of(kind);
    let (lo, hi) = match (D, kind) {
        (1, Layout::Jittered) => (1.4, 2.5),
        (1, _) => (1.05, 2.5),
        _ => (1.0, 2.5),
    };
    let c = lo + (hi - lo) * c01;
    let mut rng = Rng(seed);
    let (p, v) = layout::<D>(kind, n, &mut rng);
    let h = smoothing(&p, c);
    let cloud = Cloud::new(p, v, h).unwrap();
    for order in 0..=2 {
        let f = Quadratic::<D>::random(&mut rng, order);
        check(&cloud, KERNELS[kernel], order, &f)?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Order 2 reproduces quadratics (value, gradient, Hessian, Laplacian), order 1 linear
    /// fields (value, gradient), order 0 constants, in 1D.
    #[test]
    fn reproduction_1d(kind in 0..3usize, n in 30..150usize, c in 0.0..=1.0f64,
                       kernel in 0..4usize, seed in any::<u64>()) {
        run::<1>(kind, n, c, kernel, seed)?;
    }

    /// The same in 2D.
    #[test]
    fn reproduction_2d(kind in 0..3usize, n in 5..14usize, c in 0.0..=1.0f64,
                       kernel in 0..4usize, seed in any::<u64>()) {
        run::<2>(kind, n, c, kernel, seed)?;
    }

    /// The same in 3D.
    #[test]
    fn reproduction_3d(kind in 0..3usize, n in 4..7usize, c in 0.0..=1.0f64,
                       kernel in 0..4usize, seed in any::<u64>()) {
        run::<3>(kind, n, c, kernel, seed)?;
    }
}

/// A negative control: the tolerance discriminates. A cubic term is not in the order-2 basis,
/// so its Hessian estimate carries a truncation error of order `h` (the third derivative times
/// the first moments of the stencil), which must exceed the round-off tolerance by many orders
/// of magnitude on a jittered cloud.
#[test]
fn cubic_is_not_reproduced() {
    let mut rng = Rng(3);
    let (p, v) = layout::<2>(Layout::Jittered, 10, &mut rng);
    let h = smoothing(&p, 1.5);
    let cloud = Cloud::new(p.clone(), v, h).unwrap();
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .request(Derivative::D2(0, 0))
        .build()
        .unwrap();
    let f: Vec<f64> = p.iter().map(|x| x[0].powi(3)).collect();
    let est = ops.matrix(Derivative::D2(0, 0)).unwrap().mul_vec(&f);
    let w = ops.weights(Derivative::D2(0, 0)).unwrap();
    let worst = (0..cloud.len())
        .map(|i| {
            let wsum: f64 = w[ops.pattern().row_range(i)].iter().map(|v| v.abs()).sum();
            let r = ops.reports()[i];
            let tol = (50.0 * r.condition + r.neighbours as f64) * f64::EPSILON * wsum;
            (est[i] - 6.0 * p[i][0]).abs() / tol
        })
        .fold(0.0, f64::max);
    assert!(worst > 1e4, "cubic error only {worst} tolerances");
}
/// Largest condition estimate and number of failed builds over 16 clouds, by layout and h
/// factor.
fn survey<const D: usize>(n: usize) {
    for kind in [Layout::Uniform, Layout::Jittered, Layout::Graded] {
        let mut line = format!("{D}D {kind:?} n={n}:");
        for c10 in [10, 105, 11, 12, 14, 15, 17, 20, 25] {
            let c10 = if c10 > 30 { c10 } else { c10 * 10 };
            let c = c10 as f64 / 100.0;
            let mut worst: f64 = 0.0;
            let mut fails = 0;
            for seed in 0..16 {
                let mut rng = Rng(seed);
                let (p, v) = layout::<D>(kind, n, &mut rng);
                let h = smoothing(&p, c);
                let cloud = Cloud::new(p, v, h).unwrap();
                match OperatorBuilder::new(&cloud, &GaussianPolynomial)
                    .request(Derivative::Laplacian)
                    .condition_limit(1e300)
                    .build()
                {
                    Ok(ops) => {
                        worst = worst.max(
                            ops.reports()
                                .iter()
                                .map(|r| r.condition)
                                .fold(0.0, f64::max),
                        )
                    }
                    Err(_) => fails += 1,
                }
            }
            line += &format!(" c={c}: {worst:.1e}/{fails}");
        }
        println!("{line}");
    }
}

/// The survey behind the h-factor ranges of the module docs.
#[test]
#[ignore]
fn condition_survey() {
    survey::<1>(60);
    survey::<1>(150);
    survey::<2>(12);
    survey::<3>(7);
}

/// A uniformly random or clustered (10:1) cloud of `n` points, volumes 1/n (random) or by the
/// k-nearest-neighbour estimate (clustered), h by the k-nearest rule with factor `c`.
fn scattered<const D: usize>(clustered: bool, n: usize, c: f64, seed: u64) -> Cloud<D> {
    use msph::validation::Scatter;
    let kind = if clustered {
        Scatter::Clustered { seed }
    } else {
        Scatter::Random { seed }
    };
    let p = kind.points::<D>(n);
    let v = if clustered {
        volumes_knn(&p, msph::cloud::VOLUME_NEIGHBOURS[D - 1]).unwrap()
    } else {
        vec![1.0 / n as f64; n]
    };
    let h = smoothing_lengths_knn(&p, c).unwrap();
    Cloud::new(p, v, h).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Uniformly random and clustered clouds in 2D and 3D with the default support (the rule
    /// and the adaptive enlargement), h factor 1 to 2.5 on the k-nearest rule: every build
    /// succeeds and reproduces quadratics at order 2 to the round-off bound of the module docs.
    #[test]
    fn scattered_clouds_reproduce_quadratics(
        clustered in any::<bool>(),
        three in any::<bool>(),
        n in 150usize..900,
        c01 in 0.0f64..1.0,
        kernel in 0usize..4,
        seed in any::<u64>(),
    ) {
        let c = 1.0 + 1.5 * c01;
        let mut rng = Rng(seed);
        if three {
            let cloud = scattered::<3>(clustered, n, c, seed);
            check(&cloud, KERNELS[kernel], 2, &Quadratic::<3>::random(&mut rng, 2))?;
        } else {
            let cloud = scattered::<2>(clustered, n, c, seed);
            check(&cloud, KERNELS[kernel], 2, &Quadratic::<2>::random(&mut rng, 2))?;
        }
    }
}
