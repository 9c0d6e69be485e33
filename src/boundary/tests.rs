//! The unit tests of the boundary pieces.

use super::*;
use crate::kernel::GaussianPolynomial;
use crate::krylov::{bicgstab, gmres, Ilu0, KrylovOptions};
use crate::operators::{Derivative, OperatorBuilder};
use crate::solve::SparseLu;
use crate::sparse::CsrMatrix;
use crate::validation::{CloudKind, Scatter, TestFunction};
use crate::MsphError;

const JITTERED: CloudKind = CloudKind::Jittered {
    amplitude: 0.4,
    seed: 12345,
};

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

#[test]
fn unit_box_has_the_lattice_boundary_and_flags() {
    // 1521 = 39^2 interior points: the boundary of the 41 x 41 lattice, 160 points.
    for scatter in [
        Scatter::Random { seed: 1 },
        Scatter::Halton,
        Scatter::Clustered { seed: 2 },
    ] {
        let bc = BoundaryCloud::<2>::unit_box(scatter, 1521).unwrap();
        assert_eq!(bc.len(), 1521 + 160);
        assert_eq!(bc.flags.boundary().len(), 160);
        assert!((bc.spacing - 1.0 / 40.0).abs() < 1e-15);
        for (i, p) in bc.positions().iter().enumerate() {
            let d = p.iter().map(|&x| x.min(1.0 - x)).fold(1.0, f64::min);
            if i < 1521 {
                assert!(!bc.flags.is_boundary(i));
                assert!(d >= FACE_MARGIN * bc.spacing, "{i}: {p:?}");
            } else {
                assert!(bc.flags.is_boundary(i) && d == 0.0);
                let n = bc.flags.normal(i).unwrap();
                assert!((n[0].hypot(n[1]) - 1.0).abs() < 1e-15);
                // Outward: the point moved along n leaves the box.
                assert!(p
                    .iter()
                    .zip(&n)
                    .any(|(x, nx)| !(0.0..=1.0).contains(&(x + 1e-3 * nx))));
            }
        }
    }
    // 3D: m = ceil(1000^(1/3)) + 1 = 11 intervals, 12^3 - 10^3 boundary points.
    let bc = BoundaryCloud::<3>::unit_box(Scatter::Random { seed: 1 }, 1000).unwrap();
    assert_eq!(bc.flags.boundary().len(), 12 * 12 * 12 - 1000);
    assert_eq!(bc.cloud.volumes().len(), bc.len());
    assert!(matches!(
        BoundaryCloud::<1>::unit_box(Scatter::Halton, 10),
        Err(MsphError::BadParameter { .. })
    ));
}

#[test]
fn flags_check_their_normals() {
    let f = BoundaryFlags::<2>::new(vec![Flag::Interior, Flag::Boundary { normal: [3.0, 4.0] }])
        .unwrap();
    assert_eq!(f.normal(1), Some([0.6, 0.8]));
    let e = BoundaryFlags::<2>::new(vec![Flag::Interior, Flag::Boundary { normal: [0.0; 2] }])
        .unwrap_err();
    assert!(
        matches!(e, MsphError::BadBoundary { particle: 1, .. }),
        "{e}"
    );
    // The corner of a box: the diagonal.
    let f = BoundaryFlags::for_box(&[[0.0, 1.0], [0.5, 0.5]], 0.0, 1.0, 0.0).unwrap();
    let h = 0.5f64.sqrt();
    let n = f.normal(0).unwrap();
    assert!(
        (n[0] + h).abs() < 1e-15 && (n[1] - h).abs() < 1e-15,
        "{n:?}"
    );
    assert_eq!(f.flags()[1], Flag::Interior);
}

/// The split reproduces the operator: `(L u)_I = L_II u_I + L_IB g_B` to round-off, and
/// scatter and gather invert each other.
#[test]
fn dirichlet_split_reproduces_the_operator() {
    let bc = BoundaryCloud::<2>::lattice(12, JITTERED, 1.5).unwrap();
    let lap = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap()
        .matrix(Derivative::Laplacian)
        .unwrap();
    let u: Vec<f64> = bc
        .positions()
        .iter()
        .map(|p| TestFunction.value(p))
        .collect();
    let d = Dirichlet::on_boundary(&lap, &bc.flags)
        .unwrap()
        .scaled(-2.0);
    let ui = d.gather(&u).unwrap();
    assert_eq!(ui.len(), 100);
    let lhs: Vec<f64> = d
        .matrix()
        .mul_vec(&ui)
        .iter()
        .zip(d.coupling(&u).unwrap())
        .map(|(a, c)| a + c)
        .collect();
    let full = lap.mul_vec(&u);
    let want: Vec<f64> = d.unknowns().iter().map(|&i| -2.0 * full[i]).collect();
    assert!(max_abs_diff(&lhs, &want) < 1e-10 * want.iter().fold(1.0, |m, v| v.abs().max(m)));
    // rhs(f, g) = f_I - s L_IB g, and scatter puts u_I back.
    let f = vec![1.0; bc.len()];
    let r = d.rhs(&f, &u).unwrap();
    let b = d.boundary_rhs(&u).unwrap();
    assert!(r
        .iter()
        .zip(&b)
        .all(|(ri, bi)| (ri - 1.0 - bi).abs() < 1e-12));
    assert_eq!(d.scatter(&ui, &u).unwrap(), u);
    assert!(matches!(
        d.scatter(&ui[1..], &u),
        Err(MsphError::LengthMismatch { .. })
    ));
}

/// Poisson on a jittered lattice (21^2 particles), Dirichlet edges: the direct solve and
/// GMRES / BiCGSTAB with ILU(0) agree to the solver tolerance (rtol 1e-10 times the
/// condition, ~1e3: 1e-6), and the error is at the truncation level (the solution error of
/// the order-2 Laplacian is O(h^2), h = 0.05: measured 3.7e-3, accepted 1e-2).
#[test]
fn poisson_on_a_jittered_lattice_by_lu_and_krylov() {
    let bc = BoundaryCloud::<2>::lattice(21, JITTERED, 1.5).unwrap();
    let lap = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap()
        .matrix(Derivative::Laplacian)
        .unwrap();
    let x = bc.positions();
    let u: Vec<f64> = x.iter().map(|p| TestFunction.value(p)).collect();
    let f: Vec<f64> = x.iter().map(|p| -TestFunction.laplacian(p)).collect();
    let d = Dirichlet::on_boundary(&lap, &bc.flags)
        .unwrap()
        .scaled(-1.0);
    let rhs = d.rhs(&f, &u).unwrap();
    let a = d.matrix();
    let lu = SparseLu::factor(a).unwrap();
    let u_lu = d.scatter(&lu.solve(&rhs).unwrap(), &u).unwrap();
    let err = max_abs_diff(&u_lu, &u);
    assert!(err < 1e-2, "{err}");
    let ilu = Ilu0::new(a).unwrap();
    for method in ["gmres", "bicgstab"] {
        let mut xk = vec![0.0; rhs.len()];
        let opts = KrylovOptions::default();
        let s = match method {
            "gmres" => gmres(a, &rhs, &mut xk, &ilu, &opts),
            _ => bicgstab(a, &rhs, &mut xk, &ilu, &opts),
        }
        .unwrap();
        // Measured 13 (GMRES) and 8 (BiCGSTAB) iterations.
        assert!(s.iterations < 100, "{method}: {s:?}");
        let diff = max_abs_diff(&d.scatter(&xk, &u).unwrap(), &u_lu);
        assert!(diff < 1e-6, "{method}: {diff}");
    }
}

/// The normal derivative of a quadratic is exact (order-2 gradient stencils reproduce
/// quadratics) at every boundary particle, corners included (their normal is the diagonal).
#[test]
fn normal_derivative_is_exact_on_quadratics() {
    let bc = BoundaryCloud::<2>::unit_box(Scatter::Halton, 400).unwrap();
    let ops = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .requests([Derivative::D(0), Derivative::D(1)])
        .build()
        .unwrap();
    let g: Vec<CsrMatrix> = (0..2)
        .map(|a| ops.matrix(Derivative::D(a)).unwrap())
        .collect();
    let q = |p: &[f64; 2]| 1.0 + 2.0 * p[0] - p[1] + 0.5 * p[0] * p[1] + p[1] * p[1];
    let grad = |p: &[f64; 2]| [2.0 + 0.5 * p[1], -1.0 + 0.5 * p[0] + 2.0 * p[1]];
    let u: Vec<f64> = bc.positions().iter().map(q).collect();
    let mask = bc.flags.boundary_mask();
    let dn = normal_derivative(&g, &bc.flags, &mask).unwrap().mul_vec(&u);
    for i in 0..bc.len() {
        let want = match bc.flags.normal(i) {
            Some(n) => {
                let gr = grad(&bc.positions()[i]);
                n[0] * gr[0] + n[1] * gr[1]
            }
            None => 0.0,
        };
        assert!((dn[i] - want).abs() < 1e-8, "{i}: {} vs {want}", dn[i]);
    }
    let mut bad = mask.clone();
    bad[0] = true;
    assert!(matches!(
        normal_derivative(&g, &bc.flags, &bad),
        Err(MsphError::BadBoundary { particle: 0, .. })
    ));
}

/// A mixed problem on a jittered lattice: `-Lap u = f`, `u = g` on the face `x = 0`, `du/dn`
/// given on the other three faces. Solved by LU and by GMRES + ILU(0); the error stays at the
/// truncation level of the Laplacian and the one-sided gradient rows (measured 6.7e-3 at
/// h = 0.05; accepted 2e-2).
#[test]
fn mixed_neumann_problem_converges() {
    let bc = BoundaryCloud::<2>::lattice(21, JITTERED, 1.5).unwrap();
    let ops = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .requests([Derivative::Laplacian, Derivative::D(0), Derivative::D(1)])
        .build()
        .unwrap();
    let lap = ops.matrix(Derivative::Laplacian).unwrap();
    let g: Vec<CsrMatrix> = (0..2)
        .map(|a| ops.matrix(Derivative::D(a)).unwrap())
        .collect();
    let x = bc.positions();
    let f = TestFunction;
    let u: Vec<f64> = x.iter().map(|p| f.value(p)).collect();
    let held: Vec<bool> = x.iter().map(|p| p[0] == 0.0).collect();
    let neumann: Vec<bool> = (0..bc.len())
        .map(|i| bc.flags.is_boundary(i) && !held[i])
        .collect();
    let m = neumann_rows(&lap, &g, &bc.flags, &neumann, -1.0).unwrap();
    // The right-hand side: -Lap u inside, du/dn on the Neumann faces.
    let r: Vec<f64> = (0..bc.len())
        .map(|i| match (neumann[i], bc.flags.normal(i)) {
            (true, Some(n)) => (0..2).map(|a| n[a] * f.derivative(&x[i], a)).sum(),
            _ => -f.laplacian(&x[i]),
        })
        .collect();
    let d = Dirichlet::new(&m, &held).unwrap();
    let rhs = d.rhs(&r, &u).unwrap();
    let a = d.matrix();
    let u_lu = d
        .scatter(&SparseLu::factor(a).unwrap().solve(&rhs).unwrap(), &u)
        .unwrap();
    let err = max_abs_diff(&u_lu, &u);
    assert!(err < 2e-2, "{err}");
    let mut xk = vec![0.0; rhs.len()];
    let s = gmres(
        a,
        &rhs,
        &mut xk,
        &Ilu0::new(a).unwrap(),
        &KrylovOptions::default(),
    )
    .unwrap();
    // Measured 36 iterations.
    assert!(s.iterations < 200, "{s:?}");
    assert!(max_abs_diff(&d.scatter(&xk, &u).unwrap(), &u_lu) < 1e-6);
}

/// `u' = A u` with its constant Jacobian.
struct Linear(CsrMatrix);

impl crate::ode::OdeSystem for Linear {
    fn len(&self) -> usize {
        self.0.nrows()
    }
    fn rhs(&mut self, _t: f64, u: &[f64], du: &mut [f64]) -> Result<(), crate::ode::RhsError> {
        self.0.mul_vec_into(u, du);
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<crate::sparse::SparsityPattern> {
        Some(self.0.pattern().clone())
    }
    fn jacobian(
        &mut self,
        _t: f64,
        _u: &[f64],
        v: &mut [f64],
    ) -> Result<bool, crate::ode::RhsError> {
        v.copy_from_slice(self.0.values());
        Ok(true)
    }
}

/// The heat equation `u_t = Lap u`, `u = 0` on the edges, from the first sine mode, on a
/// jittered lattice of 21^2 particles, by BDF and by Radau on the eliminated system: at
/// `t = 0.05` both are within 5 % of the peak of the exact solution in the max norm (the
/// space error at h = 0.05, O(h^2); the time tolerance 1e-7 is far below it; measured 2.0 %),
/// and agree with each other to 1e-5 of the peak (the time tolerances).
#[test]
fn heat_equation_by_bdf_and_radau() {
    use crate::ode::{Advance, Bdf, BdfOptions, Radau, RadauOptions, Tolerance};
    use std::f64::consts::PI;
    let bc = BoundaryCloud::<2>::lattice(21, JITTERED, 1.5).unwrap();
    let lap = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap()
        .matrix(Derivative::Laplacian)
        .unwrap();
    let d = Dirichlet::on_boundary(&lap, &bc.flags).unwrap();
    let mode = |p: &[f64; 2]| (PI * p[0]).sin() * (PI * p[1]).sin();
    let u0: Vec<f64> = bc.positions().iter().map(mode).collect();
    let y0 = d.gather(&u0).unwrap();
    let t = 0.05;
    let decay = (-2.0 * PI * PI * t).exp();
    let zero = vec![0.0; bc.len()];
    let opts = BdfOptions::default()
        .rtol(1e-7)
        .atol(Tolerance::Scalar(1e-10));
    let mut bdf = Bdf::new(Linear(d.matrix().clone()), 0.0, &y0, opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(t).unwrap() else {
        panic!("no events")
    };
    let u_bdf = d.scatter(&y, &zero).unwrap();
    let opts = RadauOptions::with_tolerances(1e-7, Tolerance::Scalar(1e-10));
    let mut radau = Radau::new(Linear(d.matrix().clone()), 0.0, &y0, opts).unwrap();
    let u_radau = loop {
        if let Advance::Reached { y, .. } = radau.advance_to(t).unwrap() {
            break d.scatter(&y, &zero).unwrap();
        }
    };
    let exact: Vec<f64> = u0.iter().map(|m| decay * m).collect();
    let (eb, er) = (max_abs_diff(&u_bdf, &exact), max_abs_diff(&u_radau, &exact));
    assert!(eb < 0.05 * decay && er < 0.05 * decay, "{eb} {er}");
    assert!(max_abs_diff(&u_bdf, &u_radau) < 1e-5 * decay);
}
