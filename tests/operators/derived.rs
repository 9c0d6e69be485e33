//! The derived operators of [`msph::derived`]: the negative adjoint's summation-by-parts
//! identity and consistency term, and the hyperviscosity's sign, scale selectivity and order.

use msph::cloud::{smoothing_lengths_1d, volumes_1d, Cloud};
use msph::derived::{
    affine_offset, dissipation_rate, hyperviscosity, negative_adjoint, product, transpose,
    Consistency,
};
use msph::kernel::GaussianPolynomial;
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, OperatorBuilder};
use msph::sparse::CsrMatrix;
use msph::validation::{fitted_order, unit_box, CloudKind};

/// A graded 1D layout on [0, 1]: spacing growing geometrically by 4 % from `d0`, then uniform.
fn graded(d0: f64) -> Vec<f64> {
    let mut y = vec![0.0];
    let mut d = d0;
    while *y.last().unwrap() < 1.0 - 1.5 * d {
        y.push(y.last().unwrap() + d);
        d = (d * 1.04).min(0.02);
    }
    y.push(1.0);
    y
}

/// `(D_s even at both planes, D2 even, D2 odd, volumes, h)` on the layout `y`: the volumes
/// are the cells of `[0, 1]` (half cells at the planes), the kernel sums use the full mirrored
/// cells at the planes.
fn ops_1d(y: &[f64]) -> (CsrMatrix, CsrMatrix, CsrMatrix, Vec<f64>, Vec<f64>) {
    let h = smoothing_lengths_1d(y, 1.5).unwrap();
    let m = volumes_1d(y, 0.0, 1.0).unwrap();
    // The points on the planes have no ghost: their full (mirrored) cells in the kernel sums.
    let mut full = m.clone();
    let last = full.len() - 1;
    full[0] *= 2.0;
    full[last] *= 2.0;
    let cloud = Cloud::new(y.iter().map(|&v| [v]).collect(), full, h.clone()).unwrap();
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(0, 1.0))
        .request(Derivative::D(0))
        .request(Derivative::D2(0, 0))
        .build()
        .unwrap();
    let even = [Parity::Even, Parity::Even];
    let odd = [Parity::Odd, Parity::Odd];
    (
        ops.operator(Derivative::D(0), &even).unwrap().matrix,
        ops.operator(Derivative::D2(0, 0), &even).unwrap().matrix,
        ops.operator(Derivative::D2(0, 0), &odd).unwrap().matrix,
        m,
        h,
    )
}

/// `m_i (D_u)_ij = -m_j (D_s)_ji` for every evolving `j` (to round-off: one product and one
/// division, 1e-14 relative), and no column for held points. With the consistency term the
/// clear rows differentiate a constant to round-off, and the offset makes `v = y` exact.
#[test]
fn negative_adjoint_is_summation_by_parts() {
    let y = graded(1e-3);
    let n = y.len();
    let (ds, _, _, m, _) = ops_1d(&y);
    let held: Vec<bool> = (0..n).map(|i| i == 0 || i == n - 1).collect();
    let du = negative_adjoint(&ds, &m, &held, Consistency::None).unwrap();
    let scale = ds.values().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..n {
        for j in 0..n {
            let expect = if held[j] { 0.0 } else { -m[j] * ds.get(j, i) };
            assert!(
                (m[i] * du.get(i, j) - expect).abs() <= 1e-14 * scale * m[i].max(m[j]),
                "({i}, {j})"
            );
        }
    }
    let dc = negative_adjoint(&ds, &m, &held, Consistency::ZeroRowSum).unwrap();
    let ones = dc.mul_vec(&vec![1.0; n]);
    let offset = affine_offset(&dc, &y, &vec![1.0; n]).unwrap();
    let dy = dc.mul_vec(&y);
    for i in 0..n {
        let clear = !ds.pattern().row(i).iter().any(|&j| held[j]);
        if clear {
            assert!(ones[i].abs() <= 1e-12 * scale, "row {i}: {}", ones[i]);
        }
        assert!((dy[i] + offset[i] - 1.0).abs() <= 1e-12 * scale);
    }
    // Wrong lengths are typed errors.
    assert!(negative_adjoint(&ds, &m[1..], &held, Consistency::None).is_err());
    assert!(affine_offset(&dc, &y[1..], &vec![1.0; n]).is_err());
}

/// `product` and `transpose` against dense arithmetic (exact: sums of the same products).
#[test]
fn sparse_product_and_transpose() {
    let (ds, lap, _, _, _) = ops_1d(&graded(2e-3));
    let p = product(&ds, &lap).unwrap();
    let (a, b) = (ds.to_dense(), lap.to_dense());
    let n = a.len();
    for i in 0..n {
        for j in 0..n {
            let e: f64 = (0..n).map(|k| a[i][k] * b[k][j]).sum();
            assert!(
                (p.get(i, j) - e).abs() <= 1e-9 * e.abs().max(1.0),
                "({i}, {j})"
            );
            assert_eq!(transpose(&ds).get(j, i), ds.get(i, j));
        }
    }
}

/// `<f, Q f>_M <= 0` for random fields on a graded 1D layout and a jittered 2D cloud with
/// walls (bound: round-off of the sums, 1e-12 of the largest term), for orders 4 and 8.
#[test]
fn hyperviscosity_only_removes_energy() {
    let mut state = 12345u64;
    let mut rand = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let y = graded(1e-3);
    let (_, lap_e, lap_o, m, h) = ops_1d(&y);
    let bc = unit_box::<2>(
        12,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 3,
        },
    )
    .unwrap();
    let cloud = bc.cloud(1.3).unwrap();
    let ops2 = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(1, 1.0))
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    let lap2 = ops2
        .operator(Derivative::Laplacian, &[Parity::Even, Parity::Odd])
        .unwrap()
        .matrix;
    let cases = [
        (lap_e, m.clone(), h.clone()),
        (lap_o, m, h),
        (lap2, bc.volumes.clone(), cloud.smoothing_lengths().to_vec()),
    ];
    for (lap, mass, h) in &cases {
        for order in [4, 8] {
            let q = hyperviscosity(lap, mass, h, order, 1.0).unwrap();
            for _ in 0..20 {
                let f: Vec<f64> = (0..mass.len()).map(|_| rand()).collect();
                let r = dissipation_rate(&q, mass, &f).unwrap();
                let qf = q.mul_vec(&f);
                let big: f64 = qf
                    .iter()
                    .zip(&f)
                    .zip(mass)
                    .map(|((a, b), m)| (a * b * m).abs())
                    .sum();
                assert!(r <= 1e-12 * big, "order {order}: rate {r:e} of {big:e}");
            }
        }
    }
    let (_, lap, _, m, h) = ops_1d(&graded(1e-3));
    assert!(hyperviscosity(&lap, &m, &h, 6, 1.0).is_err());
    assert!(hyperviscosity(&lap, &m, &h, 4, -1.0).is_err());
}

/// Scale selectivity on uniform 1D layouts of `n = 41, 81, 161` points: on the smooth
/// `cos(pi x)` (even at both planes) `max |Q f|` over every point, the planes included, falls
/// at the order 3 of `eps h^3 Delta^2` (fitted order within 0.3 of 3: the next term of the
/// expansion is `O(h^5)`; measured 0.00512, 0.000642, 0.0000802 against `h^3 pi^4` = 0.00514,
/// 0.000642, 0.0000803). That holds because the points on the planes carry their full mirrored
/// cell in the kernel sums ([`ops_1d`]); with their half cells there the rows next to the planes
/// err at `O(h)` (measured 0.103, 0.054, 0.028: order 0.95); on the odd-even
/// mode the rate per unit energy grows as `1 / h` (ratio between successive layouts within
/// 10 % of 2), and exceeds the smooth field's by more than 1e4 at `n = 41` (measured 86.5 against 5.1e-3:
/// the Gaussian MSPH Laplacian at `h = 1.5 Delta` gives the odd-even mode about `-0.8 / Delta^2`,
/// a fifth of the three-point stencil's `-4 / Delta^2`).
#[test]
fn hyperviscosity_is_scale_selective() {
    let (mut spacing, mut err, mut oe) = (Vec::new(), Vec::new(), Vec::new());
    for n in [41, 81, 161] {
        let x: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let (_, lap, _, m, h) = ops_1d(&x);
        let q = hyperviscosity(&lap, &m, &h, 4, 1.0).unwrap();
        let f: Vec<f64> = x.iter().map(|v| (std::f64::consts::PI * v).cos()).collect();
        let g: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let qf = q.mul_vec(&f);
        spacing.push(1.0 / (n - 1) as f64);
        err.push(qf.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        let energy = |u: &[f64]| u.iter().zip(&m).map(|(a, b)| a * a * b).sum::<f64>();
        let rate_oe = -dissipation_rate(&q, &m, &g).unwrap() / energy(&g);
        let rate_s = -dissipation_rate(&q, &m, &f).unwrap() / energy(&f);
        if n == 41 {
            assert!(rate_oe > 1e4 * rate_s, "{rate_oe:e} vs {rate_s:e}");
        }
        oe.push(rate_oe);
    }
    let order = fitted_order(&spacing, &err);
    assert!((order - 3.0).abs() < 0.3, "order {order}, {err:?}");
    for w in oe.windows(2) {
        assert!((w[1] / w[0] / 2.0 - 1.0).abs() < 0.1, "{oe:?}");
    }
}
