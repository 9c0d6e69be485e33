//! Measurements on the computed solution, each with an operational definition.
//!
//! Times are nondimensional unless a name ends in `_us` (microseconds, [`super::units`]);
//! positions are nondimensional `y` unless a name ends in `_um`.

use super::model::{ShearBand, GAMMA_P, PSI, S, THETA, V};
use super::units;
use super::ShearBandError;

/// The fields at every particle at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Nondimensional time.
    pub t: f64,
    /// Particle positions `y`.
    pub y: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// Shear stress.
    pub s: Vec<f64>,
    /// Temperature rise.
    pub theta: Vec<f64>,
    /// Work-hardening variable.
    pub psi: Vec<f64>,
    /// Plastic strain.
    pub gamma_p: Vec<f64>,
    /// Plastic strain rate `phi` (Eq. 3.17, odd flow rule).
    pub plastic_rate: Vec<f64>,
}

impl Snapshot {
    /// The snapshot of the interleaved state `u` of `model` at time `t`.
    ///
    /// # Errors
    /// If the flow rule refuses the state (see [`super::Material::flow_rate`]).
    pub fn new(model: &ShearBand, t: f64, u: &[f64]) -> Result<Self, ShearBandError> {
        Ok(Self {
            t,
            y: model.positions().to_vec(),
            v: ShearBand::field(u, V),
            s: ShearBand::field(u, S),
            theta: ShearBand::field(u, THETA),
            psi: ShearBand::field(u, PSI),
            gamma_p: ShearBand::field(u, GAMMA_P),
            plastic_rate: model.plastic_rates(u)?,
        })
    }

    /// The time in microseconds.
    pub fn t_us(&self) -> f64 {
        units::t_us(self.t)
    }

    /// The stress ahead of the unloading front: `s` at the particle at `y = 1` (the front has
    /// not reached it before ~61.37 us; ahead of it `s` is uniform to `O(rho)`, momentum
    /// balance Eq. 3.13).
    pub fn stress_ahead(&self) -> f64 {
        *self.s.last().unwrap_or(&f64::NAN)
    }

    /// The stress jump `Delta s = s_ahead - s(y = 0)`: from the stress ahead of the front to the
    /// stress at the band centre, which the unloading wave carries outwards. (Not `min_y s`: after
    /// about 60.7 us spurious oscillations behind the front reach far below the band stress.)
    pub fn stress_jump(&self) -> f64 {
        self.stress_ahead() - self.s[0]
    }

    /// The jumps `(Delta s, Delta v)` across the unloading front, measured behind it: with
    /// `y_mid` the mid-jump front position ([`Self::front_position`]`(0.5)`), the medians over
    /// the particles with `0.25 y_mid <= y <= 0.75 y_mid` (behind the front, clear of the band)
    /// of `s_ahead - s` and of `v - y` (the departure from the homogeneous profile `v = y` that
    /// holds ahead of the front, Eq. 3.19). Medians, because the solution behind the front
    /// carries spurious oscillations after about 60.7 us (see [`super::model`]). `None` without a
    /// front or with no particle in the range.
    pub fn jumps_behind_front(&self) -> Option<(f64, f64)> {
        let y_mid = self.front_position(0.5)?;
        let idx: Vec<usize> = (0..self.y.len())
            .filter(|&i| self.y[i] >= 0.25 * y_mid && self.y[i] <= 0.75 * y_mid)
            .collect();
        if idx.is_empty() {
            return None;
        }
        let ahead = self.stress_ahead();
        let ds = median(idx.iter().map(|&i| ahead - self.s[i]).collect());
        let dv = median(idx.iter().map(|&i| self.v[i] - self.y[i]).collect());
        Some((ds, dv))
    }

    /// The position of the unloading front at level `fraction`: the largest `y` at which `s`
    /// has fallen to `s_ahead - fraction Delta s` ([`Self::stress_ahead`],
    /// [`Self::stress_jump`]), found by scanning from `y = 1` towards `y = 0` for the first
    /// particle below the level and interpolating linearly with its neighbour ahead.
    /// `fraction = 0.01` is the leading edge, `0.5` the mid-jump crossing. `None` if no
    /// particle is below the level (no front).
    pub fn front_position(&self, fraction: f64) -> Option<f64> {
        let ahead = self.stress_ahead();
        let jump = self.stress_jump();
        if jump.is_nan() || jump <= 0.0 {
            return None;
        }
        let level = ahead - fraction * jump;
        let n = self.s.len();
        (0..n - 1).rev().find(|&i| self.s[i] < level).map(|i| {
            let (s0, s1) = (self.s[i], self.s[i + 1]);
            let w = (level - s0) / (s1 - s0);
            self.y[i] + w * (self.y[i + 1] - self.y[i])
        })
    }

    /// The band half-width at `fraction` of the peak temperature rise: the smallest `y` at
    /// which `theta` falls to `fraction max theta`, scanning from `y = 0` outwards and
    /// interpolating linearly. `None` if it never falls that low.
    pub fn half_width_of_peak(&self, fraction: f64) -> Option<f64> {
        let peak = self.theta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.crossing_from_centre(fraction * peak)
    }

    /// The band half-width at `fraction` of the rise above the surroundings: as
    /// [`Self::half_width_of_peak`] with the level `theta_far + fraction (max theta -
    /// theta_far)`, `theta_far` the temperature at `y = 1`.
    pub fn half_width_of_rise(&self, fraction: f64) -> Option<f64> {
        let peak = self.theta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let far = *self.theta.last()?;
        self.crossing_from_centre(far + fraction * (peak - far))
    }

    fn crossing_from_centre(&self, level: f64) -> Option<f64> {
        let i0 = self
            .theta
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))?
            .0;
        (i0 + 1..self.theta.len())
            .find(|&i| self.theta[i] <= level)
            .map(|i| {
                let (t0, t1) = (self.theta[i - 1], self.theta[i]);
                let w = (t0 - level) / (t0 - t1);
                self.y[i - 1] + w * (self.y[i] - self.y[i - 1])
            })
    }
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

/// Fronts at or beyond this `y` are left out of [`wave_speed`].
pub const FRONT_Y_MAX: f64 = 0.9;

/// A least-squares straight line `y = y0 + speed t` through front positions.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveSpeed {
    /// The slope `dy/dt`, nondimensional (compare `sqrt(mu/rho)` = 2473.38).
    pub speed: f64,
    /// The intercept.
    pub y0: f64,
    /// The root-mean-square residual of the fit, in `y`.
    pub rms: f64,
    /// The `(t, y)` points fitted (nondimensional).
    pub points: Vec<(f64, f64)>,
}

/// The speed of the unloading front: [`Snapshot::front_position`] at level `fraction` in each
/// snapshot with `t_from_us <= t_us <= t_to_us` (the paper's Fig. 2(c): 60.6 to 61.3 us),
/// keeping the fronts in time order up to the first one at `y >= FRONT_Y_MAX` (0.9: before the
/// front reaches the face `y = 1`, where [`Snapshot::stress_ahead`] is taken, and reflects) or
/// the first one that does not advance, fitted by least squares. `None`
/// with fewer than two fronts.
///
/// The leading edge (`fraction = 0.01`) is biased: ahead of the front the stress is not uniform
/// but carries the inertial gradient `s_y = rho v'` of the accelerating slab (about 0.05 over
/// `0.4 < y < 1` at 60.6 us), of the order of 1 % of the jump, so the 1 % level partly tracks
/// that gradient instead of the front. The mid-jump crossing (`0.5`) does not have the bias.
pub fn wave_speed(
    snapshots: &[Snapshot],
    fraction: f64,
    t_from_us: f64,
    t_to_us: f64,
) -> Option<WaveSpeed> {
    let eps = 1e-9;
    let mut points: Vec<(f64, f64)> = Vec::new();
    for s in snapshots
        .iter()
        .filter(|s| s.t_us() >= t_from_us - eps && s.t_us() <= t_to_us + eps)
    {
        let Some(y) = s.front_position(fraction) else {
            continue;
        };
        // Once the front has reached y = 1 the stress there is no longer the stress ahead and
        // the scan finds no front or a spurious one behind the last: stop at the first front
        // that does not advance.
        if y >= FRONT_Y_MAX || points.last().is_some_and(|&(_, yp)| y <= yp) {
            break;
        }
        points.push((s.t, y));
    }
    fit_line(points)
}

/// Least-squares line through `(t, y)` points.
pub fn fit_line(points: Vec<(f64, f64)>) -> Option<WaveSpeed> {
    let k = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let tm = points.iter().map(|p| p.0).sum::<f64>() / k;
    let ym = points.iter().map(|p| p.1).sum::<f64>() / k;
    let stt: f64 = points.iter().map(|p| (p.0 - tm).powi(2)).sum();
    let sty: f64 = points.iter().map(|p| (p.0 - tm) * (p.1 - ym)).sum();
    if stt.is_nan() || stt <= 0.0 {
        return None;
    }
    let speed = sty / stt;
    let y0 = ym - speed * tm;
    let rms = (points
        .iter()
        .map(|p| (p.1 - y0 - speed * p.0).powi(2))
        .sum::<f64>()
        / k)
        .sqrt();
    Some(WaveSpeed {
        speed,
        y0,
        rms,
        points,
    })
}

/// One located crossing of the onset event `g_beta = ds/dt(y = 0) + beta mu` (see
/// [`super::model::DEFAULT_BETAS`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Onset {
    /// The threshold `beta`: the stress at `y = 0` falls faster than `beta` times the elastic
    /// loading rate `mu` (in units of the nondimensional strain rate 1).
    pub beta: f64,
    /// The first time `g_beta` falls through zero, in microseconds (`None`: never).
    pub t_us: Option<f64>,
    /// Integrator steps taken when it was located.
    pub steps: Option<usize>,
}

/// The ASB initiation time `t_ASB`: the start of the catastrophic drop of the stress at `y = 0`,
/// defined as the first time the stress rate there falls below `-beta mu`, located as the root
/// of the event function `ds/dt(y = 0) + beta mu` by the integrator (so independent of the
/// output interval). Returns the onset with threshold `beta` among `onsets`.
pub fn t_asb(onsets: &[Onset], beta: f64) -> Option<f64> {
    onsets.iter().find(|o| o.beta == beta).and_then(|o| o.t_us)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(y: Vec<f64>, s: Vec<f64>, theta: Vec<f64>) -> Snapshot {
        let n = y.len();
        Snapshot {
            t: 0.0,
            v: y.clone(),
            y,
            s,
            theta,
            psi: vec![0.0; n],
            gamma_p: vec![0.0; n],
            plastic_rate: vec![0.0; n],
        }
    }

    /// A linear ramp from 0 to 1 between y = 0.2 and 0.4, flat 1 beyond (s(0) = 0, so the jump is
    /// 1): the 1 % level sits at
    /// y = 0.398 and the mid level at 0.3 exactly (linear interpolation is exact on a ramp).
    #[test]
    fn front_on_a_ramp() {
        let y: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let s: Vec<f64> = y
            .iter()
            .map(|&y| ((y - 0.2) / 0.2).clamp(0.0, 1.0))
            .collect();
        let sn = snap(y.clone(), s, vec![1.0; y.len()]);
        assert!((sn.front_position(0.01).unwrap() - 0.398).abs() < 1e-12);
        assert!((sn.front_position(0.5).unwrap() - 0.3).abs() < 1e-12);
    }

    /// theta = 1 - y on [0, 1]: 40 % of the peak at y = 0.6; the rise above theta(1) = 0 is the
    /// same.
    #[test]
    fn band_width_on_a_line() {
        let y: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
        let th: Vec<f64> = y.iter().map(|&y| 1.0 - y).collect();
        let sn = snap(y.clone(), vec![1.0; y.len()], th);
        assert!((sn.half_width_of_peak(0.4).unwrap() - 0.6).abs() < 1e-12);
        assert!((sn.half_width_of_rise(0.4).unwrap() - 0.6).abs() < 1e-12);
    }

    /// Behind a front at y_mid = 0.3 (the ramp above) with v = y + 2 there: medians of a
    /// uniform state are exact.
    #[test]
    fn jumps_behind_a_ramp() {
        let y: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let s: Vec<f64> = y
            .iter()
            .map(|&y| ((y - 0.2) / 0.2).clamp(0.0, 1.0))
            .collect();
        let mut sn = snap(y.clone(), s, vec![1.0; y.len()]);
        sn.v = y
            .iter()
            .map(|&y| y + if y < 0.2 { 2.0 } else { 0.0 })
            .collect();
        let (ds, dv) = sn.jumps_behind_front().unwrap();
        assert!(
            (ds - 1.0).abs() < 1e-12 && (dv - 2.0).abs() < 1e-12,
            "{ds} {dv}"
        );
    }

    #[test]
    fn line_fit_is_exact_on_a_line() {
        let w = fit_line(vec![(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((w.speed - 2.0).abs() < 1e-14 && (w.y0 - 1.0).abs() < 1e-14 && w.rms < 1e-14);
    }
}
