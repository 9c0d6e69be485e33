//! One step: the step-size and order change decided after the last step, the landing on
//! `t_stop`, the attempts (predict, solve the corrector, local error test) and the recovery from
//! a failed attempt (CVODE's `cvStep`, `cvHandleNFlag`, `cvDoErrorTest`).
//!
//! The local error test passes if `tq_2 ||Δ|| <= 1` in the weighted RMS norm. After an
//! error-test failure the step is retried with `η = max(0.1, 1/((6 E)^(1/(q+1)) + 1e-6))` (at
//! most 0.2 after two failures); after three the order is reduced, at order 1 the history is
//! rebuilt from `f`. A corrector failure retries with `h/4`.

use super::newton::{Failure, NFlag};
use super::Bdf;
use crate::ode::{OdeError, OdeSystem, UROUND};

/// Added to the step ratio's denominator (CVODE's `ADDON`).
pub(super) const ADDON: f64 = 1e-6;
/// Safety factor on the error estimate of the current order (CVODE's `BIAS2`).
pub(super) const BIAS2: f64 = 6.0;
/// Smallest step ratio after an error-test failure (CVODE's `ETAMIN`).
const ETAMIN: f64 = 0.1;
/// Largest step ratio after `SMALL_NEF` error-test failures (CVODE's `ETAMXF`).
const ETAMXF: f64 = 0.2;
/// Largest step ratio after the first step (CVODE's `ETAMX1`).
pub(super) const ETAMX1: f64 = 10000.0;
/// Largest step ratio after later steps (CVODE's `ETAMX2`).
const ETAMX2: f64 = 10.0;
/// Step ratio after a corrector failure (CVODE's `ETACF`).
const ETACF: f64 = 0.25;
/// Error-test failures before the order is reduced (CVODE's `MXNEF1`).
const MXNEF1: usize = 3;
/// Error-test failures after which the step ratio is at most `ETAMXF` (CVODE's `SMALL_NEF`).
const SMALL_NEF: usize = 2;
/// Steps to wait before an order change after the history was rebuilt (CVODE's `LONG_WAIT`).
pub(super) const LONG_WAIT: usize = 10;

/// The failures so far at the step being attempted.
struct Attempts {
    /// The time at the start of the step.
    saved_t: f64,
    /// Error-test failures.
    nef: usize,
    /// Corrector failures.
    ncf: usize,
    /// What the last attempt ended with.
    nflag: NFlag,
    /// The last corrector failure.
    last_failure: Option<Failure>,
}

impl Bdf<dyn OdeSystem + '_> {
    /// [`Bdf::step`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn step_dyn(&mut self) -> Result<(), OdeError> {
        self.ensure_started(None)?;
        self.step_inner()
    }

    /// One step from a started integrator.
    pub(super) fn step_inner(&mut self) -> Result<(), OdeError> {
        if self.st.stats.steps >= self.opts.common.max_steps {
            return Err(OdeError::TooManySteps {
                t: self.st.t,
                h: self.h(),
                order: self.st.q,
                max_steps: self.opts.common.max_steps,
                worst: self.st.worst(),
            });
        }
        if let Some(ts) = self.opts.common.t_stop
            && self.st.t >= ts
        {
            return Err(OdeError::bad(format!(
                "the integrator is at t_stop = {ts}: cannot step past it"
            )));
        }
        let fixed = self.opts.fixed_step.is_some();
        if self.st.nst > 0 && !fixed {
            self.apply_selection();
        }
        let lands_on_stop = self.land_on_stop();
        let dsm = self.attempt(lands_on_stop, fixed)?;
        self.st.complete_step(self.opts.fixed_order.is_some());
        if !fixed {
            self.prepare_next_step(dsm);
            self.stability_check();
        } else {
            self.st.hprime = self.st.h;
            self.st.qprime = self.st.q;
        }
        self.st.etamax = ETAMX2;
        self.set_ewt();
        Ok(())
    }

    /// Changes the order and step size to those chosen after the last step.
    fn apply_selection(&mut self) {
        let st = &mut self.st;
        if st.qprime != st.q {
            st.adjust_order(st.qprime as isize - st.q as isize);
            st.q = st.qprime;
            st.qwait = st.q + 1;
            st.stald.clear();
        }
        if st.hprime != st.h {
            st.eta = st.hprime / st.h;
            st.rescale();
        }
    }

    /// Shortens (or stretches, within round-off) the step to land on `t_stop` if it would pass
    /// it; returns whether it lands there.
    fn land_on_stop(&mut self) -> bool {
        let Some(ts) = self.opts.common.t_stop else {
            return false;
        };
        let st = &mut self.st;
        if st.t + st.h >= ts
            || (ts - st.t - st.h).abs() <= 100.0 * UROUND * ts.abs().max(st.t.abs())
        {
            st.eta = (ts - st.t) / st.h;
            if st.eta != 1.0 {
                st.rescale();
            }
            return true;
        }
        false
    }

    /// Attempts the step until the corrector converges and the error test passes (or `fixed`
    /// step sizes are used); returns the error estimate `dsm = tq_2 ||Δ||` of the accepted step.
    fn attempt(&mut self, mut lands_on_stop: bool, fixed: bool) -> Result<f64, OdeError> {
        let mut a = Attempts {
            saved_t: self.st.t,
            nef: 0,
            ncf: 0,
            nflag: NFlag::FirstCall,
            last_failure: None,
        };
        let mut first_attempt = true;
        loop {
            if !(first_attempt && lands_on_stop) {
                self.check_step_size(&a)?;
            }
            first_attempt = false;
            self.st.predict();
            if lands_on_stop && let Some(ts) = self.opts.common.t_stop {
                self.st.t = ts;
            }
            self.st.set_coeffs();
            if let Err(f) = self.nls(a.nflag) {
                lands_on_stop = false;
                self.corrector_failed(f, fixed, &mut a)?;
                continue;
            }
            let dsm = self.st.acnrm * self.st.tq[2];
            if fixed || dsm <= 1.0 {
                return Ok(dsm);
            }
            lands_on_stop = false;
            self.error_test_failed(dsm, &mut a)?;
        }
    }

    /// The step size must stay above `h_min` and `10 uround |t|`; below, the last corrector
    /// failure (if the right-hand side or the Jacobian caused it) or an underflow is reported.
    fn check_step_size(&self, a: &Attempts) -> Result<(), OdeError> {
        let habs = self.st.h.abs();
        if habs < self.opts.h_min || habs < 10.0 * UROUND * self.st.t.abs() || habs == 0.0 {
            return Err(match a.last_failure.as_ref() {
                Some(
                    f @ (Failure::NonFinite(_)
                    | Failure::Refused(_)
                    | Failure::NonFiniteJacobian { .. }),
                ) => self.failure_error(f, a.ncf),
                _ => OdeError::StepSizeUnderflow {
                    t: self.st.t,
                    h: self.st.h,
                    order: self.st.q,
                    worst: self.st.worst(),
                },
            });
        }
        Ok(())
    }

    /// After a corrector failure: back to the start of the step and retry with `h/4`, or an
    /// error after `max_convergence_failures` (at once with fixed steps or at `h_min`).
    fn corrector_failed(
        &mut self,
        f: Failure,
        fixed: bool,
        a: &mut Attempts,
    ) -> Result<(), OdeError> {
        self.st.restore(a.saved_t);
        a.ncf += 1;
        self.st.stats.newton_conv_failures += 1;
        self.st.etamax = 1.0;
        if fixed
            || a.ncf >= self.opts.max_convergence_failures
            || self.st.h.abs() <= self.opts.h_min * (1.0 + 1e-12)
        {
            return Err(self.failure_error(&f, a.ncf));
        }
        a.last_failure = Some(f);
        self.st.eta = ETACF.max(self.opts.h_min / self.st.h.abs());
        self.st.rescale();
        a.nflag = NFlag::PrevConvFail;
        self.st.stald.clear();
        Ok(())
    }

    /// After an error-test failure with estimate `dsm`: back to the start of the step and retry
    /// smaller, at a lower order after `MXNEF1` failures, from a history rebuilt from `f` at
    /// order 1 (or a fixed order); an error after `max_error_test_failures`.
    fn error_test_failed(&mut self, dsm: f64, a: &mut Attempts) -> Result<(), OdeError> {
        a.nef += 1;
        self.st.stats.rejected_steps += 1;
        self.st.restore(a.saved_t);
        self.st.etamax = 1.0;
        self.st.stald.clear();
        if a.nef >= self.opts.max_error_test_failures {
            return Err(OdeError::ErrorTestFailures {
                t: self.st.t,
                h: self.st.h,
                order: self.st.q,
                worst: self.st.worst(),
                failures: a.nef,
            });
        }
        a.nflag = NFlag::PrevErrFail;
        let h_min_ratio = self.opts.h_min / self.st.h.abs();
        let st = &mut self.st;
        if a.nef <= MXNEF1 {
            let lq = (st.q + 1) as f64;
            let mut eta = 1.0 / ((BIAS2 * dsm).powf(1.0 / lq) + ADDON);
            eta = ETAMIN.max(eta.max(h_min_ratio));
            if a.nef >= SMALL_NEF {
                eta = eta.min(ETAMXF);
            }
            st.eta = eta;
            st.rescale();
            return Ok(());
        }
        if st.q > 1 && self.opts.fixed_order.is_none() {
            st.eta = ETAMIN.max(h_min_ratio);
            st.adjust_order(-1);
            st.q -= 1;
            st.qwait = st.q + 1;
            st.rescale();
            return Ok(());
        }
        // At order 1 (or a fixed order): reload the history from f.
        st.eta = ETAMIN.max(h_min_ratio);
        st.h *= st.eta;
        st.hprime = st.h;
        st.qwait = LONG_WAIT;
        st.nscon = 0;
        let y0 = st.zn[0].clone();
        if let Err(f) = Self::eval_rhs(
            &mut self.sys,
            &mut st.stats,
            st.t,
            &y0,
            &mut self.work.tempv,
        ) {
            return Err(self.failure_error(&f, a.ncf));
        }
        self.st.reload_from_f(&self.work.tempv);
        Ok(())
    }

    /// The error reported for a corrector failure `f` after `failures` of them at one step.
    fn failure_error(&self, f: &Failure, failures: usize) -> OdeError {
        let (t, h, order, worst) = (self.st.t, self.st.h, self.st.q, self.st.worst());
        match f {
            Failure::Diverged => OdeError::ConvergenceFailures {
                t,
                h,
                order,
                worst,
                failures,
            },
            Failure::Refused(e) => OdeError::RhsRefused {
                t,
                h,
                order,
                component: e.component,
                message: e.message.clone(),
                worst,
                source: Box::new(e.clone()),
            },
            Failure::NonFinite(c) => OdeError::NonFiniteRhs {
                t,
                h,
                order,
                component: *c,
                worst,
            },
            &Failure::NonFiniteJacobian {
                row,
                column,
                analytic,
            } => OdeError::NonFiniteJacobian {
                t,
                h,
                order,
                row,
                column,
                analytic,
                worst,
            },
            Failure::Singular(m) => OdeError::LinearSolver {
                t,
                h,
                order,
                message: m.clone(),
                worst,
            },
        }
    }
}
