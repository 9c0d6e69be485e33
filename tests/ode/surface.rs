//! One surface for both integrators: the same behaviour of `advance_to(t0)`, the same error
//! for a NaN right-hand side, snapshots through the `Integrator` trait, and messages without
//! placeholders (`components []`, `Some(0)`).

use msph::ode::test_problems::Rober;
use msph::ode::{
    Advance, Bdf, BdfOptions, Integrator, OdeError, OdeSystem, Radau, RadauOptions, RhsError,
};

fn both<S: OdeSystem + Clone>(sys: S, y0: &[f64]) -> (Bdf<S>, Radau<S>) {
    (
        Bdf::new(sys.clone(), 0.0, y0, BdfOptions::default()).unwrap(),
        Radau::new(sys, 0.0, y0, RadauOptions::default()).unwrap(),
    )
}

#[test]
fn advance_to_t0_returns_y0_for_both() {
    let (mut b, mut r) = both(Rober, &[1.0, 0.0, 0.0]);
    for integ in [&mut b as &mut dyn Integrator<System = Rober>, &mut r] {
        let a = integ.advance_to(0.0).unwrap();
        assert_eq!(
            a,
            Advance::Reached {
                t: 0.0,
                y: vec![1.0, 0.0, 0.0]
            },
            "{}",
            integ.method()
        );
        // And the run goes on from there.
        assert!(matches!(
            integ.advance_to(1.0).unwrap(),
            Advance::Reached { t: 1.0, .. }
        ));
    }
}

/// `y' = 1` until `y > 0.5`, where component 1 of `f` turns NaN.
#[derive(Clone, Copy)]
struct NanRhs;

impl OdeSystem for NanRhs {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = 1.0;
        f[1] = if y[0] > 0.5 { f64::NAN } else { 0.0 };
        Ok(())
    }
    /// `df/dy = 0` (analytic, so that the finite differences do not meet the NaN first).
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.fill(0.0);
        Ok(true)
    }
}

#[test]
fn nan_rhs_is_named_by_both() {
    let (mut b, mut r) = both(NanRhs, &[0.0, 0.0]);
    for integ in [&mut b as &mut dyn Integrator<System = NanRhs>, &mut r] {
        let e = integ.advance_to(2.0).unwrap_err();
        assert!(
            matches!(
                e,
                OdeError::NonFiniteRhs {
                    component: Some(1),
                    ..
                }
            ),
            "{}: {e}",
            integ.method()
        );
        let msg = e.to_string();
        assert!(msg.contains("component 1"), "{msg}");
        assert!(!msg.contains("Some(") && !msg.contains("[]"), "{msg}");
    }
}

#[test]
fn snapshots_through_the_trait() {
    let (mut b, mut r) = both(Rober, &[1.0, 0.0, 0.0]);
    let (mut b2, mut r2) = both(Rober, &[1.0, 0.0, 0.0]);
    for (integ, copy) in [
        (
            &mut b as &mut dyn Integrator<System = Rober>,
            &mut b2 as &mut dyn Integrator<System = Rober>,
        ),
        (&mut r, &mut r2),
    ] {
        integ.advance_to(1.0).unwrap();
        copy.restore(integ.snapshot()).unwrap();
        integ.advance_to(100.0).unwrap();
        copy.advance_to(100.0).unwrap();
        assert_eq!(integ.y(), copy.y(), "{}", integ.method());
        assert_eq!(integ.snapshot(), copy.snapshot());
    }
    // The other method's snapshot is refused.
    let e = Integrator::restore(&mut b, Integrator::snapshot(&r)).unwrap_err();
    assert!(e.to_string().contains("Radau snapshot"), "{e}");
}

#[test]
fn wrong_size_snapshot_names_the_snapshot() {
    struct Four;
    impl OdeSystem for Four {
        fn len(&self) -> usize {
            4
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
            f.fill(0.0);
            Ok(())
        }
    }
    let r = Radau::new(Rober, 0.0, &[1.0, 0.0, 0.0], RadauOptions::default()).unwrap();
    let e = Radau::from_snapshot(Four, r.snapshot(), RadauOptions::default())
        .err()
        .unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains("snapshot of 3 unknowns") && !msg.contains("y0"),
        "{msg}"
    );
}

#[test]
fn behind_the_solution_names_where_it_is() {
    let mut b = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], BdfOptions::default()).unwrap();
    b.advance_to(10.0).unwrap();
    let t = b.t();
    let e = b.advance_to(-1.0).unwrap_err().to_string();
    assert!(e.contains(&format!("at t = {t}")), "{e}");
}
