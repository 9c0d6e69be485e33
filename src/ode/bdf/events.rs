//! Event location: sign changes of the event functions `g_k(t, y)` over the last step, found by
//! the Illinois method on the Nordsieck interpolant.

use super::Bdf;
use crate::ode::events::locate_first_root;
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
        Ok(())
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
        let best = locate_first_root(t_g, &g_prev, tn, &g_new, tol, &mut |t, g| {
            self.eval_events(t, g)
        });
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
}
