//! The stiff test set (ROBER, VDPOL, HIRES, OREGO, E5, POLLU) against the published reference
//! solutions at `t_end`, and tolerance proportionality of the achieved accuracy.
//!
//! Accuracy is scored by mescd (`-log10 max_i |y_i - ref_i| / (atol_i/rtol + |ref_i|)`), which
//! also covers components that are tiny at `t_end` (ROBER's y2, E5's y1 ~ 1e-290).

use msph::ode::test_problems::StiffProblem;
use msph::ode::{Advance, Bdf, BdfOptions, Tolerance};

fn run(p: StiffProblem, rtol: f64) -> (f64, usize) {
    let opts = BdfOptions::default()
        .rtol(rtol)
        .atol(Tolerance::Scalar(p.atol(rtol)));
    let mut bdf = Bdf::new(p.system(), 0.0, &p.y0(), opts).unwrap();
    match bdf.advance_to(p.t_end()) {
        Ok(Advance::Reached { t, y }) => {
            assert_eq!(t, p.t_end());
            (p.mescd(&y, rtol), bdf.stats().steps)
        }
        other => panic!("{} at rtol {rtol:e}: {other:?}", p.name()),
    }
}

/// Least-squares slope of `y` against `x`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Each problem reaches its reference at rtol = 1e-8 to at least N digits.
///
/// The global error of a BDF code is the local tolerance times an amplification from the
/// problem's conditioning over the interval. Measured at rtol = 1e-8 (mescd): ROBER 7.9,
/// VDPOL 7.8, HIRES 6.6, OREGO 5.7, E5 7.9, POLLU 6.6; the requirement is a global error at most
/// 100 times rtol (6 digits) for all but OREGO, whose repeated relaxation spikes amplify the
/// error more (measured 2-2.7 digits below the requested at every tolerance): 5 digits there.
#[test]
fn reference_solutions_at_rtol_1e_8() {
    for p in StiffProblem::ALL {
        let need = if p == StiffProblem::Orego { 5.0 } else { 6.0 };
        let (d, steps) = run(p, 1e-8);
        assert!(
            d >= need,
            "{}: {d:.2} correct digits at rtol 1e-8 ({steps} steps), need {need}",
            p.name()
        );
    }
}

/// The achieved digits follow the requested digits: over rtol = 1e-4 ... 1e-10 the fitted slope
/// of mescd against -log10(rtol) lies in [0.6, 1.4] (1 = exact proportionality; measured
/// 0.8-0.95), and the error at 1e-10 is at least 1e3 times smaller than at 1e-4.
#[test]
fn error_follows_tolerance() {
    for p in StiffProblem::ALL {
        let ks: Vec<f64> = (4..=10).map(f64::from).collect();
        let digits: Vec<f64> = ks.iter().map(|&k| run(p, 10f64.powf(-k)).0).collect();
        let s = slope(&ks, &digits);
        assert!(
            (0.6..=1.4).contains(&s),
            "{}: slope {s:.2}, digits {digits:.2?}",
            p.name()
        );
        assert!(
            digits[6] - digits[0] >= 3.0,
            "{}: digits {digits:.2?}",
            p.name()
        );
    }
}
