//! Jacobian paths: an analytic Jacobian on a sparsity pattern (values in CSR order) against the
//! coloured finite differences, fixed-point iteration without any Jacobian, and re-evaluation
//! on request.

use msph::ode::test_problems::Brusselator1D;
use msph::ode::{
    Advance, Bdf, BdfOptions, LinearSolverKind, NewtonKind, OdeSystem, RhsError, Tolerance,
};
use msph::sparse::SparsityPattern;

/// The Brusselator with its analytic Jacobian filled on the pattern, in CSR order.
struct AnalyticBrusselator(Brusselator1D, SparsityPattern);

impl OdeSystem for AnalyticBrusselator {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        self.0.rhs(t, y, f)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.1.clone())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        let n = self.0.n;
        let c = self.0.alpha * ((n + 1) * (n + 1)) as f64;
        let p = &self.1;
        for i in 0..n {
            let (u, v) = (y[2 * i], y[2 * i + 1]);
            // Row of u_i: d/du_{i-1} = c, d/du_i = 2uv - (B+1) - 2c, d/dv_i = u^2, d/du_{i+1} = c.
            let ru = 2 * i;
            let rv = 2 * i + 1;
            values[p.find(ru, ru).unwrap()] = 2.0 * u * v - (self.0.b + 1.0) - 2.0 * c;
            values[p.find(ru, rv).unwrap()] = u * u;
            values[p.find(rv, ru).unwrap()] = self.0.b - 2.0 * u * v;
            values[p.find(rv, rv).unwrap()] = -u * u - 2.0 * c;
            if i > 0 {
                values[p.find(ru, ru - 2).unwrap()] = c;
                values[p.find(rv, rv - 2).unwrap()] = c;
            }
            if i + 1 < n {
                values[p.find(ru, ru + 2).unwrap()] = c;
                values[p.find(rv, rv + 2).unwrap()] = c;
            }
        }
        Ok(true)
    }
}

fn run<S: OdeSystem>(sys: S, y0: &[f64], kind: LinearSolverKind) -> (Vec<f64>, msph::ode::Stats) {
    let opts = BdfOptions::default()
        .rtol(1e-8)
        .atol(Tolerance::Scalar(1e-8))
        .linear_solver(kind);
    let mut bdf = Bdf::new(sys, 0.0, y0, opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(10.0).unwrap() else {
        panic!("no events")
    };
    (y, bdf.stats().clone())
}

/// Both Jacobians drive the same method to the same solution: they differ by the
/// finite-difference error (~sqrt(uround) relative), which changes Newton iterates slightly, so
/// the solutions agree to a few times the tolerance (1e-8), checked at 1e-6.
#[test]
fn analytic_csr_jacobian_matches_finite_differences() {
    let b = Brusselator1D::new(60);
    let y0 = b.initial_state();
    let p = b.jacobian_pattern().unwrap();
    for kind in [LinearSolverKind::Banded, LinearSolverKind::SparseLu] {
        let (ya, sa) = run(AnalyticBrusselator(b, p.clone()), &y0, kind);
        let (yf, sf) = run(b, &y0, kind);
        assert_eq!(sa.rhs_calls_jacobian, 0);
        assert!(sf.rhs_calls_jacobian > 0);
        let d = ya
            .iter()
            .zip(&yf)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "{kind:?}: analytic and FD runs differ by {d:e}");
    }
}

/// Non-stiff decay and rotation by fixed-point iteration: no Jacobian, no factorisation, and
/// the error of a tolerance-controlled run (rtol 1e-8, global error within 100 rtol).
#[test]
fn fixed_point_iteration_for_nonstiff() {
    struct Rot;
    impl OdeSystem for Rot {
        fn len(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
            f[0] = -0.1 * y[0] - y[1];
            f[1] = y[0] - 0.1 * y[1];
            Ok(())
        }
    }
    let opts = BdfOptions::default()
        .rtol(1e-8)
        .atol(Tolerance::Scalar(1e-10))
        .newton(NewtonKind::FixedPoint);
    let mut bdf = Bdf::new(Rot, 0.0, &[1.0, 0.0], opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(5.0).unwrap() else {
        panic!()
    };
    let e = (-0.5f64).exp();
    let exact = [e * 5f64.cos(), e * 5f64.sin()];
    let err = (y[0] - exact[0]).abs().max((y[1] - exact[1]).abs());
    assert!(err < 1e-6, "error {err:e}");
    let s = bdf.stats();
    assert_eq!((s.jac_evals, s.factorizations), (0, 0));
    assert!(bdf.linear_solver().is_none());
}

/// `invalidate_jacobian` forces a fresh Jacobian at the next step.
#[test]
fn invalidate_jacobian_reevaluates() {
    let b = Brusselator1D::new(20);
    let y0 = b.initial_state();
    let opts = BdfOptions::default()
        .rtol(1e-6)
        .atol(Tolerance::Scalar(1e-6));
    let mut bdf = Bdf::new(b, 0.0, &y0, opts).unwrap();
    bdf.advance_to(1.0).unwrap();
    let before = bdf.stats().jac_evals;
    bdf.invalidate_jacobian();
    bdf.step().unwrap();
    assert_eq!(bdf.stats().jac_evals, before + 1);
}

/// A right-hand side defined only for `y <= 1` (e.g. a saturation): `y' = -(y - 1)^2` with
/// `y(0) = 1` stays on the bound, every forward difference at `y = 1` steps outside and is
/// refused, the finite differences take the other side, and the integration proceeds (without
/// the fallback it fails with `RhsRefused`).
#[test]
fn finite_differences_respect_a_domain_bound() {
    struct Bounded;
    impl OdeSystem for Bounded {
        fn len(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
            if y[0] > 1.0 {
                return Err(RhsError::new("above saturation").at_component(0));
            }
            f[0] = -(y[0] - 1.0).powi(2);
            Ok(())
        }
    }
    let opts = BdfOptions::default()
        .rtol(1e-6)
        .atol(Tolerance::Scalar(1e-8));
    let mut bdf = Bdf::new(Bounded, 0.0, &[1.0], opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(1.0).unwrap() else {
        panic!()
    };
    assert_eq!(y[0], 1.0);
    assert!(bdf.stats().jac_evals > 0);
}
