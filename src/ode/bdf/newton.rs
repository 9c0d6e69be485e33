//! The corrector: the modified Newton (or fixed-point) iteration for
//! `G(Δ) = Δ - γ f(t_n, y_n^(0) + Δ) + z_1^(0)/l_1 = 0`, with the Jacobian and the iteration
//! matrix `M = I - γ J` kept across steps (CVODE's `cvNls`, `cvLsSetup`).

use super::Bdf;
use crate::ode::{wrms, NewtonKind, OdeSystem, RhsError, Stats};

/// Factor by which the convergence rate estimate may fall per iteration (CVODE's `CRDOWN`).
const CRDOWN: f64 = 0.3;
/// Divergence: `||δ_m|| > RDIV ||δ_{m-1}||` (CVODE's `RDIV`).
const RDIV: f64 = 2.0;
/// Relative change of `γ` that triggers a refactorisation (CVODE's `DGMAX`).
const DGMAX: f64 = 0.3;
/// Relative change of `γ` below which a failure with a stale Jacobian re-evaluates it.
const DGMAX_J: f64 = 0.2;
/// Steps between refactorisations (CVODE's `MSBP`).
const MSBP: usize = 20;
/// The corrector's tolerance as a fraction of the error test's (CVODE's `NLSCOEF`).
pub(super) const NLSCOEF: f64 = 0.1;

/// Rate above which the convergence test uses the remaining error of a linearly converging
/// iteration, `c / (1 - c) ||δ_m||`, instead of CVODE's `min(1, c) ||δ_m||`.
const SLOW_RATE: f64 = 0.5;
/// A correction this far below the corrector's tolerance is accepted whatever the rate (it is
/// at the level of round-off, where the rate estimate is noise).
const ROUNDOFF_ACCEPT: f64 = 1e-4;

/// The factor on `||δ_m||` in the corrector's convergence test for the rate estimate `c`:
/// `c` (CVODE's) up to [`SLOW_RATE`], then `SLOW_RATE (c / (1 - c))`, the remaining error of an
/// iteration converging linearly at rate `c` (Hairer and Wanner's `θ/(1-θ)` test, scaled to be
/// continuous at `SLOW_RATE`), and no acceptance at `c >= 1`. A poor Jacobian (an incomplete
/// pattern, a wrong entry) shows as a rate near or above 1: the iteration then continues or
/// fails and the step is retried with a fresh Jacobian or a smaller step, instead of an
/// unconverged iterate being accepted (CVODE's `min(1, c)` accepts `||δ_m|| <= tol` at any rate).
fn slow_rate_factor(c: f64) -> f64 {
    if c <= SLOW_RATE {
        c
    } else if c < 1.0 {
        (SLOW_RATE * c / (1.0 - c)).max(c)
    } else {
        f64::INFINITY
    }
}

/// Why a corrector attempt failed.
#[derive(Clone, Debug)]
pub(super) enum Failure {
    /// The iteration did not converge.
    Diverged,
    /// The right-hand side (or the analytic Jacobian) refused the state.
    Refused(RhsError),
    /// The right-hand side returned a non-finite value.
    NonFinite(Option<usize>),
    /// The Jacobian has a non-finite entry `(row, column)`.
    NonFiniteJacobian {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        column: usize,
        /// Whether it came from the analytic Jacobian.
        analytic: bool,
    },
    /// The iteration matrix was singular.
    Singular(String),
}

/// What happened at the previous attempt of this step (CVODE's `nflag`).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum NFlag {
    FirstCall,
    PrevConvFail,
    PrevErrFail,
}

/// Why the iteration matrix is being set up again (CVODE's `convfail`).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum ConvFail {
    None,
    BadJ,
    Other,
}

impl Bdf<dyn OdeSystem + '_> {
    /// Evaluates the rhs into `out`, checking for non-finite values.
    pub(super) fn eval_rhs(
        sys: &mut dyn OdeSystem,
        stats: &mut Stats,
        t: f64,
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), Failure> {
        stats.rhs_calls += 1;
        sys.rhs(t, y, out).map_err(Failure::Refused)?;
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(Failure::NonFinite(Some(i)));
        }
        Ok(())
    }

    /// Jacobian evaluation (if needed) and factorisation of `M = I - γ J` (CVODE's `lsetup`).
    fn lsetup(&mut self, convfail: ConvFail) -> Result<(), Failure> {
        let dgamma = if self.st.gammap != 0.0 {
            (self.st.gamma / self.st.gammap - 1.0).abs()
        } else {
            1.0
        };
        let jbad = !self.st.jac_valid
            || self.st.nst == 0
            || self.st.nst >= self.st.nstlj + self.opts.jacobian_max_age
            || (convfail == ConvFail::BadJ && dgamma < DGMAX_J)
            || convfail == ConvFail::Other;
        if jbad {
            self.evaluate_jacobian()?;
        } else {
            self.st.jcur = false;
        }
        self.st.stats.factorizations += 1;
        // A finite-difference Jacobian on the system's pattern: check the first accepted
        // iterate with a fresh one (whether the pattern is complete), and once it was found
        // poor, with every matrix.
        self.st.verify = self.pattern_fd() && (self.st.jcur || self.st.poor_jacobian);
        self.st.nstlp = self.st.nst;
        self.st.gammap = self.st.gamma;
        self.st.gamrat = 1.0;
        self.st.crate_ = 1.0;
        self.st.factored = false;
        let m = self
            .matrix
            .as_mut()
            .expect("Newton has an iteration matrix");
        m.factor(self.st.gamma, &self.st.jac)
            .map_err(Failure::Singular)?;
        self.st.factored = true;
        Ok(())
    }

    /// Evaluates `J = df/dy` at the current iterate: the system's analytic Jacobian, or finite
    /// differences if it has none. A non-finite entry is a [`Failure::NonFiniteJacobian`].
    fn evaluate_jacobian(&mut self) -> Result<(), Failure> {
        self.st.stats.jac_evals += 1;
        self.st.nstlj = self.st.nst;
        self.st.jcur = true;
        self.st.jac_valid = false;
        let analytic = self
            .sys
            .jacobian(self.st.t, &self.work.ycur, &mut self.st.jac)
            .map_err(Failure::Refused)?;
        if !analytic {
            let fd = self
                .fd
                .as_mut()
                .expect("Newton has a finite-difference Jacobian");
            let calls = fd
                .evaluate(
                    &mut self.sys,
                    self.st.t,
                    &self.work.ycur,
                    &self.work.ftemp,
                    &self.st.ewt,
                    self.st.h,
                    &mut self.st.jac,
                )
                .map_err(Failure::Refused)?;
            self.st.stats.rhs_calls += calls;
            self.st.stats.rhs_calls_jacobian += calls;
        }
        if let Some(k) = self.st.jac.iter().position(|v| !v.is_finite()) {
            let n = self.st.n;
            let (row, column) = match self.matrix.as_ref().and_then(|m| m.pattern()) {
                Some(p) => (p.row_ptr().partition_point(|&r| r <= k) - 1, p.col_idx()[k]),
                None => (k / n, k % n),
            };
            return Err(Failure::NonFiniteJacobian {
                row,
                column,
                analytic,
            });
        }
        self.st.jac_valid = true;
        Ok(())
    }

    /// Solves the corrector equation; on success `acor` holds `y_n - y_n^(0)` and `acnrm` its
    /// norm (CVODE's `cvNls` with the Newton or functional iteration).
    pub(super) fn nls(&mut self, nflag: NFlag) -> Result<(), Failure> {
        let newton = self.opts.newton == NewtonKind::Modified;
        let mut convfail = if matches!(nflag, NFlag::FirstCall | NFlag::PrevErrFail) {
            ConvFail::None
        } else {
            ConvFail::Other
        };
        let mut call_setup = newton
            && (nflag != NFlag::FirstCall
                || self.st.nst == 0
                || !self.st.factored
                || self.st.nst >= self.st.nstlp + MSBP
                || (self.st.gamrat - 1.0).abs() > DGMAX);
        // The rate the last iteration ended with: above SLOW_RATE the matrix in use (a poor
        // Jacobian, an incomplete pattern) contracts slowly, and no first iterate is accepted
        // on its own norm until an iteration contracts well again.
        let slow_start =
            self.st.poor_jacobian && self.st.crate_ > SLOW_RATE && self.st.crate_ != 1.0;
        if !newton {
            self.st.crate_ = 1.0;
        }
        loop {
            self.work.ycur.copy_from_slice(&self.st.zn[0]);
            self.rhs_at_iterate()?;
            if call_setup {
                self.lsetup(convfail)?;
            }
            self.st.acor.fill(0.0);
            // The rate estimate of earlier steps is not trusted for a first iterate.
            self.st.crate_ = 1.0;
            match self.iterate(newton, slow_start) {
                Ok(()) => return Ok(()),
                Err(Failure::Diverged) if newton && !self.st.jcur => {
                    convfail = ConvFail::BadJ;
                    call_setup = true;
                }
                Err(Failure::Refused(_)) | Err(Failure::NonFinite(_))
                    if newton && !self.st.jcur =>
                {
                    // A stale Jacobian may have sent the iterate out of the domain.
                    convfail = ConvFail::BadJ;
                    call_setup = true;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The corrector iterations from `acor = 0`: modified Newton (`M δ = γ f - z_1/l_1 - acor`,
    /// scaled by `2 / (1 + γ/γ_old)` with a stale `γ`) or fixed-point; accepted when
    /// `||δ_m|| φ(c) <= tq_4` ([`slow_rate_factor`]), failed after `max_newton_iters` or on
    /// divergence.
    ///
    /// With a finite-difference Jacobian on the system's pattern, missing entries can make `M`
    /// poor. The first accepted iterate after each factorisation with a *fresh* Jacobian is
    /// checked with one more correction, which is not applied if it shrank by [`SLOW_RATE`] or
    /// more: with a complete pattern a fresh Jacobian contracts fast, the check passes and the
    /// iteration is CVODE's, step for step. A fresh Jacobian that contracts slowly marks the
    /// Jacobian as poor for the rest of the run (it is the pattern, not a stale matrix), and from
    /// then on the corrector is guarded: every factorisation is checked, and *strict* iterations
    /// (after an iteration that ended slowly, or when a check finds a slow mode) accept only
    /// from the third correction on, with `c` the largest ratio `||δ_m|| / ||δ_{m-1}||` of the
    /// attempt (a mode that contracts slowly can hide behind a fast one in the first ratio:
    /// ROBER on a diagonal pattern drifted to 8 % mass error through iterates accepted at a first
    /// ratio of 0.3). An analytic or dense finite-difference Jacobian keeps CVODE's test.
    fn iterate(&mut self, newton: bool, slow_start: bool) -> Result<(), Failure> {
        let mut guarded = self.st.poor_jacobian;
        let mut delp = 0.0;
        let mut m = 0;
        let maxcor = self.opts.max_newton_iters;
        let mut strict = slow_start;
        let mut max_ratio: f64 = 0.0;
        loop {
            self.st.stats.newton_iters += 1;
            let del = if newton {
                let del = self.newton_correction()?;
                self.apply_newton_correction();
                del
            } else {
                self.fixed_point_correction()
            };
            if m > 0 {
                self.st.crate_ = (CRDOWN * self.st.crate_).max(del / delp);
                max_ratio = max_ratio.max(del / delp);
            }
            // A first iterate has no rate estimate: it must pass on its own norm.
            let passes = if !guarded {
                // CVODE's test (with an exact or dense finite-difference Jacobian).
                del * self.st.crate_.min(1.0) / self.st.tq[4] <= 1.0
            } else if strict {
                m >= 2 && del * slow_rate_factor(max_ratio) <= self.st.tq[4]
            } else if m == 0 {
                del <= self.st.tq[4]
            } else {
                del * slow_rate_factor(self.st.crate_) <= self.st.tq[4]
            };
            if passes || (guarded && del <= ROUNDOFF_ACCEPT * self.st.tq[4]) {
                if newton && !strict && std::mem::take(&mut self.st.verify) {
                    // One more correction from the accepted iterate, not applied if it shrank.
                    self.rhs_at_iterate()?;
                    self.st.stats.newton_iters += 1;
                    let next = self.newton_correction()?;
                    if next > SLOW_RATE * del && next > ROUNDOFF_ACCEPT * self.st.tq[4] {
                        // δ_{m+1} applied; the loop goes on with δ_{m+2}, guarded.
                        self.apply_newton_correction();
                        self.st.poor_jacobian = true;
                        guarded = true;
                        strict = true;
                        max_ratio = max_ratio.max(next / del);
                        self.st.crate_ = max_ratio;
                        m += 2;
                        if m >= maxcor {
                            return Err(Failure::Diverged);
                        }
                        delp = next;
                        self.rhs_at_iterate()?;
                        continue;
                    }
                }
                if strict {
                    // Carried to the next step: a slow rate keeps it strict.
                    self.st.crate_ = max_ratio;
                }
                self.st.acnrm = if m == 0 {
                    del
                } else {
                    wrms(&self.st.acor, &self.st.ewt)
                };
                return Ok(());
            }
            m += 1;
            if m == maxcor || (m >= 2 && del > RDIV * delp) {
                return Err(Failure::Diverged);
            }
            delp = del;
            self.rhs_at_iterate()?;
        }
    }

    /// `f(t_n, y)` at the current iterate `y` (`ycur`) into `ftemp`.
    fn rhs_at_iterate(&mut self) -> Result<(), Failure> {
        Self::eval_rhs(
            &mut self.sys,
            &mut self.st.stats,
            self.st.t,
            &self.work.ycur,
            &mut self.work.ftemp,
        )
    }

    /// Whether the Jacobian is a finite difference on the system's pattern (the only kind whose
    /// pattern can be incomplete, which [`Self::iterate`] checks for). An analytic Jacobian or a
    /// dense finite-difference one gets CVODE's test.
    fn pattern_fd(&self) -> bool {
        self.matrix.as_ref().is_some_and(|m| m.pattern().is_some())
            && self.st.stats.rhs_calls_jacobian > 0
    }

    /// The Newton correction `δ = M^{-1} (γ f - (z_1/l_1 + acor))` (scaled by
    /// `2 / (1 + γ/γ_old)` with a stale `γ`) into `tempv`; returns its norm.
    fn newton_correction(&mut self) -> Result<f64, Failure> {
        let (g, rl1) = (self.st.gamma, self.st.rl1);
        for (((t, f), z), a) in self
            .work
            .tempv
            .iter_mut()
            .zip(&self.work.ftemp)
            .zip(&self.st.zn[1])
            .zip(&self.st.acor)
        {
            *t = g * f - (rl1 * z + a);
        }
        self.matrix
            .as_ref()
            .expect("iteration matrix")
            .solve(&mut self.work.tempv);
        if self.st.gamrat != 1.0 {
            let s = 2.0 / (1.0 + self.st.gamrat);
            for v in self.work.tempv.iter_mut() {
                *v *= s;
            }
        }
        if self.work.tempv.iter().any(|v| !v.is_finite()) {
            return Err(Failure::Diverged);
        }
        Ok(wrms(&self.work.tempv, &self.st.ewt))
    }

    /// `acor += δ`, `y = z_0 + acor`.
    fn apply_newton_correction(&mut self) {
        for (((a, t), y), z) in self
            .st
            .acor
            .iter_mut()
            .zip(&self.work.tempv)
            .zip(self.work.ycur.iter_mut())
            .zip(&self.st.zn[0])
        {
            *a += t;
            *y = z + *a;
        }
    }

    /// The fixed-point update `acor = γ f - z_1/l_1`, `y = z_0 + acor`; returns the norm of
    /// the change of `acor`.
    fn fixed_point_correction(&mut self) -> f64 {
        let (g, rl1) = (self.st.gamma, self.st.rl1);
        let it = self
            .work
            .tempv
            .iter_mut()
            .zip(&self.work.ftemp)
            .zip(&self.st.zn[1])
            .zip(self.st.acor.iter_mut());
        for ((((t, f), z1), ac), (y, z0)) in it.zip(self.work.ycur.iter_mut().zip(&self.st.zn[0])) {
            let a = g * f - rl1 * z1;
            *t = a - *ac;
            *ac = a;
            *y = z0 + a;
        }
        wrms(&self.work.tempv, &self.st.ewt)
    }
}
