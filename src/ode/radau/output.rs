//! Dense output (the collocation polynomial of the last step), output times and events for
//! [`Radau`], with the same semantics as [`Bdf::advance_to`](crate::ode::Bdf::advance_to).

use super::tableau::{C1M1, C2M1};
use super::Radau;
use super::RadauState;
use crate::ode::events::{check_finite, locate_first_root};
use crate::ode::EventRecord;
use crate::ode::{Advance, OdeError, OdeSystem, UROUND};

impl Radau<dyn OdeSystem + '_> {
    /// [`Radau::interpolate`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn interpolate_dyn(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        let n = self.st.n;
        if out.len() != n {
            return Err(OdeError::bad(format!(
                "output has {} components, the system {n}",
                out.len()
            )));
        }
        let h = self.st.h_old;
        let fuzz = 100.0 * UROUND * (self.st.t.abs() + h.abs());
        let tlo = self.st.t - h;
        if !(t >= tlo - fuzz && t <= self.st.t + fuzz) {
            return Err(OdeError::bad(format!(
                "t = {t} is outside the last step [{tlo}, {}]",
                self.st.t
            )));
        }
        if h == 0.0 {
            out.copy_from_slice(&self.st.y);
            return Ok(());
        }
        let s = (t - self.st.t) / h;
        let c = &self.st.cont;
        for i in 0..n {
            out[i] =
                self.st.y[i] + s * (c[i] + (s - C2M1) * (c[n + i] + (s - C1M1) * c[2 * n + i]));
        }
        Ok(())
    }

    /// Evaluates the event functions at `t` in the last step into `out`.
    fn eval_events(&mut self, t: f64, out: &mut Vec<f64>) -> Result<(), OdeError> {
        let mut y = vec![0.0; self.st.n];
        if t == self.st.t {
            y.copy_from_slice(&self.st.y);
        } else {
            self.interpolate_dyn(t, &mut y)?;
        }
        self.st.stats.event_evals += 1;
        out.resize(self.st.g_prev.len(), 0.0);
        self.sys.events(t, &y, out);
        check_finite(out, t)
    }

    /// [`Radau::advance_to`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn advance_to_dyn(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        if !t_out.is_finite() {
            return Err(OdeError::bad("t_out is not finite"));
        }
        let t_floor = (self.st.t - self.st.h_old).max(self.st.t_g);
        if t_out < t_floor {
            return Err(OdeError::bad(format!(
                "t_out = {t_out} is behind the solution: the integrator is at t = {}, and output \
                 times from {t_floor} on can be reached (integration goes forward only)",
                self.st.t
            )));
        }
        self.ensure_started(Some(t_out))?;
        let ne = self.st.g_prev.len();
        if ne > 0 && !self.st.events_initialized {
            let mut g = Vec::new();
            let t = self.st.t;
            self.eval_events(t, &mut g)?;
            self.events.apply_mask(&mut g);
            self.st.g_prev = g;
            self.st.t_g = t;
            self.st.events_initialized = true;
        }
        let t_end = self.opts.common.t_stop.map_or(t_out, |ts| ts.min(t_out));
        loop {
            if ne > 0 && self.st.t > self.st.t_g {
                let tn = self.st.t;
                let mut g_new = Vec::new();
                self.eval_events(tn, &mut g_new)?;
                let tol = 4.0 * UROUND * (tn.abs() + self.st.h_old.abs());
                let (t_g, g_prev) = (self.st.t_g, self.st.g_prev.clone());
                let kinds = std::mem::take(&mut self.events.kinds);
                let root = locate_first_root(t_g, &g_prev, tn, &g_new, tol, &kinds, &mut |t, g| {
                    self.eval_events(t, g)
                });
                self.events.kinds = kinds;
                match root? {
                    Some((index, t, g, rising)) if t <= t_end => {
                        self.st.g_prev = g;
                        self.st.t_g = t;
                        let mut y = vec![0.0; self.st.n];
                        self.interpolate_dyn(t, &mut y)?;
                        if !self.events.is_terminal(index) {
                            let record = EventRecord {
                                index,
                                t,
                                y,
                                rising,
                            };
                            self.events.log.push(record);
                            continue;
                        }
                        self.events.last = Some((index, t));
                        return Ok(Advance::Event {
                            index,
                            t,
                            y,
                            rising,
                        });
                    }
                    Some(_) => {
                        let mut y = vec![0.0; self.st.n];
                        self.interpolate_dyn(t_end, &mut y)?;
                        return Ok(Advance::Reached { t: t_end, y });
                    }
                    None => {
                        self.st.g_prev = g_new;
                        self.st.t_g = tn;
                    }
                }
            }
            if self.st.t >= t_end {
                let mut y = vec![0.0; self.st.n];
                self.interpolate_dyn(t_end, &mut y)?;
                return Ok(Advance::Reached { t: t_end, y });
            }
            self.step_inner()?;
        }
    }

    /// [`Radau::step`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn step_dyn(&mut self) -> Result<f64, OdeError> {
        self.ensure_started(None)?;
        self.step_inner()?;
        if self.st.events_initialized && self.st.t_g < self.st.t - self.st.h_old {
            let t = self.st.t - self.st.h_old;
            let mut g = Vec::new();
            self.eval_events(t, &mut g)?;
            self.st.g_prev = g;
            self.st.t_g = t;
        }
        Ok(self.st.t)
    }

    /// [`Radau::reset`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn reset_dyn(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        let n = self.st.n;
        if y.len() != n {
            return Err(OdeError::bad(format!(
                "reset: y has {} components, the system {n}",
                y.len()
            )));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(OdeError::bad(format!(
                "reset: y[{i}] = {} is not finite",
                y[i]
            )));
        }
        let h = self.st.h_old;
        let tlo = self.st.t - h;
        let fuzz = 100.0 * UROUND * (self.st.t.abs() + h.abs());
        if !(t >= tlo - fuzz && t <= self.st.t + fuzz) {
            return Err(OdeError::bad(format!(
                "reset at t = {t} outside the last step [{tlo}, {}]",
                self.st.t
            )));
        }
        if let Some(ts) = self.opts.common.t_stop
            && t > ts
        {
            return Err(OdeError::bad(format!(
                "reset at t = {t} after t_stop = {ts}"
            )));
        }
        let mut st = RadauState::initial(t, y, self.st.jac.len(), self.st.g_prev.len());
        st.stats = std::mem::take(&mut self.st.stats);
        self.st = st;
        self.set_ewt();
        self.events.restart_at(t);
        Ok(())
    }
}
