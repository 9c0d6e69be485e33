//! A poor Jacobian (finite differences on an incomplete pattern, a wrong analytic entry) may
//! slow the Newton iteration but must not falsify the solution; the Jacobian checker finds it.
//! A system too large for a dense iteration matrix is refused before anything is allocated.

use msph::ode::test_problems::{Rober, StiffProblem};
use msph::ode::{
    check_jacobian, Advance, Bdf, BdfOptions, Integrator, JacobianCheckOptions, OdeError,
    OdeSystem, Radau, RadauOptions, RhsError, Tolerance,
};
use msph::sparse::SparsityPattern;

/// ROBER with finite differences on a pattern holding only the diagonal.
struct DiagonalRober;

impl OdeSystem for DiagonalRober {
    fn len(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        Rober.rhs(t, y, f)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(SparsityPattern::identity(3))
    }
}

/// ROBER with its analytic Jacobian, the sign of `df1/dy3` flipped.
struct WrongSignRober;

impl OdeSystem for WrongSignRober {
    fn len(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        Rober.rhs(t, y, f)
    }
    fn jacobian(&mut self, t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        Rober.jacobian(t, y, j)?;
        j[2] = -j[2];
        Ok(true)
    }
}

/// ROBER at `t = 40` from BDF at `rtol = 1e-12` with the analytic Jacobian (its global error
/// is some 1e-11 relative, far below the 1e-5 the tests below allow).
fn reference_at_40() -> Vec<f64> {
    let opts = BdfOptions::default()
        .rtol(1e-12)
        .atol(Tolerance::Scalar(1e-20));
    let mut b = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
    let Advance::Reached { y, .. } = b.advance_to(40.0).unwrap() else {
        unreachable!()
    };
    y
}

fn rel_err(y: &[f64], r: &[f64]) -> f64 {
    y.iter()
        .zip(r)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max)
}

/// A method's name, its solution (or error) and its steps.
type Outcome = (&'static str, Result<Vec<f64>, OdeError>, usize);

/// Both methods at `rtol = 1e-6` on ROBER to `t = 40`, with the system given.
fn run_both<S: OdeSystem + Clone>(sys: S) -> Vec<Outcome> {
    let (rtol, atol) = (1e-6, Tolerance::Scalar(1e-10));
    let y0 = [1.0, 0.0, 0.0];
    let opts = BdfOptions::default().rtol(rtol).atol(atol.clone());
    let mut bdf = Bdf::new(sys.clone(), 0.0, &y0, opts).unwrap();
    let mut radau = Radau::new(sys, 0.0, &y0, RadauOptions::with_tolerances(rtol, atol)).unwrap();
    let mut out = Vec::new();
    for integ in [&mut bdf as &mut dyn Integrator<System = S>, &mut radau] {
        let y = integ.advance_to(40.0).map(|a| match a {
            Advance::Reached { y, .. } => y,
            Advance::Event { .. } => unreachable!("no events"),
        });
        out.push((integ.method(), y, integ.stats().steps));
    }
    out
}

impl Clone for DiagonalRober {
    fn clone(&self) -> Self {
        DiagonalRober
    }
}
impl Clone for WrongSignRober {
    fn clone(&self) -> Self {
        WrongSignRober
    }
}

/// An incomplete pattern (the diagonal only) leaves the Newton iteration contracting slowly;
/// its convergence test must not accept the unconverged iterates. Both methods end within
/// 10 rtol (1e-5) of the reference, the global error a well-converged run has at this
/// tolerance (7e-7 for BDF, 4e-8 for Radau with the full Jacobian).
#[test]
fn diagonal_pattern_is_slow_not_wrong() {
    let r = reference_at_40();
    for (method, y, steps) in run_both(DiagonalRober) {
        let y = y.unwrap_or_else(|e| panic!("{method}: {e}"));
        let e = rel_err(&y, &r);
        let mass = (y.iter().sum::<f64>() - 1.0).abs();
        eprintln!("{method}: relative error {e:.2e}, mass error {mass:.2e}, {steps} steps");
        assert!(e <= 1e-5, "{method}: relative error {e:e} at t = 40");
        assert!(mass <= 1e-5, "{method}: mass off by {mass:e}");
    }
}

/// POLLU's pattern is complete: no fresh Jacobian contracts slowly, so BDF's corrector is never
/// guarded and takes CVODE's iterates (its steps are those of the unguarded corrector, and its
/// accuracy with them); ROBER's diagonal-only pattern is found poor.
#[test]
fn only_an_incomplete_pattern_is_guarded() {
    let p = StiffProblem::Pollu;
    for k in 4..=10 {
        let rtol = 10f64.powi(-k);
        let opts = BdfOptions::with_tolerances(rtol, Tolerance::Scalar(p.atol(rtol)));
        let mut b = Bdf::new(p.system(), 0.0, &p.y0(), opts).unwrap();
        b.advance_to(p.t_end()).unwrap();
        assert!(b.stats().rhs_calls_jacobian > 0);
        assert!(!b.poor_jacobian_detected(), "POLLU at rtol {rtol:e}");
    }
    let opts = BdfOptions::with_tolerances(1e-6, Tolerance::Scalar(1e-10));
    let mut b = Bdf::new(DiagonalRober, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
    b.advance_to(40.0).unwrap();
    assert!(b.poor_jacobian_detected(), "ROBER's diagonal pattern");
}

/// A wrong sign in the analytic Jacobian costs steps, never accuracy.
#[test]
fn wrong_sign_jacobian_is_slow_not_wrong() {
    let r = reference_at_40();
    for (method, y, steps) in run_both(WrongSignRober) {
        let y = y.unwrap_or_else(|e| panic!("{method}: {e}"));
        let e = rel_err(&y, &r);
        eprintln!("{method}: relative error {e:.2e}, {steps} steps");
        assert!(e <= 1e-5, "{method}: relative error {e:e} at t = 40");
    }
}

/// The checker names the flipped entry `df[0]/dy[2]` (and nothing else) at a state where
/// all couplings are non-zero, and the entries the diagonal pattern misses.
#[test]
fn checker_reports_wrong_sign_and_missing_entries() {
    let y = [0.9, 1e-5, 0.1];
    let opts = JacobianCheckOptions::default();
    let rep = check_jacobian(&mut WrongSignRober, 0.0, &y, &opts).unwrap();
    assert!(rep.analytic && !rep.has_pattern);
    assert_eq!(rep.disagreeing_count, 1, "{rep}");
    let e = rep.disagreeing[0];
    assert_eq!((e.row, e.column), (0, 2));
    // df1/dy3 = 1e4 y2 = 0.1; the central difference of this bilinear term is exact up to
    // round-off.
    assert!((e.given + 0.1).abs() < 1e-12 && (e.finite_difference - 0.1).abs() < 1e-6);
    assert!(rep.to_string().contains("df[0]/dy[2]"));
    assert_eq!(rep.rhs_calls, 6);

    let ok = check_jacobian(&mut Rober, 0.0, &y, &opts).unwrap();
    assert!(ok.is_ok(), "{ok}");

    let rep = check_jacobian(&mut DiagonalRober, 0.0, &y, &opts).unwrap();
    assert!(!rep.analytic && rep.has_pattern);
    let mut missing: Vec<_> = rep
        .missing_from_pattern
        .iter()
        .map(|e| (e.row, e.column))
        .collect();
    missing.sort_unstable();
    // The off-diagonal entries of ROBER's Jacobian: all but df3/dy1 and df3/dy3 (zero).
    assert_eq!(missing, [(0, 1), (0, 2), (1, 0), (1, 2), (2, 1)], "{rep}");
}

/// A linear decay of `n` unknowns with no pattern: its dense matrix would need `8 n^2` bytes.
struct Big(usize);

impl OdeSystem for Big {
    fn len(&self) -> usize {
        self.0
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        for (f, y) in f.iter_mut().zip(y) {
            *f = -y;
        }
        Ok(())
    }
}

/// 100,352 unknowns without a pattern: the dense matrix alone is 80 GB, far beyond this or any
/// test machine (the integrators would need about 3 times that). Both integrators refuse with
/// the size and the fix, before allocating it (an allocation would abort the test process).
#[test]
fn dense_matrix_too_large_is_refused() {
    let n = 100_352;
    let y0 = vec![1.0; n];
    let e = Bdf::new(Big(n), 0.0, &y0, BdfOptions::default())
        .err()
        .expect("refused");
    let OdeError::MatrixTooLarge {
        n: en,
        bytes,
        has_pattern,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    assert_eq!((*en, *has_pattern), (n, false));
    assert!(*bytes >= 8 * (n as u64) * (n as u64));
    let msg = e.to_string();
    assert!(
        msg.contains("jacobian_pattern") && msg.contains("100352"),
        "{msg}"
    );
    let e = Radau::new(Big(n), 0.0, &y0, RadauOptions::default())
        .err()
        .expect("refused");
    assert!(matches!(e, OdeError::MatrixTooLarge { .. }), "{e}");
}

/// With `check_jacobian` the integrators refuse, before the first step, a wrong analytic
/// entry and a pattern that misses entries (at an initial state where every coupling is
/// non-zero), naming the entries; a correct Jacobian passes.
#[test]
fn check_jacobian_option_refuses_before_the_first_step() {
    let y0 = [0.9, 1e-5, 0.1];
    let bdf_opts = BdfOptions::default().check_jacobian(true);
    let radau_opts = RadauOptions::default().check_jacobian(true);
    let e = Bdf::new(WrongSignRober, 0.0, &y0, bdf_opts.clone())
        .unwrap()
        .advance_to(1.0)
        .unwrap_err();
    let OdeError::JacobianCheck { report, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(
        (report.disagreeing[0].row, report.disagreeing[0].column),
        (0, 2)
    );
    assert!(e.to_string().contains("df[0]/dy[2]"), "{e}");
    let e = Radau::new(DiagonalRober, 0.0, &y0, radau_opts.clone())
        .unwrap()
        .advance_to(1.0)
        .unwrap_err();
    assert!(
        matches!(&e, OdeError::JacobianCheck { report, .. } if report.missing_count == 5),
        "{e}"
    );
    let mut ok = Bdf::new(Rober, 0.0, &y0, bdf_opts).unwrap();
    assert!(ok.advance_to(1.0).is_ok());
    let mut ok = Radau::new(Rober, 0.0, &y0, radau_opts).unwrap();
    assert!(ok.advance_to(1.0).is_ok());
}
