//! What a run reports as it goes ([`Progress`]) and the rate it advances at ([`RateMonitor`]):
//! steps per second, simulated time per wall second, the time left at that rate, and a
//! collapse of the rate (after localisation the step size can fall by orders of magnitude, and
//! a run to a late final time then takes hours).

use std::collections::VecDeque;

/// What the progress callback is told at every output time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// Simulated time, us.
    pub t_us: f64,
    /// The final time, us.
    pub t_end_us: f64,
    /// The stress at `y = 0`.
    pub s0: f64,
    /// Integrator steps so far.
    pub steps: usize,
    /// Wall-clock time since this session started, s.
    pub wall_s: f64,
}

/// The rates at one output time ([`RateMonitor::update`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Rate {
    /// Integrator steps per wall second over the recent window.
    pub steps_per_s: f64,
    /// Simulated microseconds per wall second over the recent window.
    pub us_per_s: f64,
    /// Simulated microseconds per step over the recent window.
    pub us_per_step: f64,
    /// Wall seconds to the final time at the current rate (`None` before a rate is known).
    pub eta_s: Option<f64>,
    /// `Some(factor)` the first time the simulated-time rate has fallen below
    /// [`RateMonitor::COLLAPSE`] of the best seen: by how much it fell.
    pub collapsed_by: Option<f64>,
}

/// Rates over a sliding window of wall time.
#[derive(Clone, Debug, Default)]
pub struct RateMonitor {
    samples: VecDeque<(f64, f64, usize)>,
    best_us_per_s: f64,
    warned: bool,
}

impl RateMonitor {
    /// The window the rates are measured over, wall seconds.
    pub const WINDOW_S: f64 = 2.0;
    /// A rate below this fraction of the best one is a collapse.
    pub const COLLAPSE: f64 = 0.01;

    /// No samples yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records the state at wall time `wall_s`, simulated time `t_us` after `steps` steps, and
    /// returns the rates toward `t_end_us`.
    pub fn update(&mut self, wall_s: f64, t_us: f64, steps: usize, t_end_us: f64) -> Rate {
        self.samples.push_back((wall_s, t_us, steps));
        while self.samples.len() > 2
            && self
                .samples
                .get(1)
                .is_some_and(|s| wall_s - s.0 >= Self::WINDOW_S)
        {
            self.samples.pop_front();
        }
        let (w0, t0, n0) = self.samples[0];
        let dw = wall_s - w0;
        let (dt, dn) = (t_us - t0, steps.saturating_sub(n0));
        let known = dw > 0.0 && dt > 0.0;
        let us_per_s = if known { dt / dw } else { f64::NAN };
        let mut collapsed_by = None;
        // A rate is trusted once it spans a good part of the window.
        if known && dw >= 0.5 * Self::WINDOW_S {
            self.best_us_per_s = self.best_us_per_s.max(us_per_s);
            if !self.warned && us_per_s < Self::COLLAPSE * self.best_us_per_s {
                self.warned = true;
                collapsed_by = Some(self.best_us_per_s / us_per_s);
            }
        }
        Rate {
            steps_per_s: if dw > 0.0 { dn as f64 / dw } else { f64::NAN },
            us_per_s,
            us_per_step: if dn > 0 { dt / dn as f64 } else { f64::NAN },
            eta_s: known.then(|| (t_end_us - t_us).max(0.0) / us_per_s),
            collapsed_by,
        }
    }
}
