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
        if !newton {
            self.st.crate_ = 1.0;
        }
        loop {
            self.work.ycur.copy_from_slice(&self.st.zn[0]);
            Self::eval_rhs(
                &mut self.sys,
                &mut self.st.stats,
                self.st.t,
                &self.work.ycur,
                &mut self.work.ftemp,
            )?;
            if call_setup {
                self.lsetup(convfail)?;
            }
            self.st.acor.fill(0.0);
            // The rate estimate of earlier steps is not trusted for a first iterate.
            self.st.crate_ = 1.0;
            match self.iterate(newton) {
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
    /// `||δ_m|| min(1, c) <= tq_4`, failed after `max_newton_iters` or on divergence.
    fn iterate(&mut self, newton: bool) -> Result<(), Failure> {
        let mut delp = 0.0;
        let mut m = 0;
        let maxcor = self.opts.max_newton_iters;
        loop {
            self.st.stats.newton_iters += 1;
            // tempv = γ f - (rl1 z_1 + acor)  (Newton residual, or new acor for functional).
            let (g, rl1) = (self.st.gamma, self.st.rl1);
            let del;
            if newton {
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
                del = wrms(&self.work.tempv, &self.st.ewt);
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
            } else {
                let it = self
                    .work
                    .tempv
                    .iter_mut()
                    .zip(&self.work.ftemp)
                    .zip(&self.st.zn[1])
                    .zip(self.st.acor.iter_mut());
                for ((((t, f), z1), ac), (y, z0)) in
                    it.zip(self.work.ycur.iter_mut().zip(&self.st.zn[0]))
                {
                    let a = g * f - rl1 * z1;
                    *t = a - *ac;
                    *ac = a;
                    *y = z0 + a;
                }
                del = wrms(&self.work.tempv, &self.st.ewt);
            }
            if m > 0 {
                self.st.crate_ = (CRDOWN * self.st.crate_).max(del / delp);
            }
            let dcon = del * self.st.crate_.min(1.0) / self.st.tq[4];
            if dcon <= 1.0 {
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
            Self::eval_rhs(
                &mut self.sys,
                &mut self.st.stats,
                self.st.t,
                &self.work.ycur,
                &mut self.work.ftemp,
            )?;
        }
    }
}
