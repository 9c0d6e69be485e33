//! Taylor orders above 2: reproduction of the polynomials of degree `p` at order `p` on random
//! and clustered clouds in 2D and 3D (p = 2, 3, 4), both moment systems; the measured
//! convergence order of the Laplacian at p = 3 in 2D; general partial derivatives; and the
//! typed errors of orders a kernel or the basis cannot serve.
//!
//! Tolerance of the reproduction. The weights solve the row-equilibrated moment system, whose
//! 1-norm condition estimate `kappa_i` each stencil reports, so the forward error of an output
//! is bounded by a modest multiple of `kappa_i eps sum_j |w_ij f_j|` (the round-off of the
//! solve, times the size of the terms summed): the test allows `64 kappa_i eps sum_j |w_ij f_j|`
//! (64 covers the growth factor of the small LU and the sums of up to a few hundred terms).

use msph::operators::{MomentSystem, Stability};
use msph::prelude::*;
use msph::validation::Scatter;

/// A polynomial of total degree `p` in `D` variables with fixed pseudo-random coefficients:
/// `sum_alpha c_alpha (x - 0.4)^alpha`, its value and the exact result of `d`.
struct Poly<const D: usize> {
    terms: Vec<([u8; 3], f64)>,
}

impl<const D: usize> Poly<D> {
    fn new(p: usize, seed: u64) -> Self {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let terms = msph::moments::multi_indices(D, p)
            .into_iter()
            .map(|m| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (m, (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            })
            .collect();
        Self { terms }
    }
    /// `d^beta` of the polynomial at `x`.
    fn partial(&self, beta: [u8; 3], x: &[f64; D]) -> f64 {
        let mut sum = 0.0;
        for (m, c) in &self.terms {
            let mut v = *c;
            for a in 0..D {
                let (k, b) = (m[a] as i32, beta[a] as i32);
                if b > k {
                    v = 0.0;
                    break;
                }
                let falling: f64 = (0..b).map(|j| (k - j) as f64).product();
                v *= falling * (x[a] - 0.4).powi(k - b);
            }
            sum += v;
        }
        sum
    }
    fn exact(&self, d: Derivative, x: &[f64; D]) -> f64 {
        match d.multi_index() {
            Some(m) => self.partial(m, x),
            None => (0..D)
                .map(|a| {
                    let mut m = [0u8; 3];
                    m[a] = 2;
                    self.partial(m, x)
                })
                .sum(),
        }
    }
}

fn cloud<const D: usize>(scatter: Scatter, n: usize) -> Cloud<D> {
    let p = scatter.points::<D>(n);
    let v = if matches!(scatter, Scatter::Clustered { .. }) {
        volumes_knn(&p, msph::cloud::VOLUME_NEIGHBOURS[D - 1]).unwrap()
    } else {
        vec![1.0 / n as f64; n]
    };
    let h = smoothing_lengths_knn(&p, if D == 2 { 1.3 } else { 1.0 }).unwrap();
    Cloud::new(p, v, h).unwrap()
}

/// Builds the outputs `ds` at order `p` and checks them on a degree-`p` polynomial.
fn reproduces<const D: usize>(cloud: &Cloud<D>, p: usize, system: MomentSystem, ds: &[Derivative]) {
    let ops = OperatorBuilder::new(cloud, &GaussianPolynomial)
        .order(p)
        .moment_system(system)
        .stability(Stability::Report)
        .requests(ds.iter().copied())
        .build()
        .unwrap_or_else(|e| panic!("{D}D order {p} {system:?}: {e}"));
    let poly = Poly::<D>::new(p, 7 + p as u64);
    let f: Vec<f64> = cloud
        .positions()
        .iter()
        .map(|x| poly.partial([0; 3], x))
        .collect();
    for &d in ds {
        let m = ops.matrix(d).unwrap();
        let got = m.mul_vec(&f);
        for (i, x) in cloud.positions().iter().enumerate() {
            let (cols, w) = m.row(i);
            let size: f64 = cols.iter().zip(w).map(|(&j, wj)| (wj * f[j]).abs()).sum();
            let kappa = ops.reports()[i].condition.max(1.0);
            let tol = 64.0 * kappa * f64::EPSILON * size;
            let err = (got[i] - poly.exact(d, x)).abs();
            assert!(
                err <= tol,
                "{D}D order {p} {system:?} {d}: particle {i} error {err:.3e} > {tol:.3e} (kappa {kappa:.2e})"
            );
        }
    }
}

fn outputs<const D: usize>(p: usize) -> Vec<Derivative> {
    let mut ds = vec![Derivative::D(0), Derivative::Laplacian];
    // The highest degree there is: d^p / dx^(p-1) dy.
    let mut m = [0u8; 3];
    m[0] = (p - 1) as u8;
    m[1] = 1;
    ds.push(Derivative::Partial(m));
    ds
}

#[test]
fn reproduces_degree_p_in_2d() {
    for scatter in [Scatter::Random { seed: 3 }, Scatter::Clustered { seed: 5 }] {
        let c = cloud::<2>(scatter, 800);
        for p in 2..=4 {
            for system in [MomentSystem::LeastSquares, MomentSystem::Kernel] {
                reproduces(&c, p, system, &outputs::<2>(p));
            }
        }
    }
}

#[test]
fn reproduces_degree_p_in_3d() {
    for scatter in [Scatter::Random { seed: 3 }, Scatter::Clustered { seed: 5 }] {
        let c = cloud::<3>(scatter, 1500);
        for p in 2..=4 {
            for system in [MomentSystem::LeastSquares, MomentSystem::Kernel] {
                reproduces(&c, p, system, &outputs::<3>(p));
            }
        }
    }
}

#[test]
fn partials_of_low_degree_are_the_named_outputs() {
    let c = cloud::<2>(Scatter::Random { seed: 9 }, 400);
    let ops = OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(3)
        .request(Derivative::Partial([1, 1, 0]))
        .request(Derivative::Partial([1, 0, 0]))
        .build()
        .unwrap();
    // One output each, stored under the named form.
    let names: Vec<Derivative> = ops.derivatives().collect();
    assert_eq!(names, [Derivative::D2(0, 1), Derivative::D(0)]);
    assert_eq!(
        ops.weights(Derivative::Partial([1, 1, 0])).unwrap(),
        ops.weights(Derivative::D2(1, 0)).unwrap()
    );
}

#[test]
fn orders_the_kernel_or_the_basis_cannot_serve_are_typed_errors() {
    let c = cloud::<2>(Scatter::Random { seed: 9 }, 400);
    // The cubic spline is C^2: the paper's system stops at order 2.
    let e = OperatorBuilder::new(&c, &CubicSpline)
        .order(3)
        .moment_system(MomentSystem::Kernel)
        .request(Derivative::Laplacian)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::KernelOrder {
                kernel: "cubic",
                order: 3,
                max_order: 2
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("LeastSquares"), "{e}");
    // Its least-squares form uses the kernel's values only.
    assert!(OperatorBuilder::new(&c, &CubicSpline)
        .order(3)
        .moment_system(MomentSystem::LeastSquares)
        .request(Derivative::Laplacian)
        .build()
        .is_ok());
    // Beyond the basis limit.
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(12)
        .build()
        .unwrap_err();
    assert!(
        matches!(e, MsphError::BadParameter { name: "order", .. }),
        "{e}"
    );
    // A partial of degree above the order, or along an axis the cloud lacks.
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(3)
        .request(Derivative::Partial([2, 2, 0]))
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::OrderTooLow {
                needed: 4,
                order: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(3)
        .request(Derivative::Partial([1, 0, 2]))
        .build()
        .unwrap_err();
    assert!(matches!(e, MsphError::BadAxis { axis: 2, dim: 2 }), "{e}");
}

/// Interior (farther than 0.1 from the walls) RMS errors of the gradient's x component and the
/// Laplacian of `sin 2x cos 3y` at order 3 on a uniformly random 2D cloud of `n` points.
fn interior_errors(n: usize) -> (f64, f64) {
    let c = cloud::<2>(Scatter::Random { seed: 17 }, n);
    let ops = OperatorBuilder::new(&c, &GaussianPolynomial)
        .order(3)
        .request(Derivative::D(0))
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    let f: Vec<f64> = c
        .positions()
        .iter()
        .map(|x| (2.0 * x[0]).sin() * (3.0 * x[1]).cos())
        .collect();
    let gx = ops.matrix(Derivative::D(0)).unwrap().mul_vec(&f);
    let lap = ops.matrix(Derivative::Laplacian).unwrap().mul_vec(&f);
    let (mut eg, mut el, mut k) = (0.0, 0.0, 0);
    for (i, x) in c.positions().iter().enumerate() {
        if x.iter().any(|&v| !(0.1..=0.9).contains(&v)) {
            continue;
        }
        let g = 2.0 * (2.0 * x[0]).cos() * (3.0 * x[1]).cos();
        eg += (gx[i] - g).powi(2);
        el += (lap[i] + 13.0 * f[i]).powi(2);
        k += 1;
    }
    ((eg / k as f64).sqrt(), (el / k as f64).sqrt())
}

/// The measured orders at p = 3 on random 2D clouds of 2e3 to 3.2e4 points, in the mean
/// spacing `n^{-1/2}`: the gradient's truncation error is `O(h^p)` and the Laplacian's
/// `O(h^{p - 1})`. Accepted: at least `p - 0.2` and `p - 1.2` (the scatter of random clouds
/// moves a three-point fit by about 0.1; measured 3.0 and 2.0 from 1e4 to 1e5), and at most one
/// above the prediction.
#[test]
fn order_3_converges_at_its_predicted_orders_in_2d() {
    let sizes = [2000, 8000, 32000];
    let errs: Vec<(f64, f64)> = sizes.iter().map(|&n| interior_errors(n)).collect();
    let spacing: Vec<f64> = sizes.iter().map(|&n| (n as f64).powf(-0.5)).collect();
    let og =
        msph::validation::fitted_order(&spacing, &errs.iter().map(|e| e.0).collect::<Vec<_>>());
    let ol =
        msph::validation::fitted_order(&spacing, &errs.iter().map(|e| e.1).collect::<Vec<_>>());
    assert!(
        (2.8..=4.0).contains(&og),
        "gradient order {og:.2}, errors {errs:?}"
    );
    assert!(
        (1.8..=3.0).contains(&ol),
        "Laplacian order {ol:.2}, errors {errs:?}"
    );
}
