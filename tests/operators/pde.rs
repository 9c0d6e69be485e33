//! PDE solves on the scattered clouds with the defaults, as a user writes them from the docs:
//! `BoundaryCloud::unit_box`, the default Laplacian, `Dirichlet`, `SparseLu`, GMRES + ILU(0),
//! BDF. They hold when the default Laplacian's interior block has no eigenvalue in the right
//! half-plane on these clouds: its audit is checked first, so a failure says which property
//! is missing.

use msph::audit::{audit, AuditOptions};
use msph::boundary::{BoundaryCloud, Dirichlet};
use msph::krylov::{gmres, Ilu0, KrylovOptions};
use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};
use msph::prelude::*;
use msph::solve::SparseLu;
use msph::validation::{Scatter, TestFunction};
use std::f64::consts::PI;

const CLOUDS: [Scatter; 3] = [
    Scatter::Random { seed: 11 },
    Scatter::Halton,
    Scatter::Clustered { seed: 11 },
];

fn laplacian(bc: &BoundaryCloud<2>) -> CsrMatrix {
    OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap()
        .matrix(Derivative::Laplacian)
        .unwrap()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The interior block's spectral abscissa is negative, within 10 % of the continuous
/// Dirichlet value `-2 pi^2` (1225 interior points: the dense audit, exact to round-off).
fn check_stable(name: &str, l_ii: &CsrMatrix) {
    let r = audit(l_ii, &AuditOptions::default()).unwrap();
    let want = -2.0 * PI * PI;
    assert!(
        (r.spectral_abscissa - want).abs() < 0.1 * want.abs(),
        "{name}: spectral abscissa of L_II {:.4e}, the continuous value {want:.4e}",
        r.spectral_abscissa
    );
}

/// Poisson, `-Lap u = f` with the validation's test function, Dirichlet edges: GMRES(50) +
/// ILU(0) converges to rtol 1e-10 in at most 300 iterations and agrees with the sparse LU to
/// 1e-6 (the tolerance times the condition number, ~1e3); the error is at the truncation level
/// of the Laplacian (O(h) on these clouds, h = 1/36: below 5e-2).
#[test]
fn poisson_on_scattered_clouds() {
    for scatter in CLOUDS {
        let bc = BoundaryCloud::<2>::unit_box(scatter, 1225).unwrap();
        let lap = laplacian(&bc);
        let x = bc.positions();
        let u: Vec<f64> = x.iter().map(|p| TestFunction.value(p)).collect();
        let f: Vec<f64> = x.iter().map(|p| -TestFunction.laplacian(p)).collect();
        let d = Dirichlet::on_boundary(&lap, &bc.flags).unwrap();
        check_stable(scatter.name(), d.matrix());
        let d = d.scaled(-1.0);
        let rhs = d.rhs(&f, &u).unwrap();
        let a = d.matrix();
        let u_lu = d
            .scatter(&SparseLu::factor(a).unwrap().solve(&rhs).unwrap(), &u)
            .unwrap();
        let err = max_abs_diff(&u_lu, &u);
        assert!(err < 5e-2, "{}: LU max error {err:e}", scatter.name());
        let mut xk = vec![0.0; rhs.len()];
        let s = gmres(
            a,
            &rhs,
            &mut xk,
            &Ilu0::new(a).unwrap(),
            &KrylovOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", scatter.name()));
        assert!(s.iterations <= 300, "{}: {s:?}", scatter.name());
        let diff = max_abs_diff(&d.scatter(&xk, &u).unwrap(), &u_lu);
        assert!(diff < 1e-6, "{}: GMRES vs LU {diff:e}", scatter.name());
    }
}

/// `u' = A u`, with its constant Jacobian.
struct Linear(CsrMatrix);

impl OdeSystem for Linear {
    fn len(&self) -> usize {
        self.0.nrows()
    }
    fn rhs(&mut self, _t: f64, u: &[f64], du: &mut [f64]) -> Result<(), RhsError> {
        self.0.mul_vec_into(u, du);
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.0.pattern().clone())
    }
    fn jacobian(&mut self, _t: f64, _u: &[f64], v: &mut [f64]) -> Result<bool, RhsError> {
        v.copy_from_slice(self.0.values());
        Ok(true)
    }
}

/// The heat equation from the first sine mode, zero on the edges, to `t = 0.05` by BDF (rtol
/// 1e-6): it reaches the end, and the max error is below 5 % of the peak of the exact
/// solution (the O(h) space error at h = 1/36, the time error far below it).
#[test]
fn heat_equation_on_scattered_clouds() {
    for scatter in CLOUDS {
        let bc = BoundaryCloud::<2>::unit_box(scatter, 1225).unwrap();
        let lap = laplacian(&bc);
        let d = Dirichlet::on_boundary(&lap, &bc.flags).unwrap();
        let mode = |p: &[f64; 2]| (PI * p[0]).sin() * (PI * p[1]).sin();
        let u0: Vec<f64> = bc.positions().iter().map(mode).collect();
        let opts = BdfOptions::default()
            .rtol(1e-6)
            .atol(Tolerance::Scalar(1e-9));
        let y0 = d.gather(&u0).unwrap();
        let mut bdf = Bdf::new(Linear(d.matrix().clone()), 0.0, &y0, opts).unwrap();
        let t = 0.05;
        let Advance::Reached { y, .. } = bdf
            .advance_to(t)
            .unwrap_or_else(|e| panic!("{}: {e}", scatter.name()))
        else {
            panic!("no events")
        };
        let u = d.scatter(&y, &vec![0.0; bc.len()]).unwrap();
        let decay = (-2.0 * PI * PI * t).exp();
        let exact: Vec<f64> = u0.iter().map(|m| decay * m).collect();
        let err = max_abs_diff(&u, &exact);
        assert!(
            err < 0.05 * decay,
            "{}: max error {:.3e} of the peak",
            scatter.name(),
            err / decay
        );
    }
}
