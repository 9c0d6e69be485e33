//! Dense output, output times, events and restarts of [`Bdf`]: the Nordsieck polynomial of the
//! last step and the shared path of both integrators ([`crate::ode::advance`]).

use super::{Bdf, BdfState};
use crate::ode::advance::{self, Stepper};
use crate::ode::{OdeError, OdeSystem};

impl Stepper for Bdf<dyn OdeSystem + '_> {
    fn n(&self) -> usize {
        self.st.n
    }
    fn t(&self) -> f64 {
        self.st.t
    }
    fn last_step(&self) -> f64 {
        self.st.hu
    }
    fn stepped(&self) -> bool {
        self.st.nst > 0
    }
    fn y_now(&self) -> &[f64] {
        &self.st.zn[0]
    }
    /// The Nordsieck polynomial `sum_j z_j s^j`, `s = (t - t_n) / h`.
    fn dense(&self, t: f64, out: &mut [f64]) {
        if self.st.nst == 0 || !self.st.started {
            out.copy_from_slice(&self.st.zn[0]);
            return;
        }
        let s = (t - self.st.t) / self.st.h;
        out.copy_from_slice(&self.st.zn[self.st.q]);
        for j in (0..self.st.q).rev() {
            for (o, z) in out.iter_mut().zip(&self.st.zn[j]) {
                *o = *o * s + z;
            }
        }
    }
    advance::stepper_plumbing!(Bdf);
}

impl Bdf<dyn OdeSystem + '_> {
    /// [`Bdf::interpolate`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn interpolate_dyn(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        advance::interpolate(self, t, out)
    }

    /// [`Bdf::advance_to`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn advance_to_dyn(&mut self, t_out: f64) -> Result<crate::ode::Advance, OdeError> {
        advance::advance_to(self, t_out)
    }

    /// [`Bdf::reset`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn reset_dyn(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        advance::check_reset(self, t, y)?;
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
        Ok(())
    }
}
