//! The validation problems at modest sizes: the heat plate (2D, BDF), the Poisson cube (3D,
//! sparse LU and BiCGSTAB) and the elastic bar (1D waves, BDF). The large-size runs are the
//! examples of the same names.

use crate::examples_common as common;

use common::bar::{analyse, analysis_times, simulate, BarSetup};
use common::heat::{exact, Heat};
use common::{kinds, Norms};
use msph::boundary::Dirichlet;
use msph::krylov::{bicgstab, Jacobi, KrylovOptions};
use msph::ode::{Advance, Bdf, BdfOptions, Tolerance};
use msph::prelude::{Derivative, GaussianPolynomial, OperatorBuilder, QuarticSpline};
use msph::solve::SparseLu;
use msph::validation::{fitted_order, unit_box, TestFunction};

/// Heat plate, sine initial temperature, on the three cloud kinds: the error at `t = 0.05`
/// falls at order 2 in the L2 norm. The Laplacian is O(h^2) inside and O(h) in the layer of
/// truncated supports; that layer is O(h) wide, so the solution error is O(h^2), as for finite
/// differences with a first-order boundary closure. Tolerance: 0.3 below 2 for this
/// pre-asymptotic range (11 to 41 particles per axis, measured 1.73 to 2.2); the BDF
/// tolerance (rtol 1e-8) keeps the time error 100x below the space error.
#[test]
fn heat_plate_converges_at_second_order() {
    let (kappa, t_final) = (1.0, 0.05);
    for kind in kinds() {
        let mut h = Vec::new();
        let mut e = Vec::new();
        for n in [11, 21, 41] {
            let bc = unit_box::<2>(n, kind).unwrap();
            let cloud = bc.cloud(common::h_factor(2)).unwrap();
            let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
                .request(Derivative::Laplacian)
                .build()
                .unwrap();
            let lap = ops.matrix(Derivative::Laplacian).unwrap();
            let sys = Dirichlet::new(&lap, &bc.on_boundary).unwrap().scaled(kappa);
            let y0: Vec<f64> = sys
                .unknowns()
                .iter()
                .map(|&i| exact("sine", &bc.positions[i], 0.0))
                .collect();
            let opts = BdfOptions::default()
                .rtol(1e-8)
                .atol(Tolerance::Scalar(1e-11));
            let mut bdf = Bdf::new(Heat::new(sys.matrix().clone()), 0.0, &y0, opts).unwrap();
            let Advance::Reached { y, .. } = bdf.advance_to(t_final).unwrap() else {
                panic!("no events")
            };
            let mut err = vec![0.0; bc.len()];
            for (k, &i) in sys.unknowns().iter().enumerate() {
                err[i] = y[k] - exact("sine", &bc.positions[i], kappa * t_final);
            }
            let norms = Norms::of(&err, &bc.volumes, &vec![true; err.len()]);
            h.push(bc.spacing);
            e.push(norms.l2);
        }
        let order = fitted_order(&h, &e);
        assert!(order > 1.7, "{}: L2 order {order} ({e:?})", kind.name());
        // Relative to the peak of the exact solution, exp(-2 pi^2 0.05) = 0.373: below 0.5 %
        // at 41^2 (measured 0.15 % to 0.25 %).
        assert!(e[2] < 0.005 * 0.373, "{}: {e:?}", kind.name());
    }
}

/// Poisson cube, manufactured non-separable solution, on the three cloud kinds, with the
/// quartic spline and `h = 1.3 d_6` (the example's default; see `examples/poisson_cube.rs` for
/// why the wider Gaussian-polynomial support fails on irregular 3D clouds): sparse LU and
/// Jacobi-BiCGSTAB give the same solution (to 1e-8: the Krylov tolerance 1e-11 times the
/// conditioning), and the max-norm error falls at order 2 (accepted above 1.7; measured 2.3 to
/// 2.9 on 9 to 17 particles per axis).
#[test]
fn poisson_cube_lu_and_krylov_agree_and_converge() {
    let f = TestFunction;
    for kind in kinds() {
        let mut h = Vec::new();
        let mut e = Vec::new();
        for n in [9, 13, 17] {
            let bc = unit_box::<3>(n, kind).unwrap();
            let cloud = bc.cloud(1.3).unwrap();
            let ops = OperatorBuilder::new(&cloud, &QuarticSpline)
                .request(Derivative::Laplacian)
                .build()
                .unwrap();
            let lap = ops.matrix(Derivative::Laplacian).unwrap();
            let u_exact: Vec<f64> = bc.positions.iter().map(|x| f.value(x)).collect();
            let sys = Dirichlet::new(&lap, &bc.on_boundary).unwrap().scaled(-1.0);
            let f_all: Vec<f64> = bc.positions.iter().map(|x| -f.laplacian(x)).collect();
            let rhs = sys.rhs(&f_all, &u_exact).unwrap();
            let x_lu = SparseLu::factor(sys.matrix()).unwrap().solve(&rhs).unwrap();
            let mut x_k = vec![0.0; rhs.len()];
            let opts = KrylovOptions::default().rtol(1e-11);
            let stats = bicgstab(
                sys.matrix(),
                &rhs,
                &mut x_k,
                &Jacobi::new(sys.matrix()).unwrap(),
                &opts,
            )
            .unwrap();
            // Measured 14 to 36 iterations at rtol 1e-11.
            assert!(stats.iterations < 200, "{stats:?}");
            let diff = x_lu
                .iter()
                .zip(&x_k)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-8, "{} n={n}: LU vs Krylov {diff:e}", kind.name());
            let mut err = vec![0.0; bc.len()];
            for (k, &i) in sys.unknowns().iter().enumerate() {
                err[i] = x_lu[k] - u_exact[i];
            }
            h.push(bc.spacing);
            e.push(Norms::of(&err, &bc.volumes, &vec![true; err.len()]).max);
        }
        let order = fitted_order(&h, &e);
        assert!(
            order > 1.7,
            "{}: max-norm order {order} ({e:?})",
            kind.name()
        );
    }
}

/// Elastic bar, 200 particles: the mid-jump front moves within 1 % of c (measured 0.63 % slow:
/// the Airy-shaped front of a dispersive scheme widens like t^(1/3), which biases the mid-jump
/// crossing by O((Delta/ct)^(2/3))); the one-third crossing, the centre of the Airy step, within
/// 0.1 % (measured 1e-5); the plateaus within 2 % of rho c V0 and 2 rho c V0 (d'Alembert); the
/// overshoot of the ringing near the Airy step's maximum, 27 % (accepted 20 % to 35 %).
#[test]
fn elastic_bar_front_speed_and_amplitude() {
    let setup = BarSetup::new(200);
    let run = simulate(&setup, &analysis_times(&setup)).unwrap();
    let a = analyse(&setup, &run);
    let c = setup.c();
    assert!((a.speed_mid / c - 1.0).abs() < 0.01, "{a:?}");
    assert!((a.speed_third / c - 1.0).abs() < 0.001, "{a:?}");
    assert!((a.speed_reflected / c - 1.0).abs() < 0.015, "{a:?}");
    assert!((a.amplitude - 1.0).abs() < 0.02, "{a:?}");
    assert!((a.velocity - 1.0).abs() < 0.02, "{a:?}");
    assert!((a.amplitude_reflected - 2.0).abs() < 0.04, "{a:?}");
    assert!(a.overshoot > 0.2 && a.overshoot < 0.35, "{a:?}");
}
