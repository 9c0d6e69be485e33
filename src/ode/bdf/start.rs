//! The start of the integration: the initial step size and the first Nordsieck row
//! `z_1 = h f(t0, y0)` (or known derivatives for a start at full order).

use super::newton::Failure;
use super::Bdf;
use crate::ode::{wrms, OdeError, OdeSystem, UROUND};

/// Bound on the relative change of any component over the initial step (`cvUpperBoundH0`).
const HUB_FACTOR: f64 = 0.1;

impl Bdf<dyn OdeSystem + '_> {
    /// Initial step and `z_1` (CVODE's `cvHin` with the upper bound of `cvUpperBoundH0`).
    pub(super) fn ensure_started(&mut self, t_out: Option<f64>) -> Result<(), OdeError> {
        if self.st.started {
            return Ok(());
        }
        let n = self.st.n;
        let t0 = self.st.t;
        let y0 = self.st.zn[0].clone();
        if self.opts.common.check_jacobian && self.st.stats.steps == 0 {
            let opts = crate::ode::JacobianCheckOptions::default();
            let report = crate::ode::check_jacobian(&mut self.sys, t0, &y0, &opts)?;
            self.st.stats.rhs_calls += report.rhs_calls;
            if !report.is_ok() {
                return Err(OdeError::JacobianCheck {
                    t: t0,
                    report: Box::new(report),
                });
            }
        }
        let mut f0 = vec![0.0; n];
        Self::eval_rhs(&mut self.sys, &mut self.st.stats, t0, &y0, &mut f0).map_err(|e| {
            let (message, source) = match e {
                Failure::Refused(r) => (r.to_string(), Some(r)),
                Failure::NonFinite(c) => (format!("non-finite value in component {c:?}"), None),
                _ => ("failure".into(), None),
            };
            OdeError::InitialRhs {
                t: t0,
                message,
                source,
            }
        })?;
        let tend = match (t_out, self.opts.common.t_stop) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let mut h = if let Some(h) = self.opts.fixed_step {
            h
        } else if let Some(h) = self.opts.common.h0 {
            h
        } else {
            self.initial_step(t0, &y0, &f0, tend)
        };
        h = h.min(self.opts.common.h_max);
        if let Some(ts) = self.opts.common.t_stop
            && ts > t0
            && t0 + h > ts
        {
            h = ts - t0;
        }
        if h.is_nan() || h <= 0.0 {
            return Err(OdeError::bad(match self.opts.common.t_stop {
                Some(ts) if ts <= t0 => format!("no step possible: t_stop = {ts} equals t0"),
                _ => format!("zero initial step at t0 = {t0} (h0 = {h})"),
            }));
        }
        for (z, f) in self.st.zn[1].iter_mut().zip(&f0) {
            *z = h * f;
        }
        self.st.h = h;
        self.st.hprime = h;
        for t in self.st.tau.iter_mut() {
            *t = h;
        }
        self.st.started = true;
        Ok(())
    }

    /// CVODE's initial step estimate (`cvHin`): the step for which the local error of a first
    /// order step, estimated from a difference quotient of `f`, is about 1, within the upper bound
    /// `hub` (no component changes by more than `HUB_FACTOR` of itself) and `100 uround |t|`.
    fn initial_step(&mut self, t0: f64, y0: &[f64], f0: &[f64], tend: Option<f64>) -> f64 {
        let tdist = tend.map_or(f64::INFINITY, |te| (te - t0).abs());
        let tround = UROUND * t0.abs().max(tend.map_or(0.0, f64::abs));
        let hlb = 100.0 * tround;
        // Upper bound: no component changes by more than ~10 % of itself (plus atol).
        let mut hub_inv: f64 = 0.0;
        for i in 0..self.st.n {
            let denom = HUB_FACTOR * y0[i].abs() + self.atol[i];
            hub_inv = hub_inv.max(f0[i].abs() / denom);
        }
        let mut hub = HUB_FACTOR * tdist;
        if !hub.is_finite() || hub * hub_inv > 1.0 {
            hub = if hub_inv > 0.0 { 1.0 / hub_inv } else { hub };
        }
        if !hub.is_finite() {
            hub = 1.0;
        }
        let mut hg = (hlb * hub).sqrt();
        if hub < hlb || hg == 0.0 {
            return if hub < hlb {
                hub.max(hlb * 0.0 + f64::MIN_POSITIVE)
            } else {
                hub * 1e-6
            };
        }
        let mut hnew = hg;
        let mut y = vec![0.0; self.st.n];
        let mut f1 = vec![0.0; self.st.n];
        let mut ydd = vec![0.0; self.st.n];
        let mut count = 0;
        loop {
            count += 1;
            let mut ok = false;
            for _ in 0..4 {
                for i in 0..self.st.n {
                    y[i] = y0[i] + hg * f0[i];
                }
                if Self::eval_rhs(&mut self.sys, &mut self.st.stats, t0 + hg, &y, &mut f1).is_ok() {
                    ok = true;
                    break;
                }
                hg *= 0.2;
            }
            if !ok {
                break;
            }
            for i in 0..self.st.n {
                ydd[i] = (f1[i] - f0[i]) / hg;
            }
            let yddnrm = wrms(&ydd, &self.st.ewt);
            hnew = if yddnrm * hub * hub > 2.0 {
                (2.0 / yddnrm).sqrt()
            } else {
                (hg * hub).sqrt()
            };
            if count >= 4 {
                break;
            }
            let hrat = hnew / hg;
            if hrat > 0.5 && hrat < 2.0 {
                break;
            }
            if count >= 2 && hrat > 2.0 {
                hnew = hg;
                break;
            }
            hg = hnew;
        }
        (0.5 * hnew).clamp(hlb.max(f64::MIN_POSITIVE), hub)
    }

    /// [`Bdf::set_history_derivatives`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn set_history_derivatives_dyn(
        &mut self,
        derivs: &[Vec<f64>],
    ) -> Result<(), OdeError> {
        if self.st.nst > 0 {
            return Err(OdeError::bad(
                "set_history_derivatives only before the first step",
            ));
        }
        self.ensure_started(None)?;
        let h = self.st.h;
        let mut fact = 1.0;
        for j in 1..=self.st.q.min(derivs.len()) {
            if derivs[j - 1].len() != self.st.n {
                return Err(OdeError::bad("derivative of the wrong length"));
            }
            fact *= h / j as f64;
            for (z, d) in self.st.zn[j].iter_mut().zip(&derivs[j - 1]) {
                *z = fact * d;
            }
        }
        Ok(())
    }
}
