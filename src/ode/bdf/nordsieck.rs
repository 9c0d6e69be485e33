//! The Nordsieck array's operations: rescaling to a new step size, prediction and its undoing,
//! the coefficients `l` and `tq` of the fixed-leading-coefficient BDF for the step history,
//! the correction of an accepted step and the order changes (CVODE's `cvRescale`, `cvPredict`,
//! `cvRestore`, `cvSetBDF`/`cvSetTqBDF`, `cvCompleteStep` and `cvAdjustOrder`).

use super::newton::NLSCOEF;
use super::state::BdfState;
use super::step::LONG_WAIT;

impl BdfState {
    /// Scales the Nordsieck array to the step `eta h`: `z_j <- eta^j z_j`.
    pub(super) fn rescale(&mut self) {
        let mut factor = self.eta;
        for j in 1..=self.q {
            for z in self.zn[j].iter_mut() {
                *z *= factor;
            }
            factor *= self.eta;
        }
        self.h *= self.eta;
        self.hprime = self.h;
        self.nscon = 0;
    }

    /// Advances `t` by `h` and predicts `z <- z P` (the Pascal triangle: `z_0^(0)` is the
    /// Taylor polynomial at `t + h`).
    pub(super) fn predict(&mut self) {
        self.t += self.h;
        let q = self.q;
        for k in 1..=q {
            for j in (k..=q).rev() {
                let (lo, hi) = self.zn.split_at_mut(j);
                for (a, b) in lo[j - 1].iter_mut().zip(&hi[0]) {
                    *a += b;
                }
            }
        }
    }

    /// Undoes [`Self::predict`] after a failed attempt, back to `saved_t`.
    pub(super) fn restore(&mut self, saved_t: f64) {
        self.t = saved_t;
        let q = self.q;
        for k in 1..=q {
            for j in (k..=q).rev() {
                let (lo, hi) = self.zn.split_at_mut(j);
                for (a, b) in lo[j - 1].iter_mut().zip(&hi[0]) {
                    *a -= b;
                }
            }
        }
    }

    /// `l` and `tq` of the fixed-leading-coefficient BDF for the current step history
    /// (CVODE's `cvSetBDF` and `cvSetTqBDF`).
    pub(super) fn set_coeffs(&mut self) {
        let q = self.q;
        let h = self.h;
        let l = &mut self.l;
        for v in l.iter_mut() {
            *v = 0.0;
        }
        l[0] = 1.0;
        l[1] = 1.0;
        let mut xi_inv = 1.0;
        let mut xistar_inv = 1.0;
        let mut alpha0 = -1.0;
        let mut alpha0_hat = -1.0;
        let mut hsum = h;
        if q > 1 {
            for j in 2..q {
                hsum += self.tau[j - 1];
                xi_inv = h / hsum;
                alpha0 -= 1.0 / j as f64;
                for i in (1..=j).rev() {
                    l[i] += l[i - 1] * xi_inv;
                }
            }
            alpha0 -= 1.0 / q as f64;
            xistar_inv = -l[1] - alpha0;
            hsum += self.tau[q - 1];
            xi_inv = h / hsum;
            alpha0_hat = -l[1] - xi_inv;
            for i in (1..=q).rev() {
                l[i] += l[i - 1] * xistar_inv;
            }
        }
        // Error-test constants.
        let qf = q as f64;
        let a1 = 1.0 - alpha0_hat + alpha0;
        let a2 = 1.0 + qf * a1;
        self.tq[2] = (a1 / (alpha0 * a2)).abs();
        self.tq[5] = (a2 * xistar_inv / (l[q] * xi_inv)).abs();
        if self.qwait == 1 {
            if q > 1 {
                let c = xistar_inv / l[q];
                let a3 = alpha0 + 1.0 / qf;
                let a4 = alpha0_hat + xi_inv;
                let cpinv = (1.0 - a4 + a3) / a3;
                self.tq[1] = (c * cpinv).abs();
            } else {
                self.tq[1] = 1.0;
            }
            hsum += self.tau[q];
            let xi_inv = h / hsum;
            let a5 = alpha0 - 1.0 / (qf + 1.0);
            let a6 = alpha0_hat - xi_inv;
            let cppinv = (1.0 - a6 + a5) / a2;
            self.tq[3] = (cppinv / (xi_inv * (qf + 2.0) * a5)).abs();
        }
        self.tq[4] = NLSCOEF / self.tq[2];
        self.rl1 = 1.0 / self.l[1];
        self.gamma = self.h * self.rl1;
        if self.nst == 0 && !self.factored {
            self.gammap = self.gamma;
        }
        self.gamrat = if self.gammap != 0.0 {
            self.gamma / self.gammap
        } else {
            1.0
        };
    }

    /// Changes the order by `+1` or `-1`, adjusting the Nordsieck array (`cvAdjustOrder`).
    pub(super) fn adjust_order(&mut self, deltaq: isize) {
        if deltaq == 1 {
            self.increase_order();
        } else if deltaq == -1 && self.q > 2 {
            self.decrease_order();
        }
    }

    /// Adds `z_{q+1}` for order `q + 1` from the saved correction in `z_qmax`, so that the
    /// history stays that of the variable-step formula (`cvIncreaseBDF`).
    fn increase_order(&mut self) {
        let q = self.q;
        for v in self.l.iter_mut() {
            *v = 0.0;
        }
        self.l[2] = 1.0;
        let mut alpha1 = 1.0;
        let mut prod = 1.0;
        let mut xiold = 1.0;
        let mut alpha0 = -1.0;
        let mut hsum = self.h;
        if q > 1 {
            for j in 1..q {
                hsum += self.tau[j + 1];
                let xi = hsum / self.h;
                prod *= xi;
                alpha0 -= 1.0 / (j + 1) as f64;
                alpha1 += 1.0 / xi;
                for i in (2..=j + 2).rev() {
                    self.l[i] = self.l[i] * xiold + self.l[i - 1];
                }
                xiold = xi;
            }
        }
        let a1 = (-alpha0 - alpha1) / prod;
        let lq = q + 1;
        let qmax = self.qmax;
        if lq != qmax {
            let (lo, hi) = self.zn.split_at_mut(qmax);
            lo[lq].copy_from_slice(&hi[0]);
        }
        for z in self.zn[lq].iter_mut() {
            *z *= a1;
        }
        for j in 2..=q {
            let lj = self.l[j];
            let (lo, hi) = self.zn.split_at_mut(lq);
            for (a, b) in lo[j].iter_mut().zip(&hi[0]) {
                *a += lj * b;
            }
        }
    }

    /// Drops `z_q` for order `q - 1`, adjusting the lower rows (`cvDecreaseBDF`).
    fn decrease_order(&mut self) {
        let q = self.q;
        for v in self.l.iter_mut() {
            *v = 0.0;
        }
        self.l[2] = 1.0;
        let mut hsum = 0.0;
        for j in 1..=q - 2 {
            hsum += self.tau[j];
            let xi = hsum / self.h;
            for i in (2..=j + 2).rev() {
                self.l[i] = self.l[i] * xi + self.l[i - 1];
            }
        }
        for j in 2..q {
            let lj = self.l[j];
            let (lo, hi) = self.zn.split_at_mut(q);
            for (a, b) in lo[j].iter_mut().zip(&hi[0]) {
                *a -= lj * b;
            }
        }
    }

    /// Completes an accepted step: corrects `z <- z + Δ l`, shifts the step-size history and
    /// counts the step; when an order increase is to be considered next, saves `Δ` in
    /// `z_qmax` (`fixed_order`: never).
    pub(super) fn complete_step(&mut self, fixed_order: bool) {
        self.nst += 1;
        self.nscon += 1;
        self.hu = self.h;
        let q = self.q;
        for i in (2..=q).rev() {
            self.tau[i] = self.tau[i - 1];
        }
        if q == 1 && self.nst > 1 {
            self.tau[2] = self.tau[1];
        }
        self.tau[1] = self.h;
        for j in 0..=q {
            let lj = self.l[j];
            for (z, a) in self.zn[j].iter_mut().zip(&self.acor) {
                *z += lj * a;
            }
        }
        if fixed_order {
            self.qwait = LONG_WAIT;
        } else {
            self.qwait = self.qwait.saturating_sub(1);
            if self.qwait == 1 && q != self.qmax {
                let qmax = self.qmax;
                self.zn[qmax].copy_from_slice(&self.acor);
                self.saved_tq5 = self.tq[5];
            }
        }
        self.stats.steps += 1;
        self.stats.order_counts[q] += 1;
    }

    /// Rebuilds the history at order `q` from `f = f(t, z_0)` after repeated error-test
    /// failures: `z_1 = h f`, `z_j = 0` for `j >= 2`.
    pub(super) fn reload_from_f(&mut self, f: &[f64]) {
        for j in 2..=self.q {
            self.zn[j].fill(0.0);
        }
        for i in 0..self.n {
            self.zn[1][i] = self.h * f[i];
        }
    }
}
