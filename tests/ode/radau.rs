//! Radau IIA (order 5): the stiff test set, eigenvalues on the imaginary axis (where BDF3-5
//! are unstable), banded and sparse linear algebra of the interleaved complex system, events
//! and snapshots.

use msph::ode::test_problems::StiffProblem;
use msph::ode::{
    Advance, Bdf, BdfOptions, LinearSolverKind, OdeSystem, Radau, RadauOptions, RhsError, Tolerance,
};
use msph::sparse::SparsityPattern;

/// `x' = -ω (y - cos t) - sin t`, `y' = ω (x - sin t) + cos t`: solution `(sin t, cos t)`,
/// eigenvalues `±iω`.
struct Rotor {
    w: f64,
}
impl OdeSystem for Rotor {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let (dx, dy) = (y[0] - t.sin(), y[1] - t.cos());
        f[0] = -self.w * dy + t.cos();
        f[1] = self.w * dx - t.sin();
        Ok(())
    }
    fn num_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
}

fn radau_opts(rtol: f64, atol: f64) -> RadauOptions {
    RadauOptions::with_tolerances(rtol, Tolerance::Scalar(atol))
}

/// On the rotor (`ω = 1000`, 8 periods of the slow solution) at rtol 1e-5 Radau keeps the
/// error at the tolerance's level (bound 1e-4: ten times rtol for the global error over the
/// run) in few steps, whatever `hω`. BDF without stability limit detection climbs to orders
/// whose fast mode is unstable at the steps the slow solution allows; its error test then holds
/// the step down (measured: 417 steps against Radau's 72).
#[test]
fn rotor_on_the_imaginary_axis() {
    let mut r = Radau::new(
        Rotor { w: 1000.0 },
        0.0,
        &[0.0, 1.0],
        radau_opts(1e-5, 1e-7),
    )
    .unwrap();
    let y = loop {
        if let Advance::Reached { y, .. } = r.advance_to(50.0).unwrap() {
            break y;
        }
    };
    let err = (y[0] - 50f64.sin()).abs().max((y[1] - 50f64.cos()).abs());
    assert!(err < 1e-4, "Radau error {err:e}");
    let bdf_opts = BdfOptions::default()
        .rtol(1e-5)
        .atol(Tolerance::Scalar(1e-7))
        .stability_limit_detection(false);
    let mut b = Bdf::new(Rotor { w: 1000.0 }, 0.0, &[0.0, 1.0], bdf_opts).unwrap();
    while !matches!(b.advance_to(50.0).unwrap(), Advance::Reached { .. }) {}
    assert!(
        r.stats().steps * 3 < b.stats().steps,
        "Radau {} steps, BDF {}",
        r.stats().steps,
        b.stats().steps
    );
}

/// The events `x = sin t = 0` are found at `t = k π` on the collocation polynomial, to 1e-6
/// (the dense output is of order 3 in a step: its error at rtol 1e-8 is well below that).
#[test]
fn events_on_the_dense_output() {
    let mut r = Radau::new(Rotor { w: 10.0 }, 0.0, &[0.0, 1.0], radau_opts(1e-8, 1e-10)).unwrap();
    let mut roots = Vec::new();
    while let Advance::Event { t, .. } = r.advance_to(10.0).unwrap() {
        roots.push(t);
    }
    assert_eq!(roots.len(), 3, "roots {roots:?}");
    for (k, t) in roots.iter().enumerate() {
        let want = (k + 1) as f64 * std::f64::consts::PI;
        assert!((t - want).abs() < 1e-6, "root {t} against {want}");
    }
}

/// A chain of `m` undamped masses and springs, `u'' = (u_{i-1} - 2 u_i + u_{i+1}) m^2` with
/// fixed ends, as a first-order system with `(u_i, v_i)` interleaved (banded, bandwidths 3):
/// all eigenvalues on the imaginary axis. Started in the lowest mode, the exact solution is
/// `cos(ω_1 t)` times it.
struct Chain {
    m: usize,
}
impl Chain {
    fn omega1(&self) -> f64 {
        let m = self.m as f64;
        2.0 * m * (std::f64::consts::PI / (2.0 * (m + 1.0))).sin()
    }
    fn mode(&self, i: usize) -> f64 {
        ((i + 1) as f64 * std::f64::consts::PI / (self.m as f64 + 1.0)).sin()
    }
}
impl OdeSystem for Chain {
    fn len(&self) -> usize {
        2 * self.m
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let m = self.m;
        let k = (m * m) as f64;
        for i in 0..m {
            let um = if i > 0 { y[2 * (i - 1)] } else { 0.0 };
            let up = if i + 1 < m { y[2 * (i + 1)] } else { 0.0 };
            f[2 * i] = y[2 * i + 1];
            f[2 * i + 1] = k * (um - 2.0 * y[2 * i] + up);
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        let n = 2 * self.m;
        let rows = (0..n).map(|r| {
            if r % 2 == 0 {
                vec![r + 1]
            } else {
                let i = r / 2;
                let mut c = vec![2 * i];
                if i > 0 {
                    c.push(2 * (i - 1));
                }
                if i + 1 < self.m {
                    c.push(2 * (i + 1));
                }
                c
            }
        });
        SparsityPattern::from_rows(n, rows)
    }
}

/// The chain (`m = 40`, 80 unknowns, highest frequency about 80) over two periods of its
/// lowest mode, with the banded, the sparse and the dense solver: the three agree to 1e-6
/// (their round-off differs, which can change a Newton iteration count and so the steps; the
/// difference is bounded by the tolerance, measured 9e-8), and the solution matches `cos(ω_1 t)` times the mode to 1e-5 (ten times
/// rtol: the global error over two periods).
#[test]
fn chain_with_each_linear_solver() {
    let chain = Chain { m: 40 };
    let (w1, t_end) = (
        chain.omega1(),
        2.0 * 2.0 * std::f64::consts::PI / chain.omega1(),
    );
    let y0: Vec<f64> = (0..80)
        .map(|r| if r % 2 == 0 { chain.mode(r / 2) } else { 0.0 })
        .collect();
    let mut finals = Vec::new();
    for kind in [
        LinearSolverKind::Banded,
        LinearSolverKind::SparseLu,
        LinearSolverKind::Dense,
    ] {
        let mut o = radau_opts(1e-6, 1e-8);
        o.common.linear_solver = kind;
        let mut r = Radau::new(Chain { m: 40 }, 0.0, &y0, o).unwrap();
        assert_eq!(r.linear_solver(), kind);
        let Advance::Reached { y, .. } = r.advance_to(t_end).unwrap() else {
            panic!("no events")
        };
        let c = (w1 * t_end).cos();
        for i in 0..40 {
            let e = (y[2 * i] - c * chain.mode(i)).abs();
            assert!(e < 1e-5, "{kind:?}: u[{i}] off by {e:e}");
        }
        finals.push(y);
    }
    for y in &finals[1..] {
        let d = y
            .iter()
            .zip(&finals[0])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "solvers differ by {d:e}");
    }
}

/// Every problem of the stiff test set at rtol 1e-7 (atol of the test set's experiments):
/// at least 4.5 correct digits (mescd). RADAU5's tolerance map `rtol' = 0.1 rtol^(2/3)`
/// (2e-6 here) aims at a global error of about rtol; measured 4.9 (POLLU) to 8.5 (E5).
#[test]
fn stiff_test_set() {
    for p in StiffProblem::ALL {
        let rtol = 1e-7;
        let o = radau_opts(rtol, p.atol(rtol));
        let mut r = Radau::new(p.system(), 0.0, &p.y0(), o).unwrap();
        let Advance::Reached { y, .. } = r.advance_to(p.t_end()).unwrap() else {
            panic!("no events")
        };
        let mescd = p.mescd(&y, rtol);
        assert!(mescd >= 4.5, "{}: mescd {mescd:.2}", p.name());
    }
}

/// A run continued from a snapshot equals the uninterrupted one bit for bit (HIRES, snapshot
/// at t = 5).
#[test]
fn snapshot_continues_bit_for_bit() {
    let p = StiffProblem::Hires;
    let o = radau_opts(1e-6, 1e-8);
    let mut a = Radau::new(p.system(), 0.0, &p.y0(), o.clone()).unwrap();
    a.advance_to(5.0).unwrap();
    let snap = a.snapshot();
    let mut b = Radau::from_snapshot(p.system(), snap, o).unwrap();
    let ya = a.advance_to(300.0).unwrap();
    let yb = b.advance_to(300.0).unwrap();
    assert_eq!(ya, yb);
    assert_eq!(a.stats(), b.stats());
}

/// A snapshot of another system size is refused.
#[test]
fn snapshot_of_another_system_is_refused() {
    let p = StiffProblem::Hires;
    let a = Radau::new(p.system(), 0.0, &p.y0(), radau_opts(1e-6, 1e-8)).unwrap();
    let snap = a.snapshot();
    let q = StiffProblem::Rober;
    assert!(Radau::from_snapshot(q.system(), snap, radau_opts(1e-6, 1e-8)).is_err());
}
