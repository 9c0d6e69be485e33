//! Event location: sign changes of the event functions `g_k(t, y)` over the last step, found by
//! the Illinois method on the Nordsieck interpolant.

use super::Bdf;
use super::BdfState;
use crate::ode::events::{check_finite, locate_first_root};
use crate::ode::{OdeError, OdeSystem, UROUND};

impl Bdf<dyn OdeSystem + '_> {
    /// Evaluates the event functions at `t` in the last step into `out`.
    pub(super) fn eval_events(&mut self, t: f64, out: &mut Vec<f64>) -> Result<(), OdeError> {
        let mut y = vec![0.0; self.st.n];
        if t == self.st.t {
            y.copy_from_slice(&self.st.zn[0]);
        } else {
            self.interpolate_dyn(t, &mut y)?;
        }
        self.st.stats.event_evals += 1;
        out.resize(self.st.g_prev.len(), 0.0);
        self.sys.events(t, &y, out);
        check_finite(out, t)
    }

    /// Locates the earliest sign change of the event functions in `(t_g, t]`, by the Illinois
    /// method on the interpolant. Returns `(index, t_right, g_at_t_right, rising)`.
    #[allow(clippy::type_complexity)]
    pub(super) fn find_event(&mut self) -> Result<Option<(usize, f64, Vec<f64>, bool)>, OdeError> {
        let ne = self.st.g_prev.len();
        if ne == 0 || self.st.t <= self.st.t_g {
            return Ok(None);
        }
        let mut g_new = std::mem::take(&mut self.work.g_tmp);
        let tn = self.st.t;
        self.eval_events(tn, &mut g_new)?;
        let tol = 4.0 * UROUND * (tn.abs() + self.st.hu.abs());
        let (t_g, g_prev) = (self.st.t_g, self.st.g_prev.clone());
        let kinds = std::mem::take(&mut self.events.kinds);
        let best = locate_first_root(t_g, &g_prev, tn, &g_new, tol, &kinds, &mut |t, g| {
            self.eval_events(t, g)
        });
        self.events.kinds = kinds;
        self.work.g_tmp = g_new;
        best
    }

    /// Brings the event functions' reference values `g_prev` at `t_g` up to date before a search:
    /// evaluated at the start on the first call, or at the beginning of the last step if steps
    /// were taken by [`Self::step`] since.
    pub(super) fn sync_events(&mut self) -> Result<(), OdeError> {
        if self.st.g_prev.is_empty() {
            return Ok(());
        }
        if !self.st.events_initialized {
            let mut g = Vec::new();
            let t = self.st.t;
            self.eval_events(t, &mut g)?;
            self.events.apply_mask(&mut g);
            self.st.g_prev = g;
            self.st.t_g = t;
            self.st.events_initialized = true;
        } else if self.st.nst > 0 && self.st.t_g < self.st.t - self.st.hu {
            // Steps taken by step(): restart the search at the beginning of the last step.
            let t = self.st.t - self.st.hu;
            let mut g = Vec::new();
            self.eval_events(t, &mut g)?;
            self.st.g_prev = g;
            self.st.t_g = t;
        }
        Ok(())
    }

    /// [`Bdf::reset`] (compiled once: see [`Bdf::erased_mut`]).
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
        let tlo = self.st.t - self.st.hu;
        let fuzz = 100.0 * UROUND * (self.st.t.abs() + self.st.hu.abs());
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
        let q = self.opts.fixed_order.unwrap_or(1);
        let mut st = BdfState::initial(
            t,
            y,
            self.st.qmax,
            q,
            self.st.jac.len(),
            self.st.g_prev.len(),
        );
        if self.opts.fixed_order.is_some() {
            st.hold_order();
        }
        st.stats = std::mem::take(&mut self.st.stats);
        self.st = st;
        self.set_ewt();
        self.events.restart_at(t);
        Ok(())
    }
}
