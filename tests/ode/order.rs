//! Convergence order of BDF1-5 at a fixed step and order (`fixed_step`, `fixed_order`), started
//! from the exact Nordsieck history (`set_history_derivatives`) so that no starting error of
//! lower order pollutes the result.
//!
//! Each case integrates to `t = 1` with `N = 20, 40, 80, 160` steps and fits the slope of
//! `log(error)` against `log(h)`. The step sizes are in the asymptotic regime (`h |λ| <= 0.05`
//! for the non-stiff cases; the error is dominated by the leading term `C h^q`), and the finest
//! error stays above `1e-13` so that round-off (about `1e-16` per step, accumulated over at most
//! 160 steps) is below 1 % of it. The slope must be within 0.3 of q.

use msph::ode::{Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};

/// `y' = λ y`, `y(0) = 1`.
struct Linear(f64);
impl OdeSystem for Linear {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = self.0 * y[0];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j[0] = self.0;
        Ok(true)
    }
}

/// Prothero-Robinson: `y' = λ (y - sin t) + cos t`, `y = sin t`, with stiff `λ`.
struct ProtheroRobinson(f64);
impl OdeSystem for ProtheroRobinson {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = self.0 * (y[0] - t.sin()) + t.cos();
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j[0] = self.0;
        Ok(true)
    }
}

/// `y' = -y^2`, `y(0) = 1`, `y = 1/(1+t)`. Finite-difference Jacobian.
struct Riccati;
impl OdeSystem for Riccati {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -y[0] * y[0];
        Ok(())
    }
}

/// Damped rotation `y1' = -a y1 - w y2`, `y2' = w y1 - a y2`: `y = e^{-at} (cos wt, sin wt)`.
struct Rotation {
    a: f64,
    w: f64,
}
impl OdeSystem for Rotation {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -self.a * y[0] - self.w * y[1];
        f[1] = self.w * y[0] - self.a * y[1];
        Ok(())
    }
}

/// Max abs error at t = 1 with `n` steps at order `q`.
fn error<S: OdeSystem>(
    sys: S,
    y0: &[f64],
    derivs: &[Vec<f64>],
    exact: &[f64],
    q: usize,
    n: usize,
) -> f64 {
    error_at(1.0, sys, y0, derivs, exact, q, n)
}

/// Max abs error at `t_end` with `n` steps at order `q`.
fn error_at<S: OdeSystem>(
    t_end: f64,
    sys: S,
    y0: &[f64],
    derivs: &[Vec<f64>],
    exact: &[f64],
    q: usize,
    n: usize,
) -> f64 {
    let opts = BdfOptions::default().// Tight tolerances(they only steer the Newton iteration here (no error control)).which
        // must converge far below the discretisation error.
        rtol(1e-14).atol(Tolerance::Scalar(1e-15)).fixed_order(q).fixed_step(t_end / n as f64).t_stop(t_end).max_newton_iters(10).jacobian_max_age(1);
    let mut bdf = Bdf::new(sys, 0.0, y0, opts).unwrap();
    bdf.set_history_derivatives(derivs).unwrap();
    while bdf.t() < t_end {
        bdf.step().unwrap();
    }
    assert_eq!(bdf.t(), t_end);
    assert_eq!(bdf.stats().order_counts[q], bdf.stats().steps);
    bdf.y()
        .iter()
        .zip(exact)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

fn check_order(name: &str, errs: impl Fn(usize, usize) -> f64) {
    check_order_with(name, [20, 40, 80, 160], 1e-13, errs)
}

fn check_order_with(name: &str, ns: [usize; 4], floor: f64, errs: impl Fn(usize, usize) -> f64) {
    for q in 1..=5 {
        let e: Vec<f64> = ns.iter().map(|&n| errs(q, n)).collect();
        let x: Vec<f64> = ns.iter().map(|&n| (1.0 / n as f64).ln()).collect();
        let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
        let nn = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / nn, y.iter().sum::<f64>() / nn);
        let s = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - mx) * (b - my))
            .sum::<f64>()
            / x.iter().map(|a| (a - mx) * (a - mx)).sum::<f64>();
        assert!(
            e[3] > floor,
            "{name} q={q}: finest error {:e} is near round-off",
            e[3]
        );
        println!("{name} q={q}: slope {s:.3}, errors {e:?}");
        assert!(
            (s - q as f64).abs() <= 0.3,
            "{name} q={q}: slope {s:.3}, errors {e:?}"
        );
    }
}

fn taylor(derivs: impl Fn(usize) -> Vec<f64>) -> Vec<Vec<f64>> {
    (1..=5).map(derivs).collect()
}

#[test]
fn order_linear_decay() {
    let lam: f64 = -1.0;
    let d = taylor(|k| vec![lam.powi(k as i32)]);
    check_order("y' = -y", |q, n| {
        error(Linear(lam), &[1.0], &d, &[lam.exp()], q, n)
    });
}

/// Stiff: `λ = -1e3` on `[0, 10]` with `N = 80 ... 640`, so `h λ` is between -125 and -16,
/// outside the non-stiff regime, while `h <= 0.125` resolves `sin t` (the `h^(q+1)` term is
/// below a tenth of the leading one). The method approximates the smooth solution with a global
/// error `~ C h^q / |λ|` (the stiff mode is damped at once, errors do not accumulate): order `q`,
/// but small, so the finest error need only exceed `1e-14` (round-off here is `~1e-16` per step,
/// not accumulated).
#[test]
fn order_stiff_prothero_robinson() {
    let d = taylor(|k| vec![[1.0, 0.0, -1.0, 0.0][(k - 1) % 4]]);
    let lam = -1e3;
    check_order_with("Prothero-Robinson", [80, 160, 320, 640], 1e-14, |q, n| {
        error_at(
            10.0,
            ProtheroRobinson(lam),
            &[0.0],
            &d,
            &[10f64.sin()],
            q,
            n,
        )
    });
}

#[test]
fn order_nonlinear_riccati() {
    let d =
        taylor(|k| vec![(if k % 2 == 1 { -1.0 } else { 1.0 }) * (1..=k).product::<usize>() as f64]);
    check_order("y' = -y^2", |q, n| error(Riccati, &[1.0], &d, &[0.5], q, n));
}

#[test]
fn order_damped_rotation() {
    let (a, w) = (0.5f64, 2.0f64);
    // y = Re/Im of e^{(-a + i w) t}: k-th derivative at 0 is (-a + i w)^k.
    let d = taylor(|k| {
        let (mut re, mut im) = (1.0, 0.0);
        for _ in 0..k {
            (re, im) = (-a * re - w * im, w * re - a * im);
        }
        vec![re, im]
    });
    let exact = [(-a).exp() * w.cos(), (-a).exp() * w.sin()];
    check_order("rotation", |q, n| {
        error(Rotation { a, w }, &[1.0, 0.0], &d, &exact, q, n)
    });
}
