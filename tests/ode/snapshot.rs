//! Resuming from a snapshot continues bit for bit as the uninterrupted run; a snapshot that does
//! not fit the system or options is refused.

use msph::ode::test_problems::{Brusselator1D, Rober, StiffProblem};
use msph::ode::{Advance, Bdf, BdfOptions, BdfSnapshot, LinearSolverKind, OdeSystem, Tolerance};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs to `t1`, snapshots, then runs the original and a restored copy to each of `outs`,
/// comparing states, step sizes, orders and counters bit for bit.
fn check<S: OdeSystem, F: Fn() -> S>(make: F, y0: &[f64], opts: BdfOptions, t1: f64, outs: &[f64]) {
    let mut a = Bdf::new(make(), 0.0, y0, opts.clone()).unwrap();
    a.advance_to(t1).unwrap();
    let snap: BdfSnapshot = a.snapshot();
    // Round-trip through text, as a caller writing it to disk would (the fields are private:
    // a snapshot is stored through the serde feature).
    #[cfg(feature = "serde")]
    let snap2: BdfSnapshot = serde_json::from_str(&serde_json::to_string(&snap).unwrap()).unwrap();
    #[cfg(not(feature = "serde"))]
    let snap2 = snap.clone();
    let mut b = Bdf::from_snapshot(make(), snap2, opts).unwrap();
    assert_eq!(a.stats(), b.stats());
    for &t in outs {
        let (ra, rb) = (a.advance_to(t).unwrap(), b.advance_to(t).unwrap());
        let (Advance::Reached { y: ya, .. }, Advance::Reached { y: yb, .. }) = (ra, rb) else {
            panic!("no events here")
        };
        assert_eq!(bits(&ya), bits(&yb), "output at t = {t}");
        assert_eq!(a.t().to_bits(), b.t().to_bits());
        assert_eq!(a.h().to_bits(), b.h().to_bits());
        assert_eq!(a.order(), b.order());
        assert_eq!(bits(a.y()), bits(b.y()));
        assert_eq!(a.stats(), b.stats());
    }
    assert_eq!(a.snapshot(), b.snapshot());
}

#[test]
fn rober_resumes_bit_for_bit() {
    let opts = BdfOptions::default()
        .rtol(1e-6)
        .atol(Tolerance::PerComponent(vec![1e-10, 1e-14, 1e-10]));
    check(
        || Rober,
        &[1.0, 0.0, 0.0],
        opts,
        3.7,
        &[10.0, 1e3, 1e6, 1e10],
    );
}

#[test]
fn brusselator_banded_and_sparse_resume_bit_for_bit() {
    for kind in [LinearSolverKind::Banded, LinearSolverKind::SparseLu] {
        let sys = Brusselator1D::new(40);
        let y0 = sys.initial_state();
        let opts = BdfOptions::default()
            .rtol(1e-6)
            .atol(Tolerance::Scalar(1e-6))
            .linear_solver(kind);
        check(
            move || Brusselator1D::new(40),
            &y0,
            opts,
            1.234,
            &[2.0, 5.0, 10.0],
        );
    }
}

/// A snapshot after every step of VDPOL and OREGO (finite-difference Jacobians, corrector and
/// error-test failures, order changes) continues with the same next step: the state holds
/// everything a step reads, including whether the Jacobian is current.
#[test]
fn every_step_resumes_bit_for_bit() {
    for p in [StiffProblem::Vdpol, StiffProblem::Orego] {
        let opts = BdfOptions::default()
            .rtol(1e-5)
            .atol(Tolerance::Scalar(p.atol(1e-5)));
        let mut a = Bdf::new(p.system(), 0.0, &p.y0(), opts.clone()).unwrap();
        a.step().unwrap();
        let t_end = p.t_end();
        let mut checked = 0;
        while a.t() < t_end && checked < 3000 {
            let mut b = Bdf::from_snapshot(p.system(), a.snapshot(), opts.clone()).unwrap();
            a.step().unwrap();
            b.step().unwrap();
            assert_eq!(
                a.snapshot(),
                b.snapshot(),
                "{} after step {}",
                p.name(),
                a.stats().steps
            );
            checked += 1;
        }
        let s = a.stats();
        assert!(
            s.newton_conv_failures + s.rejected_steps > 0,
            "{}: no failure was exercised",
            p.name()
        );
    }
}

/// The state serialises (with the `serde` feature) and continues bit for bit after the round
/// trip (through `serde_json::Value`, which keeps every `f64` as it is).
#[cfg(feature = "serde")]
#[test]
fn serde_round_trip_resumes_bit_for_bit() {
    let opts = BdfOptions::default()
        .rtol(1e-6)
        .atol(Tolerance::PerComponent(vec![1e-10, 1e-14, 1e-10]));
    let mut a = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], opts.clone()).unwrap();
    a.advance_to(3.7).unwrap();
    // (`BdfOptions` is not serialised: its default `h_max` is infinite, which JSON cannot hold.)
    let value = serde_json::to_value(a.snapshot()).unwrap();
    assert!(value["stats"]["steps"].as_u64().unwrap() > 0);
    let snap: BdfSnapshot = serde_json::from_value(value).unwrap();
    assert_eq!(snap, a.snapshot());
    let mut b = Bdf::from_snapshot(Rober, snap, opts).unwrap();
    a.advance_to(1e6).unwrap();
    b.advance_to(1e6).unwrap();
    assert_eq!(a.snapshot(), b.snapshot());
}

/// Snapshots that do not fit are refused with a message naming what is wrong, never continued
/// (edited through their serialised form, the only way a caller can change one).
#[cfg(feature = "serde")]
#[test]
fn mismatched_snapshots_are_refused() {
    use msph::ode::OdeError;
    use serde_json::{json, Value};
    let opts = BdfOptions::default();
    let mut a = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], opts.clone()).unwrap();
    a.advance_to(1.0).unwrap();
    let snap = a.snapshot();
    let refused = |s: BdfSnapshot, o: BdfOptions, what: &str| match Bdf::from_snapshot(Rober, s, o)
    {
        Err(OdeError::BadInput { message }) => {
            assert!(message.contains(what), "{message:?} does not name {what:?}")
        }
        Err(e) => panic!("expected BadInput naming {what:?}, got {e}"),
        Ok(_) => panic!("a snapshot with a bad {what} was accepted"),
    };
    let edit = |f: &dyn Fn(&mut Value)| -> BdfSnapshot {
        let mut v = serde_json::to_value(&snap).unwrap();
        f(&mut v);
        serde_json::from_value(v).unwrap()
    };
    let short_row = edit(&|v| {
        v["zn"][2].as_array_mut().unwrap().pop();
    });
    refused(short_row, opts.clone(), "Nordsieck row 2");
    let order = edit(&|v| v["q"] = json!(9));
    refused(order, opts.clone(), "order 9");
    let tau = edit(&|v| v["tau"].as_array_mut().unwrap().push(json!(1f64.to_bits())));
    refused(tau, opts.clone(), "tau");
    refused(snap.clone(), opts.clone().max_order(3), "maximum order");
    let jac = edit(&|v| v["jac"].as_array_mut().unwrap().truncate(4));
    refused(jac, opts, "jac");
}
