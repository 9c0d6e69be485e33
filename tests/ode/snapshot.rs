//! Resuming from a snapshot continues bit for bit as the uninterrupted run.

use msph::ode::test_problems::{Brusselator1D, Rober};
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
    // Round-trip through plain numbers, as a caller writing it to disk would.
    let snap2 = BdfSnapshot {
        zn: snap
            .zn
            .iter()
            .map(|x| f64::from_bits(x.to_bits()))
            .collect(),
        ..snap.clone()
    };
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
    let opts = BdfOptions {
        rtol: 1e-6,
        atol: Tolerance::PerComponent(vec![1e-10, 1e-14, 1e-10]),
        ..Default::default()
    };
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
        let opts = BdfOptions {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-6),
            linear_solver: kind,
            ..Default::default()
        };
        check(
            move || Brusselator1D::new(40),
            &y0,
            opts,
            1.234,
            &[2.0, 5.0, 10.0],
        );
    }
}
