//! The step size and order for the next step, after a successful one.
//!
//! The step ratio for the current order is `η_q = 1 / ((6 E_q)^(1/(q+1)) + 1e-6)`. Once
//! `q + 1` steps have been taken at order `q`, the estimates of orders `q - 1` (from `z_q`,
//! safety factor 6) and `q + 1` (from the difference of successive corrections, safety factor
//! 10) are formed too and the order with the largest `η` is chosen. The step changes only if
//! `η >= 1.5`, at most by `etamax`, and never above `h_max`.

use super::step::{ADDON, BIAS2};
use super::Bdf;
use crate::ode::{wrms, OdeSystem};

/// Safety factor on the error estimate of order `q - 1` (CVODE's `BIAS1`).
const BIAS1: f64 = 6.0;
/// Safety factor on the error estimate of order `q + 1` (CVODE's `BIAS3`).
const BIAS3: f64 = 10.0;
/// Smallest step ratio worth a change (CVODE's `THRESH`).
const THRESH: f64 = 1.5;

impl Bdf<dyn OdeSystem + '_> {
    /// Chooses the step size and order for the next step from the accepted step's error
    /// estimate `dsm` (and, every `q + 1` steps, the estimates at orders `q - 1` and `q + 1`;
    /// CVODE's `cvPrepareNextStep`, `cvSetEta`, `cvChooseEta`).
    pub(super) fn prepare_next_step(&mut self, dsm: f64) {
        let q = self.st.q;
        let lq = (q + 1) as f64;
        if self.st.etamax == 1.0 {
            self.st.qwait = self.st.qwait.max(2);
            self.st.qprime = q;
            self.st.hprime = self.st.h;
            self.st.eta = 1.0;
            return;
        }
        let etaq = 1.0 / ((BIAS2 * dsm).powf(1.0 / lq) + ADDON);
        if self.st.qwait != 0 || self.opts.fixed_order.is_some() {
            self.st.eta = etaq;
            self.st.qprime = q;
            self.set_eta();
            return;
        }
        self.st.qwait = 2;
        // Order q - 1 from z_q.
        let mut etaqm1 = 0.0;
        if q > 1 {
            let ddn = wrms(&self.st.zn[q], &self.st.ewt) * self.st.tq[1];
            etaqm1 = 1.0 / ((BIAS1 * ddn).powf(1.0 / q as f64) + ADDON);
        }
        // Order q + 1 from the change in the correction.
        let mut etaqp1 = 0.0;
        if q != self.st.qmax && self.st.saved_tq5 != 0.0 {
            let cquot = (self.st.tq[5] / self.st.saved_tq5) * (self.st.h / self.st.tau[2]).powf(lq);
            let qmax = self.st.qmax;
            for i in 0..self.st.n {
                self.work.tempv[i] = self.st.acor[i] - cquot * self.st.zn[qmax][i];
            }
            let dup = wrms(&self.work.tempv, &self.st.ewt) * self.st.tq[3];
            etaqp1 = 1.0 / ((BIAS3 * dup).powf(1.0 / (lq + 1.0)) + ADDON);
        }
        // cvChooseEta
        let etam = etaqm1.max(etaq).max(etaqp1);
        if etam < THRESH {
            self.st.eta = 1.0;
            self.st.qprime = q;
        } else if etam == etaq {
            self.st.eta = etaq;
            self.st.qprime = q;
        } else if etam == etaqm1 {
            self.st.eta = etaqm1;
            self.st.qprime = q - 1;
        } else {
            self.st.eta = etaqp1;
            self.st.qprime = q + 1;
            let qmax = self.st.qmax;
            self.st.zn[qmax].copy_from_slice(&self.st.acor);
        }
        self.set_eta();
    }

    /// Applies the threshold and bounds to the step ratio `eta`: no change below `THRESH`, at
    /// most `etamax`, never above `h_max`.
    fn set_eta(&mut self) {
        if self.st.eta < THRESH {
            self.st.eta = 1.0;
            self.st.hprime = self.st.h;
        } else {
            self.st.eta = self.st.eta.min(self.st.etamax);
            self.st.eta /= (self.st.h.abs() * self.st.eta / self.opts.common.h_max).max(1.0);
            self.st.hprime = self.st.h * self.st.eta;
            if self.st.qprime < self.st.q {
                self.st.nscon = 0;
            }
        }
    }
}
