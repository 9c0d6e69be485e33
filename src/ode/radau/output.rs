//! Dense output (the collocation polynomial of the last step), output times, events and
//! restarts of [`Radau`], through the path both integrators share ([`crate::ode::advance`]).

use super::tableau::{C1M1, C2M1};
use super::Radau;
use super::RadauState;
use crate::ode::advance::{self, Stepper};
use crate::ode::{Advance, OdeError, OdeSystem};

impl Stepper for Radau<dyn OdeSystem + '_> {
    fn n(&self) -> usize {
        self.st.n
    }
    fn t(&self) -> f64 {
        self.st.t
    }
    fn last_step(&self) -> f64 {
        self.st.h_old
    }
    fn stepped(&self) -> bool {
        self.st.h_old != 0.0
    }
    fn y_now(&self) -> &[f64] {
        &self.st.y
    }
    /// The collocation polynomial `y + s (c1 + (s - c2 + 1)(c2' + (s - c1 + 1) c3'))`,
    /// `s = (t - t_n) / h_old` (RADAU5's `CONTR5`).
    fn dense(&self, t: f64, out: &mut [f64]) {
        let (n, h) = (self.st.n, self.st.h_old);
        if h == 0.0 {
            out.copy_from_slice(&self.st.y);
            return;
        }
        let s = (t - self.st.t) / h;
        let c = &self.st.cont;
        for i in 0..n {
            out[i] =
                self.st.y[i] + s * (c[i] + (s - C2M1) * (c[n + i] + (s - C1M1) * c[2 * n + i]));
        }
    }
    advance::stepper_plumbing!(Radau);
}

impl Radau<dyn OdeSystem + '_> {
    /// [`Radau::interpolate`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn interpolate_dyn(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        advance::interpolate(self, t, out)
    }

    /// [`Radau::advance_to`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn advance_to_dyn(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        advance::advance_to(self, t_out)
    }

    /// [`Radau::step`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn step_dyn(&mut self) -> Result<f64, OdeError> {
        self.ensure_started(None)?;
        self.step_inner()?;
        Ok(self.st.t)
    }

    /// [`Radau::reset`] (compiled once: see [`Radau::erased_mut`]).
    pub(super) fn reset_dyn(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        advance::check_reset(self, t, y)?;
        let mut st = RadauState::initial(t, y, self.st.jac.len(), self.st.g_prev.len());
        st.stats = std::mem::take(&mut self.st.stats);
        self.st = st;
        self.set_ewt();
        Ok(())
    }
}
