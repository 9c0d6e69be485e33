//! The speed/accuracy study of the ASB problem: the error measure `eta_0` of Eq. 3.24 over
//! time against a reference run, the sampling it is taken on, the printed-digit sensitivity of
//! the material parameters, and the fit of Eq. 3.28.
//!
//! ## The sampling of `eta_0`
//! Eq. 3.24 takes the supremum of `|eta(y, t)| = |(s - s_ref) / s_ref|` over `0 <= y <= 1`,
//! `0 <= t <= T = 61 us`. Here both solutions are sampled at the common times of
//! [`eta_times_us`] (every [`ETA_COARSE_INTERVAL_US`] = 0.5 us from 0 to 60 us, every
//! [`ETA_FINE_INTERVAL_US`] = 0.01 us from 60 to 61 us; the solutions are interpolated in time
//! by the integrator's dense output, so the sampling does not alter the steps) and compared at
//! the reference points (the nodes of the reference mesh), the solution under test interpolated
//! linearly in `y` onto them ([`super::fe::eta_max`]).
//!
//! `eta_0` so defined depends on the sampling near the collapse: between 60.4 and 61 us the
//! stress at `y = 0` falls by a factor of several in about 0.1 us and the reference stress
//! near the band centre is small, so a run whose collapse is shifted by `dt` has
//! `|eta| ~ |ds/dt| dt / s_ref`, and a finer sampling there finds a larger supremum. The value
//! up to 60 us (before the band) is robust; [`eta0`] takes the end of the window as an argument
//! so both can be reported.

pub mod grid;
pub mod ranks;

use super::measure::Snapshot;
use super::{Material, Softening};
use thiserror::Error;

/// The interval of the `eta_0` samples before [`ETA_FINE_FROM_US`], us.
pub const ETA_COARSE_INTERVAL_US: f64 = 0.5;
/// From this time on the `eta_0` samples are [`ETA_FINE_INTERVAL_US`] apart, us.
pub const ETA_FINE_FROM_US: f64 = 60.0;
/// The interval of the `eta_0` samples around the collapse, us.
pub const ETA_FINE_INTERVAL_US: f64 = 0.01;
/// The end `T` of the window of Eq. 3.24, us (the paper's 61 us).
pub const ETA_T_END_US: f64 = 61.0;

/// Two sample times closer than this (us) are the same sample.
const SAME_TIME_US: f64 = 1e-6;

/// The sample times of `eta_0` (module docs), us, ascending: `0, 0.5, ..., 59.5` and
/// `60, 60.01, ..., 61`.
pub fn eta_times_us() -> Vec<f64> {
    let coarse = (ETA_FINE_FROM_US / ETA_COARSE_INTERVAL_US).round() as usize;
    let fine = ((ETA_T_END_US - ETA_FINE_FROM_US) / ETA_FINE_INTERVAL_US).round() as usize;
    (0..coarse)
        .map(|k| k as f64 * ETA_COARSE_INTERVAL_US)
        .chain((0..=fine).map(|k| ETA_FINE_FROM_US + k as f64 * ETA_FINE_INTERVAL_US))
        .collect()
}

/// Errors of the study's measurements.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StudyError {
    /// The solution under test has no snapshot at a reference sample time (it stopped early,
    /// or was not sampled at [`eta_times_us`]).
    #[error("no snapshot at t = {t_us} us to compare with the reference")]
    MissingSnapshot {
        /// The reference sample time, us.
        t_us: f64,
    },
    /// No reference sample in the window.
    #[error("no reference snapshot in 0 <= t <= {t_max_us} us")]
    NoSamples {
        /// The end of the window, us.
        t_max_us: f64,
    },
}

/// The supremum of Eq. 3.24 and where it is reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eta0 {
    /// `eta_0 = max |eta(y, t)|` over the samples.
    pub eta0: f64,
    /// The sample time at which it is reached, us.
    pub t_us: f64,
    /// The reference point at which it is reached.
    pub y: f64,
    /// The number of sample times compared.
    pub samples: usize,
}

/// `eta_0` of Eq. 3.24: the largest `|(s - s_ref) / s_ref|` over the reference snapshots with
/// `t <= t_max_us` and their points, `s` taken from the snapshot of `run` at the same time
/// (within 1e-6 us) and interpolated linearly onto the reference points; points where
/// `s_ref = 0` are skipped.
///
/// # Errors
/// [`StudyError::MissingSnapshot`] if `run` lacks a sample time of the reference in the window,
/// [`StudyError::NoSamples`] if the reference has none there.
pub fn eta0(run: &[Snapshot], reference: &[Snapshot], t_max_us: f64) -> Result<Eta0, StudyError> {
    let mut best = Eta0 {
        eta0: 0.0,
        t_us: f64::NAN,
        y: f64::NAN,
        samples: 0,
    };
    for r in reference
        .iter()
        .filter(|r| r.t_us() <= t_max_us + SAME_TIME_US)
    {
        let t_us = r.t_us();
        let s = run
            .iter()
            .find(|s| (s.t_us() - t_us).abs() < SAME_TIME_US)
            .ok_or(StudyError::MissingSnapshot { t_us })?;
        best.samples += 1;
        for (&yr, &sr) in r.y.iter().zip(&r.s) {
            if sr == 0.0 {
                continue;
            }
            let eta = ((super::fe::interpolate_linear(&s.y, &s.s, yr) - sr) / sr).abs();
            if eta > best.eta0 || best.t_us.is_nan() {
                best.eta0 = eta;
                best.t_us = t_us;
                best.y = yr;
            }
        }
    }
    if best.samples == 0 {
        return Err(StudyError::NoSamples { t_max_us });
    }
    Ok(best)
}

/// A material parameter of Eq. 3.22 printed to few digits, for the sensitivity of `t_ASB` to
/// its rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// The thermal softening coefficient `a` (printed 0.4973).
    A,
    /// The work hardening exponent `n` (printed 0.09).
    N,
    /// The strain-rate sensitivity `m` (printed 0.025).
    M,
    /// The work hardening parameter `psi0` (printed 0.017).
    Psi0,
}

impl Parameter {
    /// All four.
    pub const ALL: [Parameter; 4] = [Self::A, Self::N, Self::M, Self::Psi0];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::A => "a",
            Self::N => "n",
            Self::M => "m",
            Self::Psi0 => "psi0",
        }
    }

    /// Half a unit of the last digit printed in Eq. 3.22: the rounding uncertainty.
    pub fn half_unit(self) -> f64 {
        match self {
            Self::A => 0.5e-4,
            Self::N => 0.5e-2,
            Self::M => 0.5e-3,
            Self::Psi0 => 0.5e-3,
        }
    }

    /// Its value in `material`.
    pub fn value(self, material: &Material) -> f64 {
        match self {
            Self::A => material.softening.a(),
            Self::N => material.n,
            Self::M => material.m,
            Self::Psi0 => material.psi0,
        }
    }

    /// `material` with this parameter moved by `delta` (the softening keeps its form).
    pub fn perturbed(self, material: &Material, delta: f64) -> Material {
        let mut m = *material;
        match self {
            Self::A => {
                let a = material.softening.a() + delta;
                m.softening = match material.softening {
                    Softening::Affine(_) => Softening::Affine(super::Affine { a }),
                    Softening::Exponential(_) => Softening::Exponential(super::Exponential { a }),
                };
            }
            Self::N => m.n += delta,
            Self::M => m.m += delta,
            Self::Psi0 => m.psi0 += delta,
        }
        m
    }
}

/// The least-squares fit of Eq. 3.28, `t_ASB = 10^alpha us`, `alpha = c1 exp(c2 a)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaFit {
    /// `c1` (the paper: 3.4).
    pub c1: f64,
    /// `c2` (the paper: -1.27).
    pub c2: f64,
    /// The root-mean-square residual in `log10(t_ASB / us)`.
    pub rms: f64,
}

impl AlphaFit {
    /// `t_ASB` in us the fit predicts at `a`.
    pub fn t_asb_us(&self, a: f64) -> f64 {
        10f64.powf(self.c1 * (self.c2 * a).exp())
    }
}

/// Fits Eq. 3.28 to `(a, t_ASB in us)` points by least squares on `log10(t_ASB)`: for each
/// `c2` the best `c1` is linear (`c1 = sum(L e) / sum(e^2)`, `L = log10 t`, `e = exp(c2 a)`),
/// so the residual is minimised over `c2` alone, by a scan of `-20 <= c2 <= 20` refined by
/// golden-section search. `None` with fewer than two points, a non-positive time, or all `a`
/// equal.
pub fn fit_alpha(points: &[(f64, f64)]) -> Option<AlphaFit> {
    if points.len() < 2
        || points
            .iter()
            .any(|&(a, t)| t.is_nan() || t <= 0.0 || !a.is_finite())
    {
        return None;
    }
    let a0 = points[0].0;
    if points.iter().all(|&(a, _)| a == a0) {
        return None;
    }
    let best_c1 = |c2: f64| -> (f64, f64) {
        let (mut le, mut ee) = (0.0, 0.0);
        for &(a, t) in points {
            let e = (c2 * a).exp();
            le += t.log10() * e;
            ee += e * e;
        }
        let c1 = le / ee;
        let r: f64 = points
            .iter()
            .map(|&(a, t)| (t.log10() - c1 * (c2 * a).exp()).powi(2))
            .sum();
        (c1, r)
    };
    let (lo, hi, steps) = (-20.0, 20.0, 4000);
    let dx = (hi - lo) / steps as f64;
    let mut k_best = 0;
    let mut r_best = f64::INFINITY;
    for k in 0..=steps {
        let r = best_c1(lo + k as f64 * dx).1;
        if r < r_best {
            r_best = r;
            k_best = k;
        }
    }
    let (mut x0, mut x1) = (
        lo + (k_best.max(1) - 1) as f64 * dx,
        lo + (k_best + 1) as f64 * dx,
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let xa = x1 - g * (x1 - x0);
        let xb = x0 + g * (x1 - x0);
        if best_c1(xa).1 < best_c1(xb).1 {
            x1 = xb;
        } else {
            x0 = xa;
        }
    }
    let c2 = 0.5 * (x0 + x1);
    let (c1, r) = best_c1(c2);
    Some(AlphaFit {
        c1,
        c2,
        rms: (r / points.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(t_us: f64, y: Vec<f64>, s: Vec<f64>) -> Snapshot {
        let n = y.len();
        Snapshot {
            t: super::super::units::t_from_us(t_us),
            v: y.clone(),
            y_v: y.clone(),
            y,
            s,
            theta: vec![0.0; n],
            psi: vec![0.0; n],
            gamma_p: vec![0.0; n],
            plastic_rate: vec![0.0; n],
            t_us,
        }
    }

    #[test]
    fn sample_times() {
        let t = eta_times_us();
        assert_eq!(t.len(), 120 + 101);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[119], 59.5);
        assert_eq!(t[120], 60.0);
        assert!((t[220] - 61.0).abs() < 1e-12);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }

    /// `eta_0` finds the worst time and point, interpolates in `y`, honours the window and
    /// refuses missing samples. Tolerance: round-off.
    #[test]
    fn eta0_sup_over_samples() {
        let yr = vec![0.0, 0.5, 1.0];
        let reference = vec![
            snap(0.0, yr.clone(), vec![1.0, 1.0, 1.0]),
            snap(1.0, yr.clone(), vec![2.0, 2.0, 2.0]),
            snap(2.0, yr.clone(), vec![1.0, 1.0, 1.0]),
        ];
        // The run on other points: s linear in y, exact by interpolation at y = 0.5.
        let y = vec![0.0, 0.25, 1.0];
        let run = vec![
            snap(0.0, y.clone(), vec![1.0, 1.0, 1.0]),
            snap(1.0, y.clone(), vec![2.0, 2.05, 2.2]),
            snap(2.0, y.clone(), vec![1.0, 1.0, 3.0]),
        ];
        let e = eta0(&run, &reference, 1.0).unwrap();
        assert_eq!(e.samples, 2);
        assert!((e.eta0 - 0.1).abs() < 1e-12);
        assert_eq!(e.t_us, 1.0);
        assert_eq!(e.y, 1.0);
        let e = eta0(&run, &reference, 2.0).unwrap();
        assert!((e.eta0 - 2.0).abs() < 1e-12);
        assert_eq!(
            eta0(&run[..1], &reference, 2.0),
            Err(StudyError::MissingSnapshot { t_us: 1.0 })
        );
        assert!(eta0(&run, &reference[1..], 0.5).is_err());
    }

    /// Exact data of Eq. 3.28 give back the paper's constants (tolerance 1e-6, the golden
    /// section converges far below it); degenerate input gives `None`.
    #[test]
    fn fit_recovers_eq_3_28() {
        let pts: Vec<(f64, f64)> = [0.1, 0.15, 0.2, 0.25, 0.4, 0.5]
            .iter()
            .map(|&a: &f64| {
                let t = 10f64.powf(3.4 * (-1.27 * a).exp());
                (a, t)
            })
            .collect();
        let f = fit_alpha(&pts).unwrap();
        assert!((f.c1 - 3.4).abs() < 1e-6, "{f:?}");
        assert!((f.c2 + 1.27).abs() < 1e-6, "{f:?}");
        assert!(f.rms < 1e-9);
        assert!((f.t_asb_us(0.3) - 10f64.powf(3.4 * (-1.27 * 0.3f64).exp())).abs() < 1e-6);
        assert!(fit_alpha(&pts[..1]).is_none());
        assert!(fit_alpha(&[(0.2, 10.0), (0.2, 20.0)]).is_none());
    }

    #[test]
    fn parameters_perturb_one_at_a_time() {
        let m = Material::paper();
        for p in Parameter::ALL {
            let q = p.perturbed(&m, p.half_unit());
            assert!((p.value(&q) - p.value(&m) - p.half_unit()).abs() < 1e-15);
            for other in Parameter::ALL.iter().filter(|&&o| o != p) {
                assert_eq!(other.value(&q), other.value(&m));
            }
        }
    }
}
