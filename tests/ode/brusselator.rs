//! The 1D Brusselator (N = 100, 200 unknowns, banded Jacobian): the error against a tight
//! reference follows the tolerance, the linear solvers agree, and the coloured finite-difference
//! Jacobian costs a bandwidth's worth of rhs calls, not n.

use msph::ode::test_problems::Brusselator1D;
use msph::ode::{Advance, Bdf, BdfOptions, LinearSolverKind, Stats, Tolerance};

fn solve(tol: f64, kind: LinearSolverKind) -> (Vec<f64>, Stats, LinearSolverKind) {
    let sys = Brusselator1D::new(100);
    let y0 = sys.initial_state();
    let opts = BdfOptions::default()
        .rtol(tol)
        .atol(Tolerance::Scalar(tol))
        .linear_solver(kind);
    let mut bdf = Bdf::new(sys, 0.0, &y0, opts).unwrap();
    let Advance::Reached { y, .. } = bdf.advance_to(10.0).unwrap() else {
        panic!("no events")
    };
    let used = bdf.linear_solver().unwrap();
    (y, bdf.stats().clone(), used)
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Errors at rtol = atol = 1e-4 ... 1e-8 against the 1e-10 solution: the fitted slope of
/// log10(error) against log10(tol) lies in [0.6, 1.4] (proportional to the tolerance), and each
/// error is below 1000 tol (global amplification over [0, 10]).
#[test]
fn error_follows_tolerance() {
    let (yref, ..) = solve(1e-10, LinearSolverKind::Auto);
    let ks = [4.0, 5.0, 6.0, 7.0, 8.0];
    let mut le = Vec::new();
    for &k in &ks {
        let tol = 10f64.powf(-k);
        let (y, stats, used) = solve(tol, LinearSolverKind::Auto);
        assert_eq!(used, LinearSolverKind::Banded);
        let e = max_err(&y, &yref);
        assert!(e < 1e3 * tol, "tol {tol:e}: error {e:e}, stats {stats:?}");
        le.push(e.log10());
    }
    let n = ks.len() as f64;
    let x: Vec<f64> = ks.iter().map(|k| -k).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, le.iter().sum::<f64>() / n);
    let s = x
        .iter()
        .zip(&le)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / x.iter().map(|a| (a - mx) * (a - mx)).sum::<f64>();
    assert!(
        (0.6..=1.4).contains(&s),
        "slope {s:.2}, log10 errors {le:.2?}"
    );
}

/// Dense, banded and sparse LU solve the same linear systems: the runs agree to round-off
/// amplified by the Newton iteration (1e-12, far below the 1e-7 tolerance), with identical step
/// counts.
#[test]
fn solvers_agree_and_jacobian_is_cheap() {
    let (yb, sb, _) = solve(1e-7, LinearSolverKind::Banded);
    for kind in [LinearSolverKind::Dense, LinearSolverKind::SparseLu] {
        let (y, s, used) = solve(1e-7, kind);
        assert_eq!(used, kind);
        assert!(max_err(&y, &yb) < 1e-12, "{kind:?}: {:e}", max_err(&y, &yb));
        assert_eq!(s.steps, sb.steps, "{kind:?}");
    }
    // 200 unknowns with bandwidths 2 + 2: at most 5 colours per Jacobian.
    assert!(sb.jacobian_colors <= 5, "{} colours", sb.jacobian_colors);
    assert_eq!(sb.rhs_calls_jacobian, sb.jac_evals * sb.jacobian_colors);
}
