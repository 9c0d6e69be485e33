//! Bad input gives typed errors, never a panic and never NaN weights; the fall-back policy
//! lowers and reports the order.

use msph::prelude::*;

fn cloud_1d(x: &[f64], c: f64) -> Cloud<1> {
    let h = smoothing_lengths_1d(x, c).unwrap();
    let v = vec![1.0; x.len()];
    Cloud::new(x.iter().map(|&v| [v]).collect(), v, h).unwrap()
}

#[test]
fn non_finite_positions() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = Cloud::<2>::new(
            vec![[0.0, 0.0], [1.0, bad], [2.0, 0.0]],
            vec![1.0; 3],
            vec![1.0; 3],
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                MsphError::NonFinitePosition {
                    particle: 1,
                    axis: 1,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = smoothing_lengths_knn::<2>(
            &[[0.0, 0.0], [1.0, bad], [2.0, 0.0], [3.0, 1.0], [0.5, 2.0]],
            1.5,
        )
        .unwrap_err();
        assert!(
            matches!(e, MsphError::NonFinitePosition { particle: 1, .. }),
            "{e:?}"
        );
        assert!(matches!(
            smoothing_lengths_1d(&[0.0, bad, 2.0], 1.5).unwrap_err(),
            MsphError::NonFinitePosition { particle: 1, .. }
        ));
        // A mirror plane at a non-finite position.
        let c = cloud_1d(&[0.0, 1.0, 2.0, 3.0], 1.5);
        let e = OperatorBuilder::new(&c, &GaussianPolynomial)
            .request(Derivative::Value)
            .mirror(MirrorPlane::new(0, bad))
            .build()
            .unwrap_err();
        assert!(matches!(e, MsphError::BadParameter { .. }), "{e:?}");
    }
}

#[test]
fn bad_smoothing_lengths_and_parameters() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Cloud::<1>::new(vec![[0.0], [1.0]], vec![1.0, 1.0], vec![1.0, bad]).unwrap_err();
        assert!(
            matches!(e, MsphError::BadSmoothingLength { particle: 1, .. }),
            "{e:?}"
        );
        let e = Cloud::<1>::new(vec![[0.0], [1.0]], vec![bad, 1.0], vec![1.0, 1.0]).unwrap_err();
        assert!(
            matches!(e, MsphError::BadVolume { particle: 0, .. }),
            "{e:?}"
        );
        assert!(matches!(
            smoothing_lengths_1d(&[0.0, 1.0, 2.0], bad).unwrap_err(),
            MsphError::BadParameter { .. }
        ));
        assert!(matches!(
            smoothing_lengths_knn::<1>(&[[0.0], [1.0], [2.0]], bad).unwrap_err(),
            MsphError::BadParameter { .. }
        ));
    }
    let c = cloud_1d(&[0.0, 1.0, 2.0, 3.0], 1.5);
    let build = |b: OperatorBuilder<'_, GaussianPolynomial, 1>| b.build().unwrap_err();
    let k = GaussianPolynomial;
    assert!(matches!(
        build(
            OperatorBuilder::new(&c, &k)
                .order(16)
                .request(Derivative::Value)
        ),
        MsphError::BadParameter { name: "order", .. }
    ));
    for limit in [1.0, 0.5, f64::NAN] {
        assert!(matches!(
            build(OperatorBuilder::new(&c, &k).condition_limit(limit)),
            MsphError::BadParameter { .. }
        ));
    }
    assert!(matches!(
        build(
            OperatorBuilder::new(&c, &k)
                .order(1)
                .request(Derivative::Laplacian)
        ),
        MsphError::OrderTooLow {
            needed: 2,
            order: 1,
            ..
        }
    ));
    assert!(matches!(
        build(OperatorBuilder::new(&c, &k).request(Derivative::D(1))),
        MsphError::BadAxis { axis: 1, dim: 1 }
    ));
    assert!(matches!(
        build(OperatorBuilder::new(&c, &k).mirror(MirrorPlane::new(2, 0.0))),
        MsphError::BadAxis { axis: 2, dim: 1 }
    ));
    let ops = OperatorBuilder::new(&c, &k)
        .request(Derivative::Value)
        .build()
        .unwrap();
    assert!(matches!(
        ops.matrix(Derivative::D(0)).unwrap_err(),
        MsphError::BadParameter { .. }
    ));
    let mut out = vec![0.0; 3];
    assert!(matches!(
        ops.apply_into(Derivative::Value, &[0.0; 4], &mut out)
            .unwrap_err(),
        MsphError::LengthMismatch {
            expected: 4,
            found: 3,
            ..
        }
    ));
}

#[test]
fn coincident_particles_in_1d() {
    let e = smoothing_lengths_1d(&[0.0, 0.5, 1.0, 0.5], 1.5).unwrap_err();
    assert!(matches!(e, MsphError::CoincidentParticles { .. }), "{e:?}");
    // The k-nearest rule fails only when the k-th neighbour coincides; otherwise the pair is
    // caught by the neighbour search of the build.
    let p = [[0.0], [0.5], [1.0], [0.5], [2.0], [2.5]];
    let e = smoothing_lengths_knn::<1>(&[[0.0], [0.0], [0.0], [1.0]], 1.5);
    assert!(
        matches!(e, Err(MsphError::CoincidentParticles { .. })),
        "{e:?}"
    );
    let h = smoothing_lengths_knn::<1>(&p, 1.5).unwrap();
    let c = Cloud::new(p.to_vec(), vec![1.0; 6], h).unwrap();
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::Value)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::CoincidentParticles {
                particle: 1,
                other: 3,
                ..
            }
        ),
        "{e:?}"
    );
}

/// The paper: a 1D particle needs at least three particles in its support at order 2 (the
/// moment matrix is 3 x 3). A cloud of two particles cannot serve any: a typed error naming
/// the last particle and the fix; a particle with two or one in its support is a typed error
/// naming it, and with several such particles the lowest index is named whatever the order of
/// the search.
#[test]
fn too_few_neighbours() {
    let c = Cloud::<1>::new(vec![[0.0], [1.0]], vec![1.0; 2], vec![1.0; 2]).unwrap();
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D2(0, 0))
        .build()
        .unwrap_err();
    assert!(
        matches!(e, MsphError::Unservable { particle: 1, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("lower the Taylor order"), "{e}");
    // Order 1 needs two: fine here.
    OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(1)
        .request(Derivative::D(0))
        .build()
        .unwrap();
    // Particles 7 and 3 far from the rest: the lowest index is reported.
    let mut x: Vec<f64> = (0..40).map(|i| i as f64).collect();
    x[7] = 1e4;
    x[3] = 2e4;
    let h = vec![1.5; 40];
    let c = Cloud::<1>::new(x.iter().map(|&v| [v]).collect(), vec![1.0; 40], h).unwrap();
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::Value)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::TooFewNeighbours {
                particle: 3,
                neighbours: 1,
                ..
            }
        ),
        "{e:?}"
    );
}

/// All 2D particles on a line: the order-2 and order-1 moment matrices are singular (no
/// information across the line), even with the support enlarged: a typed error. Under
/// `FallBack` the value falls back to order 0 (the Shepard estimate, which it can estimate),
/// reported at every particle; a first or second derivative cannot be estimated by order 0,
/// so asking for one is an error that says so, never a silent estimate.
#[test]
fn singular_moment_matrix_and_fall_back() {
    let n = 21;
    let p: Vec<[f64; 2]> = (0..n).map(|i| [i as f64 * 0.05, 0.3]).collect();
    let c = Cloud::new(p.clone(), vec![0.05; n], vec![0.15; n]).unwrap();
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D(0))
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::IllConditioned {
                particle: 0,
                order: 2,
                ..
            }
        ),
        "{e:?}"
    );
    let ops = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::Value)
        .on_ill_conditioned(IllConditioned::FallBack)
        .build()
        .unwrap();
    for r in ops.reports() {
        assert_eq!(r.order, 0, "{r:?}");
        assert!(r.condition.is_finite() && r.condition >= 1.0);
    }
    assert_eq!(ops.summary().fell_back, n);
    // Order 0 reproduces constants exactly (round-off).
    let v = ops
        .matrix(Derivative::Value)
        .unwrap()
        .mul_vec(&vec![2.5; n]);
    assert!(v.iter().all(|x| (x - 2.5).abs() < 1e-13), "{v:?}");
    for d in [
        Derivative::D(0),
        Derivative::D2(0, 0),
        Derivative::Laplacian,
    ] {
        let e = OperatorBuilder::new(&c, &GaussianPolynomial)
            .request(Derivative::Value)
            .request(d)
            .on_ill_conditioned(IllConditioned::FallBack)
            .build()
            .unwrap_err();
        assert!(
            matches!(e, MsphError::FallBackImpossible { particle: 0, .. }),
            "{d}: {e:?}"
        );
    }
}

/// A regular but ill-conditioned end particle (h factor just above 1 in 1D, so the end
/// particle's second neighbour is near the edge of its support): an error above a tight
/// condition limit, and under `FallBack` the order is lowered there, and only there.
#[test]
fn ill_conditioned_falls_back_where_needed() {
    let x: Vec<f64> = (0..30).map(|i| i as f64 / 29.0).collect();
    let c = cloud_1d(&x, 1.02);
    let loose = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D2(0, 0))
        .build()
        .unwrap();
    let k: Vec<f64> = loose.reports().iter().map(|r| r.condition).collect();
    let limit = 1e3;
    assert!(k[0] > limit && k[29] > limit, "ends: {} {}", k[0], k[29]);
    assert!(
        k[2..28].iter().all(|&v| v < limit),
        "interior conditions {:?}",
        &k[2..28]
    );
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D2(0, 0))
        .condition_limit(limit)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::IllConditioned {
                particle: 0,
                order: 2,
                ..
            }
        ),
        "{e:?}"
    );
    // The second derivative cannot fall back: an error naming the end particle.
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D(0))
        .request(Derivative::D2(0, 0))
        .condition_limit(limit)
        .on_ill_conditioned(IllConditioned::FallBack)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::FallBackImpossible {
                particle: 0,
                needed: 2,
                ..
            }
        ),
        "{e:?}"
    );
    // The first derivative can: order 1 (CSPM) at the ends, and only there.
    let ops = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::D(0))
        .condition_limit(limit)
        .on_ill_conditioned(IllConditioned::FallBack)
        .build()
        .unwrap();
    for (i, r) in ops.reports().iter().enumerate() {
        if k[i] > limit {
            assert_eq!(r.order, 1, "particle {i}: {r:?}");
            assert!(r.condition <= limit);
        } else {
            assert_eq!(r.order, 2, "particle {i}");
        }
    }
    assert!(ops
        .weights(Derivative::D(0))
        .unwrap()
        .iter()
        .all(|w| w.is_finite()));
}

/// An empty cloud builds empty operators.
#[test]
fn empty_cloud() {
    let c = Cloud::<3>::new(vec![], vec![], vec![]).unwrap();
    let ops = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    assert!(ops.is_empty());
    assert_eq!(ops.pattern().nnz(), 0);
}
