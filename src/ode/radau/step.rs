//! One Radau IIA step: the simplified Newton iteration on the transformed stage increments,
//! the embedded error estimate, the step-size control and the recovery from failures
//! (RADAU5's `RADCOR`, `SLVRAD`, `ESTRAD`).

use super::tableau::{C1, C1M1, C1MC2, C2, C2M1, DD1, DD2, DD3, T, TI};
use super::Radau;
use crate::ode::{worst_components, wrms, OdeError, OdeSystem, RhsError, UROUND};

/// Safety factor of the step-size control.
const SAFE: f64 = 0.9;
/// Bounds of `h / h_new`: the step grows at most 8 times and shrinks at most 5 times.
const FACR: f64 = 1.0 / 8.0;
const FACL: f64 = 5.0;

/// Scratch vectors, overwritten before they are read within a step (not part of the state).
pub(super) struct Work {
    /// Stage increments `z_i` (also the stage right-hand sides during an iteration).
    z: [Vec<f64>; 3],
    /// Transformed increments `w = T^{-1} z`.
    w: [Vec<f64>; 3],
    /// A stage value `y + z_i`, and temporaries.
    ytmp: Vec<f64>,
    /// Error-estimate temporaries.
    e1: Vec<f64>,
    e2: Vec<f64>,
    /// Weights `1 / (atol'_i + rtol' |y_i|)`.
    pub(super) ewt: Vec<f64>,
}

impl Work {
    pub(super) fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            z: [v(), v(), v()],
            w: [v(), v(), v()],
            ytmp: v(),
            e1: v(),
            e2: v(),
            ewt: v(),
        }
    }
}

/// How a Newton iteration ended.
enum Newton {
    /// Converged after this many iterations.
    Converged(usize),
    /// Converging too slowly to finish in time: retry with the step scaled by this factor.
    Slow(f64),
    /// Diverged, or the right-hand side refused or was not finite: halve the step.
    Failed(Option<RhsError>, Option<usize>),
}

impl<S: OdeSystem + ?Sized> Radau<S> {
    /// Sets the error weights from the current solution.
    pub(super) fn set_ewt(&mut self) {
        for ((w, y), a) in self.work.ewt.iter_mut().zip(&self.st.y).zip(&self.atol) {
            *w = 1.0 / (a + self.rtol * y.abs());
        }
    }
}

impl Radau<dyn OdeSystem + '_> {
    /// Evaluates `f(t, y)` at the start and chooses the first step (`h0`, or
    /// `0.01 ||y|| / ||f||` in the error weights' norm, at most `1e-3` of the span to `t_out`).
    pub(super) fn ensure_started(&mut self, t_out: Option<f64>) -> Result<(), OdeError> {
        if self.st.started {
            return Ok(());
        }
        let t0 = self.st.t;
        if self.opts.common.check_jacobian && self.st.stats.steps == 0 {
            let opts = crate::ode::JacobianCheckOptions::default();
            let report = crate::ode::check_jacobian(&mut self.sys, t0, &self.st.y, &opts)?;
            self.st.stats.rhs_calls += report.rhs_calls;
            if !report.is_ok() {
                return Err(OdeError::JacobianCheck {
                    t: t0,
                    report: Box::new(report),
                });
            }
        }
        self.st.stats.rhs_calls += 1;
        let r = self.sys.rhs(t0, &self.st.y, &mut self.st.f0);
        if let Err(e) = r {
            return Err(OdeError::InitialRhs {
                t: t0,
                message: e.to_string(),
                source: Some(e),
            });
        }
        if let Some(i) = self.st.f0.iter().position(|v| !v.is_finite()) {
            return Err(OdeError::InitialRhs {
                t: t0,
                message: format!("component {i} is not finite"),
                source: None,
            });
        }
        self.set_ewt();
        let span = self
            .opts
            .common
            .t_stop
            .or(t_out)
            .map_or(f64::INFINITY, |te| (te - t0).abs());
        let h = match self.opts.common.h0 {
            Some(h) => h,
            None => {
                let d0 = wrms(&self.st.y, &self.work.ewt);
                let d1 = wrms(&self.st.f0, &self.work.ewt);
                let h = if d0 < 1e-5 || d1 < 1e-5 {
                    1e-6
                } else {
                    0.01 * d0 / d1
                };
                if span.is_finite() && span > 0.0 {
                    h.min(1e-3 * span)
                } else {
                    h
                }
            }
        };
        self.st.h = h.min(self.opts.common.h_max);
        if span > 0.0 {
            self.st.h = self.st.h.min(span);
        }
        self.st.started = true;
        Ok(())
    }

    /// Takes one step (with as many attempts as needed).
    pub(super) fn step_inner(&mut self) -> Result<(), OdeError> {
        let mut failures = 0usize;
        let mut error_failures = 0usize;
        // The last Newton failure that a refused or non-finite right-hand side caused.
        let mut last_rhs_failure: Option<(Option<RhsError>, Option<usize>)> = None;
        loop {
            if self.st.stats.steps >= self.opts.common.max_steps {
                return Err(OdeError::TooManySteps {
                    t: self.st.t,
                    h: self.st.h,
                    order: 5,
                    max_steps: self.opts.common.max_steps,
                    worst: Vec::new(),
                });
            }
            if let Some(ts) = self.opts.common.t_stop
                && self.st.t + 1.0001 * self.st.h >= ts
            {
                self.st.h = ts - self.st.t;
            }
            let h = self.st.h;
            if h.is_nan() || h <= 0.0 || h < 10.0 * UROUND * self.st.t.abs() {
                if let Some((refused, component)) = last_rhs_failure {
                    return Err(self.failure_error(h, refused, component));
                }
                return Err(OdeError::StepSizeUnderflow {
                    t: self.st.t,
                    h,
                    order: 5,
                    worst: self.worst(),
                });
            }
            if failures + error_failures >= self.opts.max_failures {
                if error_failures <= failures
                    && let Some((refused, component)) = last_rhs_failure
                {
                    return Err(self.failure_error(h, refused, component));
                }
                return Err(if error_failures > failures {
                    OdeError::ErrorTestFailures {
                        t: self.st.t,
                        h,
                        order: 5,
                        worst: self.worst(),
                        failures: error_failures,
                    }
                } else {
                    OdeError::ConvergenceFailures {
                        t: self.st.t,
                        h,
                        order: 5,
                        worst: self.worst(),
                        failures,
                    }
                });
            }
            if !self.st.jac_valid {
                self.evaluate_jacobian()?;
            }
            let hf = self.st.h_factored;
            if (hf == 0.0 || ((h / hf) - 1.0).abs() > self.opts.refactor_ratio)
                && let Err(m) = self.factor(h)
            {
                failures += 1;
                if failures >= 5 {
                    return Err(self.linear_error(m));
                }
                self.retry(0.5);
                continue;
            }
            match self.newton(h) {
                Newton::Converged(newt) => {
                    let err = self.error_estimate(h);
                    if self.finish(h, err, newt)? {
                        return Ok(());
                    }
                    error_failures += 1;
                }
                Newton::Slow(hhfac) => {
                    self.st.stats.newton_conv_failures += 1;
                    failures += 1;
                    self.retry(hhfac);
                }
                Newton::Failed(refused, component) => {
                    self.st.stats.newton_conv_failures += 1;
                    failures += 1;
                    if failures >= self.opts.max_failures {
                        return Err(self.failure_error(h, refused, component));
                    }
                    if refused.is_some() || component.is_some() {
                        last_rhs_failure = Some((refused, component));
                    }
                    self.retry(0.5);
                }
            }
        }
    }

    /// A failed attempt: the step scaled by `factor`, the Jacobian re-evaluated unless it is
    /// the current one.
    fn retry(&mut self, factor: f64) {
        self.st.h *= factor;
        self.st.reject = true;
        if !self.st.jac_current {
            self.st.jac_valid = false;
        }
    }

    /// The error behind repeated Newton failures.
    fn failure_error(
        &self,
        h: f64,
        refused: Option<RhsError>,
        component: Option<usize>,
    ) -> OdeError {
        let (t, worst) = (self.st.t, self.worst());
        match refused {
            Some(e) => OdeError::RhsRefused {
                t,
                h,
                order: 5,
                component: e.component,
                message: e.message.clone(),
                worst,
                source: Box::new(e),
            },
            None if component.is_some() => OdeError::NonFiniteRhs {
                t,
                h,
                order: 5,
                component,
                worst,
            },
            None => OdeError::ConvergenceFailures {
                t,
                h,
                order: 5,
                worst,
                failures: self.opts.max_failures,
            },
        }
    }

    /// The components with the largest weighted last stage increment.
    fn worst(&self) -> Vec<usize> {
        worst_components(&self.work.z[2], &self.work.ewt)
    }

    /// The Jacobian at `(t, y)`: analytic, or finite differences around `f0`.
    fn evaluate_jacobian(&mut self) -> Result<(), OdeError> {
        let (t, h) = (self.st.t, self.st.h);
        self.st.stats.jac_evals += 1;
        let bad = |e: RhsError| OdeError::RhsRefused {
            t,
            h,
            order: 5,
            component: e.component,
            message: e.message.clone(),
            worst: Vec::new(),
            source: Box::new(e),
        };
        let analytic = self
            .sys
            .jacobian(t, &self.st.y, &mut self.st.jac)
            .map_err(bad)?;
        if !analytic {
            let calls = self
                .fd
                .evaluate(
                    &mut self.sys,
                    t,
                    &self.st.y,
                    &self.st.f0,
                    &self.work.ewt,
                    h,
                    &mut self.st.jac,
                )
                .map_err(bad)?;
            self.st.stats.rhs_calls += calls;
            self.st.stats.rhs_calls_jacobian += calls;
        }
        if let Some(k) = self.st.jac.iter().position(|v| !v.is_finite()) {
            let n = self.st.n;
            let (row, column) = match &self.jac_pattern {
                Some(p) => (p.row_ptr().partition_point(|&r| r <= k) - 1, p.col_idx()[k]),
                None => (k / n, k % n),
            };
            return Err(OdeError::NonFiniteJacobian {
                t,
                h,
                order: 5,
                row,
                column,
                analytic,
                worst: Vec::new(),
            });
        }
        self.st.jac_valid = true;
        self.st.jac_current = true;
        self.st.h_factored = 0.0;
        Ok(())
    }

    /// The starting values: zero at the first step, otherwise the last step's collocation
    /// polynomial extrapolated to the new nodes; `w = T^{-1} z`.
    fn starting_values(&mut self, h: f64) {
        let n = self.st.n;
        let Work { z, w, .. } = &mut self.work;
        if self.st.first || self.st.h_old == 0.0 {
            for k in 0..3 {
                z[k].fill(0.0);
                w[k].fill(0.0);
            }
            return;
        }
        let c3q = h / self.st.h_old;
        let cq = [C1 * c3q, C2 * c3q, c3q];
        let cont = &self.st.cont;
        for i in 0..n {
            let (a1, a2, a3) = (cont[i], cont[n + i], cont[2 * n + i]);
            let mut zi = [0.0; 3];
            for k in 0..3 {
                zi[k] = cq[k] * (a1 + (cq[k] - C2M1) * (a2 + (cq[k] - C1M1) * a3));
                z[k][i] = zi[k];
            }
            for k in 0..3 {
                w[k][i] = TI[k][0] * zi[0] + TI[k][1] * zi[1] + TI[k][2] * zi[2];
            }
        }
    }

    /// The simplified Newton iteration for the stage increments of a step of size `h`.
    fn newton(&mut self, h: f64) -> Newton {
        let n = self.st.n;
        let nit = self.opts.max_newton_iters;
        let (g, al, be) = self.eig;
        let (fac1, alphn, betan) = (g / h, al / h, be / h);
        self.starting_values(h);
        self.st.faccon = self.st.faccon.max(UROUND).powf(0.8);
        self.st.theta = self.opts.jacobian_rate;
        let (mut dynold, mut thqold) = (0.0, 0.0);
        let mut newt = 0;
        let t = self.st.t;
        let c = [C1, C2, 1.0];
        loop {
            if newt >= nit {
                return Newton::Failed(None, None);
            }
            // Stage right-hand sides into z.
            for k in 0..3 {
                for ((yt, y), z) in self
                    .work
                    .ytmp
                    .iter_mut()
                    .zip(&self.st.y)
                    .zip(&self.work.z[k])
                {
                    *yt = y + z;
                }
                self.st.stats.rhs_calls += 1;
                if let Err(e) = self
                    .sys
                    .rhs(t + c[k] * h, &self.work.ytmp, &mut self.work.z[k])
                {
                    return Newton::Failed(Some(e), None);
                }
                if let Some(i) = self.work.z[k].iter().position(|v| !v.is_finite()) {
                    return Newton::Failed(None, Some(i));
                }
            }
            newt += 1;
            self.st.stats.newton_iters += 1;
            let Work { z, w, ewt, .. } = &mut self.work;
            let [z1, z2, z3] = z;
            for i in 0..n {
                let (a1, a2, a3) = (z1[i], z2[i], z3[i]);
                let (s2, s3) = (-w[1][i], -w[2][i]);
                z1[i] = TI[0][0] * a1 + TI[0][1] * a2 + TI[0][2] * a3 - w[0][i] * fac1;
                let b2 = TI[1][0] * a1 + TI[1][1] * a2 + TI[1][2] * a3;
                let b3 = TI[2][0] * a1 + TI[2][1] * a2 + TI[2][2] * a3;
                z2[i] = b2 + s2 * alphn - s3 * betan;
                z3[i] = b3 + s3 * alphn + s2 * betan;
            }
            // (γ̂/h_f I - J) x = r  <=>  (I - (h_f/γ̂) J) x = (h_f/γ̂) r, with the factors of h_f.
            let gr = self.st.h_factored / g;
            for v in z1.iter_mut() {
                *v *= gr;
            }
            self.mats.solve_newton(z1, z2, z3);
            if z1
                .iter()
                .chain(z2.iter())
                .chain(z3.iter())
                .any(|v| !v.is_finite())
            {
                return Newton::Failed(None, None);
            }
            let ew = &*ewt;
            let sq: f64 = (0..n)
                .map(|i| {
                    let e = ew[i] * ew[i];
                    (z1[i] * z1[i] + z2[i] * z2[i] + z3[i] * z3[i]) * e
                })
                .sum();
            let dyno = (sq / (3 * n).max(1) as f64).sqrt();
            if newt > 1 && newt < nit {
                let thq = dyno / dynold;
                self.st.theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                let theta = self.st.theta;
                if theta < 0.99 {
                    self.st.faccon = theta / (1.0 - theta);
                    let dyth =
                        self.st.faccon * dyno * theta.powi((nit - 1 - newt) as i32) / self.fnewt;
                    if dyth >= 1.0 {
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        let e = -1.0 / (4.0 + nit as f64 - 1.0 - newt as f64);
                        return Newton::Slow(0.8 * qnewt.powf(e));
                    }
                } else {
                    return Newton::Failed(None, None);
                }
            }
            dynold = dyno.max(UROUND);
            for i in 0..n {
                let (f1, f2, f3) = (w[0][i] + z1[i], w[1][i] + z2[i], w[2][i] + z3[i]);
                w[0][i] = f1;
                w[1][i] = f2;
                w[2][i] = f3;
                z1[i] = T[0][0] * f1 + T[0][1] * f2 + T[0][2] * f3;
                z2[i] = T[1][0] * f1 + T[1][1] * f2 + T[1][2] * f3;
                z3[i] = T[2][0] * f1 + T[2][1] * f2;
            }
            if self.st.faccon * dyno <= self.fnewt {
                return Newton::Converged(newt);
            }
        }
    }

    /// The embedded error estimate (RADAU5's `ESTRAD`) in the weighted RMS norm.
    fn error_estimate(&mut self, h: f64) -> f64 {
        let (g, _, _) = self.eig;
        let gr = self.st.h_factored / g;
        let (hee1, hee2, hee3) = (DD1 / h, DD2 / h, DD3 / h);
        let Work { z, e1, e2, ewt, .. } = &mut self.work;
        for i in 0..self.st.n {
            e2[i] = hee1 * z[0][i] + hee2 * z[1][i] + hee3 * z[2][i];
            e1[i] = gr * (e2[i] + self.st.f0[i]);
        }
        self.mats.solve_real(e1);
        let mut err = wrms(e1, ewt).max(1e-10);
        if err >= 1.0 && (self.st.first || self.st.reject) {
            let Work {
                ytmp, e1, e2, ewt, ..
            } = &mut self.work;
            for ((yt, y), e) in ytmp.iter_mut().zip(&self.st.y).zip(e1.iter()) {
                *yt = y + e;
            }
            self.st.stats.rhs_calls += 1;
            if self.sys.rhs(self.st.t, ytmp, e1).is_err() || e1.iter().any(|v| !v.is_finite()) {
                return err;
            }
            for (a, b) in e1.iter_mut().zip(e2.iter()) {
                *a = gr * (*a + b);
            }
            self.mats.solve_real(e1);
            err = wrms(e1, ewt).max(1e-10);
        }
        err
    }

    /// Accepts the step of size `h` with error `err` after `newt` Newton iterations (returns
    /// `true`), or rejects it and sets the retry's step size (returns `false`).
    fn finish(&mut self, h: f64, err: f64, newt: usize) -> Result<bool, OdeError> {
        let nit = self.opts.max_newton_iters as f64;
        let fac = SAFE.min(SAFE * (1.0 + 2.0 * nit) / (newt as f64 + 2.0 * nit));
        let mut quot = (err.powf(0.25) / fac).clamp(FACR, FACL);
        let mut hnew = h / quot;
        if err >= 1.0 {
            self.st.stats.rejected_steps += 1;
            self.st.reject = true;
            self.st.h = if self.st.first { 0.1 * h } else { hnew };
            if !self.st.jac_current {
                self.st.jac_valid = false;
            }
            return Ok(false);
        }
        // Accepted.
        self.st.first = false;
        self.st.stats.steps += 1;
        self.st.stats.order_counts[5] += 1;
        if self.st.stats.steps > 1 {
            let facgus = ((self.st.h_acc / h) * (err * err / self.st.err_acc).powf(0.25) / SAFE)
                .clamp(FACR, FACL);
            quot = quot.max(facgus);
            hnew = h / quot;
        }
        self.st.h_acc = h;
        self.st.err_acc = err.max(1e-2);
        self.st.h_old = h;
        self.st.t += h;
        let n = self.st.n;
        let z = &self.work.z;
        for i in 0..n {
            let (z1, z2, z3) = (z[0][i], z[1][i], z[2][i]);
            self.st.y[i] += z3;
            let c1 = (z2 - z3) / C2M1;
            let ak = (z1 - z2) / C1MC2;
            let acont3 = (ak - z1 / C1) / C2;
            let c2 = (ak - c1) / C1M1;
            self.st.cont[i] = c1;
            self.st.cont[n + i] = c2;
            self.st.cont[2 * n + i] = c2 - acont3;
        }
        self.set_ewt();
        self.st.stats.rhs_calls += 1;
        if let Err(e) = self.sys.rhs(self.st.t, &self.st.y, &mut self.st.f0) {
            return Err(self.failure_error(h, Some(e), None));
        }
        if let Some(i) = self.st.f0.iter().position(|v| !v.is_finite()) {
            return Err(self.failure_error(h, None, Some(i)));
        }
        hnew = hnew.min(self.opts.common.h_max);
        if self.st.reject {
            hnew = hnew.min(h);
        }
        self.st.reject = false;
        self.st.jac_current = false;
        let qt = hnew / h;
        let keep_jac = self.st.theta <= self.opts.jacobian_rate;
        if !(keep_jac && qt >= 1.0 && qt <= self.opts.keep_step_ratio) {
            self.st.h = hnew;
        }
        if !keep_jac {
            self.st.jac_valid = false;
        }
        Ok(true)
    }
}
