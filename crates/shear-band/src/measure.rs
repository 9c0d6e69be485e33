//! Measurements on the computed solution, each with an operational definition.
//!
//! Times are nondimensional unless a name ends in `_us` (microseconds, by the model's
//! [`Scales`](crate::units::Scales));
//! positions are nondimensional `y` unless a name ends in `_um`.

use super::model::{ShearBand, GAMMA_P, PSI, S, THETA, V};
use super::ShearBandError;

/// The fields at every particle at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Nondimensional time.
    pub t: f64,
    /// Particle positions `y`: where every field but `v` sits.
    pub y: Vec<f64>,
    /// The velocity's positions ([`ShearBand::velocity_positions`]: `y`, except with the
    /// staggered scheme).
    pub y_v: Vec<f64>,
    /// Velocity, at `y_v`.
    pub v: Vec<f64>,
    /// Shear stress.
    pub s: Vec<f64>,
    /// Temperature rise (`NaN` without plasticity, where it is not an unknown).
    pub theta: Vec<f64>,
    /// Work-hardening variable (`NaN` where it is not an unknown of the model: without
    /// strain hardening or plasticity).
    pub psi: Vec<f64>,
    /// Plastic strain (zero without plasticity).
    pub gamma_p: Vec<f64>,
    /// Plastic strain rate `phi` (Eq. 3.17, odd flow rule).
    pub plastic_rate: Vec<f64>,
    /// The time in microseconds (by the model's [`Scales`](crate::units::Scales)).
    pub t_us: f64,
}

impl Snapshot {
    /// The snapshot of the interleaved state `u` of `model` at time `t`.
    ///
    /// # Errors
    /// If the flow rule refuses the state (see [`super::Material::flow_rate`]).
    pub fn new(model: &ShearBand, t: f64, u: &[f64]) -> Result<Self, ShearBandError> {
        let n = model.particles();
        let field = |c: usize, absent: f64| model.field(u, c).unwrap_or_else(|| vec![absent; n]);
        Ok(Self {
            t,
            y: model.positions().to_vec(),
            y_v: model.velocity_positions().to_vec(),
            v: field(V, f64::NAN),
            s: field(S, f64::NAN),
            theta: field(THETA, f64::NAN),
            psi: field(PSI, f64::NAN),
            gamma_p: field(GAMMA_P, 0.0),
            plastic_rate: model.plastic_rates(u)?,
            t_us: model.scales().t_us(t),
        })
    }

    /// The time in microseconds.
    pub fn t_us(&self) -> f64 {
        self.t_us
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

    /// The position of the unloading front at level `fraction`: the largest `y` at which `s`
    /// has fallen to `s_ahead - fraction Delta s` ([`Self::stress_ahead`],
    /// [`Self::stress_jump`]), found by scanning from `y = 1` towards `y = 0` for the first
    /// particle below the level and interpolating linearly with its neighbour ahead.
    /// `0.5` is the mid-jump crossing; small fractions track the slab's slow response ahead of
    /// the front rather than the front (use [`FrontArrivals`] for the leading edge). `None` if
    /// no particle is below the level (no front).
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

    /// The velocity at the particles: `v` itself where it sits on them, else interpolated
    /// linearly from its own positions `y_v` ([`crate::fe::interpolate_linear`]).
    pub fn velocity_on_particles(&self) -> Vec<f64> {
        if self.y_v == self.y {
            return self.v.clone();
        }
        self.y
            .iter()
            .map(|&y| super::fe::interpolate_linear(&self.y_v, &self.v, y))
            .collect()
    }

    /// The amplitude of the odd-even (checkerboard) component of `v` over the interior
    /// velocity positions with `y_v <= y_max`: the largest `|v_(i-1) - 2 v_i + v_(i+1)| / 4` there. A pure
    /// mode `v_i = c + (-1)^i A` gives `A`; a smooth profile gives `|v''| Delta^2 / 4`. On a
    /// uniform spacing the mode is invisible to every antisymmetric first-derivative stencil
    /// (`s_y`, `v_y`), so nothing in the elastic operator damps it (see the README).
    pub fn odd_even_amplitude(&self, y_max: f64) -> f64 {
        let n = self.v.len();
        (1..n.saturating_sub(1))
            .take_while(|&i| self.y_v[i] <= y_max)
            .map(|i| (self.v[i - 1] - 2.0 * self.v[i] + self.v[i + 1]).abs() / 4.0)
            .fold(0.0, f64::max)
    }

    /// The peak of the plastic strain rate and how many particle intervals resolve it: the
    /// particle with the largest rate, and the full width of the zone around it where the
    /// rate stays above `fraction` of that (each edge interpolated linearly; a zone that
    /// reaches `y = 0` is mirrored there, the rate being even about the plane). `None` without
    /// a peak: a rate that is nowhere positive, or a zone that reaches `y = 1` (no band).
    ///
    /// A band's centre is resolved when its width at half maximum spans several intervals
    /// ([`RatePeak::intervals`]); on the 442 layout after the collapse it spans about 2.7.
    pub fn rate_peak(&self, fraction: f64) -> Option<RatePeak> {
        let r = &self.plastic_rate;
        let (c, &rate) = r.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        if !(rate > 0.0 && rate.is_finite()) {
            return None;
        }
        let level = fraction * rate;
        let right = level_crossing(&self.y, r, c, level, true)?;
        let left = level_crossing(&self.y, r, c, level, false).unwrap_or(-right);
        let below = if c > 0 {
            self.y[c] - self.y[c - 1]
        } else {
            0.0
        };
        let above = self.y.get(c + 1).map_or(0.0, |y| y - self.y[c]);
        Some(RatePeak {
            particle: c,
            rate,
            width: right - left,
            spacing: below.max(above),
        })
    }

    /// `f` (a field given by particle index) interpolated linearly at `y`, clamped to the
    /// particles' range.
    pub fn interpolate(&self, y: f64, f: impl Fn(usize) -> f64) -> f64 {
        let n = self.y.len();
        let k = self.y.partition_point(|&p| p < y).clamp(1, n - 1);
        let (y0, y1) = (self.y[k - 1], self.y[k]);
        let w = ((y - y0) / (y1 - y0)).clamp(0.0, 1.0);
        (1.0 - w) * f(k - 1) + w * f(k)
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
        level_crossing(&self.y, &self.theta, i0, level, true)
    }
}

/// Where `f` (sampled at `y`) first falls to `level` going from index `from` towards larger
/// (`rightwards`) or smaller indices, interpolated linearly between the last sample above the
/// level and the first at or below it. `None` if it never does.
fn level_crossing(y: &[f64], f: &[f64], from: usize, level: f64, rightwards: bool) -> Option<f64> {
    let (above, below) = if rightwards {
        let j = (from + 1..f.len()).find(|&j| f[j] <= level)?;
        (j - 1, j)
    } else {
        let j = (0..from).rev().find(|&j| f[j] <= level)?;
        (j + 1, j)
    };
    let w = (f[above] - level) / (f[above] - f[below]);
    Some(y[above] + w * (y[below] - y[above]))
}

/// The plastic strain rate's peak in a snapshot ([`Snapshot::rate_peak`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatePeak {
    /// The particle with the largest plastic strain rate.
    pub particle: usize,
    /// Its rate (nondimensional, as [`Snapshot::plastic_rate`]).
    pub rate: f64,
    /// The full width of the zone around it above the asked fraction of `rate`
    /// (nondimensional `y`).
    pub width: f64,
    /// The particle spacing at the peak: the larger of the particle's two intervals.
    pub spacing: f64,
}

impl RatePeak {
    /// Particle intervals across [`Self::width`].
    pub fn intervals(&self) -> f64 {
        self.width / self.spacing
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
/// A level defined by the current jump reads low: the stress at the band centre keeps falling
/// after the front has left it, so the level sinks into later parts of the signal as the jump
/// grows and the crossing lags behind the characteristic (about 2 % at mid-jump, 442
/// particles). [`FrontArrivals`] measures the leading edge without that bias.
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

/// The arrival of the unloading front at every particle, read like a stress-rate gauge placed at
/// each particle: for each threshold `beta`, the first time the stress rate `ds/dt` there falls
/// below `-beta mu`, the criterion of [`t_asb`] applied away from the band centre. A fixed rate
/// level is carried by a wave at the characteristic speed whatever the jump grows to (a level
/// set by the current jump is not, see [`wave_speed`]), and ahead of the front the stress
/// softens at only about `0.6 mu` (442 particles, 60.5 us), so `beta = 10` marks the leading
/// edge of the front (its steepest part unloads at about `85 mu`).
///
/// Recorded from the stress rates at the run's output times ([`Self::record`]; every 0.002 us
/// from 60 us in [`super::run::RunConfig::paper`]), the crossing interpolated linearly between
/// two records.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontArrivals {
    /// The thresholds `beta`.
    pub betas: Vec<f64>,
    /// `arrivals[k][i]`: the arrival time (nondimensional) at particle `i` for `betas[k]`;
    /// `NaN`: not (yet) arrived; `-inf`: already below the level at the first record.
    pub arrivals: Vec<Vec<f64>>,
    /// The time of the last record (`NaN`: none yet).
    pub last_t: f64,
    /// The stress rates over `mu` at the last record.
    pub last_rates: Vec<f64>,
}

impl FrontArrivals {
    /// No records yet, for `particles` particles and the thresholds `betas`.
    pub fn new(betas: &[f64], particles: usize) -> Self {
        Self {
            betas: betas.to_vec(),
            arrivals: vec![vec![f64::NAN; particles]; betas.len()],
            last_t: f64::NAN,
            last_rates: Vec::new(),
        }
    }

    /// Records the stress rates over `mu`, `rates[i] = (ds/dt)_i / mu`, at time `t` (after the
    /// last record).
    pub fn record(&mut self, t: f64, rates: &[f64]) {
        let first = self.last_t.is_nan();
        for (k, &beta) in self.betas.iter().enumerate() {
            for (i, &r) in rates.iter().enumerate() {
                let a = &mut self.arrivals[k][i];
                if !a.is_nan() || r > -beta {
                    continue;
                }
                if first {
                    *a = f64::NEG_INFINITY;
                } else {
                    let r0 = self.last_rates[i];
                    let w = if r0 > r { (r0 + beta) / (r0 - r) } else { 1.0 };
                    *a = self.last_t + w.clamp(0.0, 1.0) * (t - self.last_t);
                }
            }
        }
        self.last_t = t;
        self.last_rates = rates.to_vec();
    }

    /// The arrival times for threshold `beta` (`None` if it is not one of [`Self::betas`]).
    pub fn at(&self, beta: f64) -> Option<&[f64]> {
        self.betas
            .iter()
            .position(|&b| b == beta)
            .map(|k| self.arrivals[k].as_slice())
    }

    /// The speed of the leading edge: the least-squares line `y = y0 + speed t` through the
    /// arrivals for `beta` at the particles `y_range.0 <= y <= y_range.1` (see
    /// [`FRONT_GAUGES_Y`]). `None` with fewer than three arrivals.
    pub fn speed(&self, y: &[f64], beta: f64, y_range: (f64, f64)) -> Option<WaveSpeed> {
        let t = self.at(beta)?;
        let points: Vec<(f64, f64)> = y
            .iter()
            .zip(t)
            .filter(|&(&yi, &ti)| ti.is_finite() && yi >= y_range.0 && yi <= y_range.1)
            .map(|(&yi, &ti)| (ti, yi))
            .collect();
        if points.len() < 3 {
            return None;
        }
        fit_line(points)
    }
}

/// The particles whose arrival times [`FrontArrivals::speed`] fits by default: clear of the band
/// (`y >= 0.1`, where the front has formed) and of the face `y = 1` (`y <= 0.9`: the wave
/// reflected there is back at 0.9 only after the front has passed it).
pub const FRONT_GAUGES_Y: (f64, f64) = (0.1, 0.9);

/// The changes of `s` and `v` that the unloading front makes at fixed particles (gauges).
#[derive(Clone, Debug, PartialEq)]
pub struct GaugeJumps {
    /// `Delta s = s(before) - s(after)`, the median over the gauges.
    pub delta_s: f64,
    /// `Delta v = v(after) - v(before)`, the median over the gauges.
    pub delta_v: f64,
    /// The change of the left-going characteristic variable `w- = s + rho C v` at the gauges,
    /// `w-(after) - w-(before) = rho C Delta v - Delta s` (per gauge, then the median): what
    /// makes `Delta v` differ from `Delta s / (rho C)` (see [`gauge_jumps`]).
    pub delta_w_minus: f64,
    /// `Delta w-` as the characteristics of the state `before` predict it, with no plastic
    /// flow and no other wave (see [`gauge_jumps`]): the median over the gauges.
    pub delta_w_minus_predicted: f64,
    /// The number of gauges.
    pub gauges: usize,
}

/// The jumps across the unloading front as gauges at the particles `y_range.0 <= y <=
/// y_range.1` record them between the snapshots `before` and `after`, taking only the gauges
/// the front (`arrivals`, e.g. [`FrontArrivals::at`] the primary threshold) reaches between the
/// two times. `rho_c` is the impedance `rho C`. `None` without a gauge.
///
/// Along the characteristics of Eqs. 3.13 and 3.16 (`rho v_t = s_y`, `s_t = mu (v_y - A s)`),
/// `w+ = s - rho C v` is carried at `+C` and `w- = s + rho C v` at `-C`, both with the source
/// `-mu A s`. A front running towards `+y` is a jump in `w+` alone, so at a gauge
/// `rho C Delta v - Delta s = Delta w-`: zero for a lone front in a uniform state at rest; here
/// the state ahead is neither uniform nor at rest (the band took up velocity before the
/// collapse, so outside it `v` runs ahead of `y`), and the left-going characteristics sweep
/// that state's `w-` gradient past the gauge, plus the plastic source of the material that
/// still flows ahead of the front. [`GaugeJumps::delta_w_minus`] measures that residual.
///
/// [`GaugeJumps::delta_w_minus_predicted`] checks that reading: the left-going characteristic
/// that reaches gauge `y_g` at `t_a` started at `t_b` from `y* = y_g + C (t_a - t_b)`, or, if
/// that lies beyond `y = 1`, was reflected there, where `v = v_1` is held, so that it carries
/// `w+(2 - y*) + 2 rho C v_1` of the state at `t_b`. Interpolated linearly in the snapshot
/// `before` (`material` gives `rho` and `C`).
pub fn gauge_jumps(
    before: &Snapshot,
    after: &Snapshot,
    arrivals: &[f64],
    y_range: (f64, f64),
    material: &super::Material,
) -> Option<GaugeJumps> {
    let c = material.wave_speed();
    let rho_c = material.rho * c;
    let idx: Vec<usize> = (0..before.y.len())
        .filter(|&i| {
            let y = before.y[i];
            let arrived = arrivals
                .get(i)
                .is_some_and(|&a| a > before.t && a < after.t);
            y >= y_range.0 && y <= y_range.1 && arrived
        })
        .collect();
    if idx.is_empty() {
        return None;
    }
    let med = |f: &dyn Fn(usize) -> f64| median(idx.iter().map(|&i| f(i)).collect());
    // The velocity where the gauges (particles) are.
    let (vb, va) = (
        before.velocity_on_particles(),
        after.velocity_on_particles(),
    );
    Some(GaugeJumps {
        delta_s: med(&|i| before.s[i] - after.s[i]),
        delta_v: med(&|i| va[i] - vb[i]),
        delta_w_minus: med(&|i| (after.s[i] + rho_c * va[i]) - (before.s[i] + rho_c * vb[i])),
        delta_w_minus_predicted: med(&|i| {
            let y_star = before.y[i] + c * (after.t - before.t);
            let y_last = *before.y.last().unwrap_or(&1.0);
            let arriving = if y_star <= y_last {
                before.interpolate(y_star, |k| before.s[k] + rho_c * vb[k])
            } else {
                let v1 = *vb.last().unwrap_or(&f64::NAN);
                before.interpolate(2.0 * y_last - y_star, |k| before.s[k] - rho_c * vb[k])
                    + 2.0 * rho_c * v1
            };
            arriving - (before.s[i] + rho_c * vb[i])
        }),
        gauges: idx.len(),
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

/// The RMS over the interior velocity points (the particles, or the staggered scheme's
/// velocity points) with `y <= y_max` of the odd-even component
/// `(v[i-1] - 2 v[i] + v[i+1]) / 4` of the velocity (a pure mode `c + (-1)^i A` gives `A`; a
/// smooth profile `|v''| Delta^2 / 4`): the measure of the schemes' comparison
/// (`crates/shear-band/docs/schemes.md`), with `run::CORE_Y` as `y_max`. `NaN` if no interior particle lies there.
pub fn odd_even_rms(snapshot: &Snapshot, y_max: f64) -> f64 {
    let (y, v) = (&snapshot.y_v, &snapshot.v);
    let d: Vec<f64> = (1..v.len().saturating_sub(1))
        .take_while(|&i| y[i] <= y_max)
        .map(|i| (v[i - 1] - 2.0 * v[i] + v[i + 1]) / 4.0)
        .collect();
    (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(y: Vec<f64>, s: Vec<f64>, theta: Vec<f64>) -> Snapshot {
        let n = y.len();
        Snapshot {
            t: 0.0,
            v: y.clone(),
            y_v: y.clone(),
            y,
            s,
            theta,
            psi: vec![0.0; n],
            gamma_p: vec![0.0; n],
            plastic_rate: vec![0.0; n],
            t_us: 0.0,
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

    /// A rate that falls linearly in time, `r(t) = -100 t`, crosses `-beta` at `t = beta / 100`
    /// exactly (linear interpolation is exact); a particle already below at the first record is
    /// marked `-inf`; arrivals `t = y / 2` give the speed 2.
    #[test]
    fn arrivals_interpolate_and_fit() {
        let mut fa = FrontArrivals::new(&[10.0, 30.0], 2);
        for k in 0..=10 {
            let t = 0.1 * k as f64;
            fa.record(t, &[-100.0 * t, -50.0]);
        }
        let a = fa.at(10.0).unwrap();
        assert!(
            (a[0] - 0.1).abs() < 1e-12 && a[1] == f64::NEG_INFINITY,
            "{a:?}"
        );
        assert!((fa.at(30.0).unwrap()[0] - 0.3).abs() < 1e-12);
        let mut line = FrontArrivals::new(&[1.0], 5);
        line.arrivals[0] = vec![0.0, 0.05, 0.1, 0.15, f64::NAN];
        let y = [0.0, 0.1, 0.2, 0.3, 0.4];
        let w = line.speed(&y, 1.0, (0.0, 1.0)).unwrap();
        assert!((w.speed - 2.0).abs() < 1e-12 && w.points.len() == 4);
    }

    /// A pure right-going front `s = 1 - f`, `v = f / (rho C)` with `f` rising from 0 to 1 at
    /// the gauges: `Delta s = 1`, `Delta v = 1 / (rho C)` and `Delta w- = 0` to round-off; a
    /// gauge the front has not reached is left out.
    #[test]
    fn gauge_jumps_of_a_pure_front() {
        let rc = 0.1;
        let y: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
        let mut before = snap(y.clone(), vec![1.0; 11], vec![0.0; 11]);
        before.v = vec![0.0; 11];
        let mut after = before.clone();
        after.t = 1.0;
        after.s = vec![0.0; 11];
        after.v = vec![1.0 / rc; 11];
        let mut arrivals = vec![0.5; 11];
        arrivals[3] = 2.0;
        let m = super::super::Material {
            rho: rc * rc / 240.3,
            mu: 240.3,
            ..super::super::Material::paper()
        };
        assert!((m.rho * m.wave_speed() - rc).abs() < 1e-15);
        let j = gauge_jumps(&before, &after, &arrivals, (0.25, 0.55), &m).unwrap();
        assert_eq!(j.gauges, 2);
        assert!((j.delta_s - 1.0).abs() < 1e-13 && (j.delta_v - 10.0).abs() < 1e-12);
        assert!(j.delta_w_minus.abs() < 1e-13, "{}", j.delta_w_minus);
        // Uniform state before: the arriving characteristic (reflected or not) carries the
        // same w- only if v(1) = 0 here, as v is: prediction 0.
        assert!(j.delta_w_minus_predicted.abs() < 1e-13);
    }

    /// `v = y + (-1)^i 0.5` on a uniform spacing: amplitude 0.5 exactly (the linear part has no
    /// second difference); `v = y` alone: 0 to round-off.
    #[test]
    fn odd_even_amplitude_of_a_pure_mode() {
        let y: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
        let mut sn = snap(y.clone(), vec![1.0; 21], vec![0.0; 21]);
        assert!(sn.odd_even_amplitude(1.0) < 1e-15);
        sn.v = y
            .iter()
            .enumerate()
            .map(|(i, &y)| y + if i % 2 == 0 { 0.5 } else { -0.5 })
            .collect();
        assert!((sn.odd_even_amplitude(1.0) - 0.5).abs() < 1e-14);
        assert_eq!(sn.odd_even_amplitude(0.0), 0.0);
    }

    /// Hat profiles `max(0, 1 - |y - c| / w)` of the plastic strain rate on a spacing of 0.01:
    /// linear interpolation is exact on each side, so the width at half height is `w` to
    /// round-off, mirrored at `y = 0` for the hat centred there, and the peak's particle and
    /// spacing are the grid's; a rate nowhere positive, or still above half at `y = 1`, has no
    /// peak.
    #[test]
    fn rate_peak_of_hat_profiles() {
        let y: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let mut sn = snap(y.clone(), vec![1.0; 101], vec![0.0; 101]);
        assert_eq!(sn.rate_peak(0.5), None);
        for (c, w, particle) in [(0.0, 0.1, 0), (0.3, 0.07, 30)] {
            sn.plastic_rate = y
                .iter()
                .map(|&y| (1.0 - (y - c).abs() / w).max(0.0))
                .collect();
            let p = sn.rate_peak(0.5).unwrap();
            assert_eq!(p.particle, particle);
            assert!((p.width - w).abs() < 1e-14, "{p:?}");
            assert!((p.spacing - 0.01).abs() < 1e-15 && (p.intervals() - 100.0 * w).abs() < 1e-11);
        }
        sn.plastic_rate = y.clone();
        assert_eq!(sn.rate_peak(0.5), None);
    }

    #[test]
    fn line_fit_is_exact_on_a_line() {
        let w = fit_line(vec![(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((w.speed - 2.0).abs() < 1e-14 && (w.y0 - 1.0).abs() < 1e-14 && w.rms < 1e-14);
    }
}
