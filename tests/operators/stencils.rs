//! Exact small stencils and polynomial reproduction on a few fixed clouds.

use msph::prelude::*;

/// Three equally spaced points: the moment system is square with three neighbours, so the
/// order-2 weights are those of the interpolating parabola, the central differences, whatever
/// the kernel. Tolerance: round-off of a 3x3 solve with condition ~10.
#[test]
fn three_points_give_central_differences() {
    for kernel in msph::kernel::KERNEL_NAMES {
        let k = kernel_by_name(kernel).unwrap();
        let dx = 0.1;
        let x = [-dx, 0.0, dx];
        let cloud = Cloud::new(
            x.iter().map(|&v| [v]).collect(),
            vec![dx; 3],
            vec![1.5 * dx; 3],
        )
        .unwrap();
        let ops = OperatorBuilder::new(&cloud, &k)
            .request(Derivative::D(0))
            .request(Derivative::D2(0, 0))
            .request(Derivative::Value)
            .build()
            .unwrap();
        let d1 = ops.matrix(Derivative::D(0)).unwrap();
        let d2 = ops.matrix(Derivative::D2(0, 0)).unwrap();
        let v = ops.matrix(Derivative::Value).unwrap();
        let expect1 = [-0.5 / dx, 0.0, 0.5 / dx];
        let expect2 = [1.0 / (dx * dx), -2.0 / (dx * dx), 1.0 / (dx * dx)];
        for j in 0..3 {
            assert!(
                (d1.get(1, j) - expect1[j]).abs() < 1e-12 / dx,
                "{kernel} d1 {j}: {}",
                d1.get(1, j)
            );
            assert!(
                (d2.get(1, j) - expect2[j]).abs() < 1e-12 / (dx * dx),
                "{kernel} d2 {j}: {}",
                d2.get(1, j)
            );
            assert!(
                (v.get(1, j) - if j == 1 { 1.0 } else { 0.0 }).abs() < 1e-13,
                "{kernel} value {j}"
            );
        }
    }
}

fn jittered<const D: usize>(n: usize, jitter: f64, seed: u64) -> (Vec<[f64; D]>, Vec<f64>) {
    let (mut p, v) = lattice::<D>(0.0, 1.0, n);
    let dx = 1.0 / (n - 1) as f64;
    let mut rng = crate::common::Rng(seed);
    for x in p.iter_mut() {
        for c in x.iter_mut() {
            *c += jitter * dx * (rng.uniform() - 0.5);
        }
    }
    (p, v)
}

fn check_quadratic<const D: usize>(n: usize, c: f64) {
    let (p, v) = jittered::<D>(n, 0.4, 7);
    let h = smoothing_lengths_knn(&p, c).unwrap();
    let cloud = Cloud::new(p.clone(), v, h).unwrap();
    let mut reqs = vec![Derivative::Value, Derivative::Laplacian];
    for a in 0..D {
        reqs.push(Derivative::D(a));
        for b in a..D {
            reqs.push(Derivative::D2(a, b));
        }
    }
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .requests(reqs.clone())
        .build()
        .unwrap();
    // f = 1 + sum_a (a+1) x_a + sum_{a<=b} (a + 2b + 1) x_a x_b
    let f: Vec<f64> = p
        .iter()
        .map(|x| {
            let mut s = 1.0;
            for a in 0..D {
                s += (a + 1) as f64 * x[a];
                for b in a..D {
                    s += (a + 2 * b + 1) as f64 * x[a] * x[b];
                }
            }
            s
        })
        .collect();
    let kmax = ops
        .reports()
        .iter()
        .map(|r| r.condition)
        .fold(0.0, f64::max);
    for d in reqs {
        let est = ops.matrix(d).unwrap().mul_vec(&f);
        for (i, x) in p.iter().enumerate() {
            let exact = match d {
                Derivative::Value => f[i],
                Derivative::D(a) => {
                    let mut s = (a + 1) as f64;
                    for b in 0..D {
                        let (lo, hi) = (a.min(b), a.max(b));
                        s += (lo + 2 * hi + 1) as f64 * x[b] * if a == b { 2.0 } else { 1.0 };
                    }
                    s
                }
                Derivative::D2(a, b) => (a + 2 * b + 1) as f64 * if a == b { 2.0 } else { 1.0 },
                Derivative::Laplacian => (0..D).map(|a| (3 * a + 1) as f64 * 2.0).sum(),
                Derivative::Partial(_) => unreachable!("not requested here"),
            };
            // Round-off: condition estimate times eps times the field scale (~10), for the
            // nondimensional weights; derivatives carry 1/h^k.
            let hk = cloud.smoothing_lengths()[i].powi(d.degree() as i32);
            let tol = 100.0 * kmax * f64::EPSILON * 10.0 / hk;
            assert!(
                (est[i] - exact).abs() < tol,
                "D={D} {d} particle {i}: {} vs {exact} (tol {tol})",
                est[i]
            );
        }
    }
}

#[test]
fn quadratics_reproduced_in_2d_and_3d() {
    check_quadratic::<1>(30, 1.5);
    check_quadratic::<2>(12, 1.5);
    check_quadratic::<3>(7, 1.6);
}
