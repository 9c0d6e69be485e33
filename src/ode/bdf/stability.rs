//! Stability limit detection: an order reduction when the Nordsieck vector `z_q` grows like an
//! oscillatory mode that BDF3-5 amplify near the imaginary axis (see the module documentation
//! of [`crate::ode`]).

use super::Bdf;
use crate::ode::OdeSystem;

/// Largest relative residual of the two-term recurrence fit for one dominant mode.
const STALD_RESID: f64 = 0.1;
/// Smallest `|R|^2` of a growing mode.
const STALD_RRCUT: f64 = 1.0;
/// Smallest rotation per step (radians) of an oscillatory mode.
const STALD_MIN_ANGLE: f64 = 0.45;

impl Bdf<dyn OdeSystem + '_> {
    /// Stability limit detection (see the module documentation). At orders `q >= 3` it keeps
    /// the last four vectors `z_q`; once `q + 5` steps have been taken at a constant step size and
    /// order, it fits the two-term recurrence `z_q(n+1) = a z_q(n) + b z_q(n-1)` (weighted least
    /// squares over all components and the last two steps). A mode `z_q(n) ~ Re(c R^n)` satisfies
    /// it with `a = 2 Re R`, `b = -|R|^2`. If the fit explains `z_q` (relative residual below
    /// `STALD_RESID`), the root is complex with a rotation above `STALD_MIN_ANGLE` per step (an
    /// oscillatory mode, which a smooth solution resolved by the step is not) and
    /// `|R|^2 > STALD_RRCUT` (it grows at a fixed step), the order is reduced by one.
    pub(super) fn stability_check(&mut self) {
        let q = self.st.q;
        let n = self.st.n;
        if !self.opts.stability_limit_detection
            || self.opts.fixed_order.is_some()
            || q < 3
            || n == 0
        {
            self.st.stald.clear();
            return;
        }
        if self.st.nscon <= 1 {
            self.st.stald.clear();
        }
        // The last four records are the last 4n values; older ones are dropped in batches.
        if self.st.stald.len() >= 8 * n {
            self.st.stald.drain(..self.st.stald.len() - 3 * n);
        }
        self.st.stald.extend_from_slice(&self.st.zn[q]);
        if self.st.qprime < q || self.st.nscon < q + 5 || self.st.stald.len() < 4 * n {
            return;
        }
        let base = self.st.stald.len() - 4 * n;
        let z = |k: usize, i: usize| self.st.stald[base + k * n + i];
        // Normal equations for (a, b): rows (z(k+1), z(k)) -> z(k+2), k = 0, 1, weighted.
        let (mut s11, mut s12, mut s22, mut r1, mut r2, mut yy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..2 {
            for i in 0..n {
                let w = self.st.ewt[i];
                let (x1, x2, y) = (z(k + 1, i) * w, z(k, i) * w, z(k + 2, i) * w);
                s11 += x1 * x1;
                s12 += x1 * x2;
                s22 += x2 * x2;
                r1 += x1 * y;
                r2 += x2 * y;
                yy += y * y;
            }
        }
        let det = s11 * s22 - s12 * s12;
        if det.is_nan() || det <= 1e-12 * s11 * s22 || yy == 0.0 {
            return;
        }
        let a = (r1 * s22 - r2 * s12) / det;
        let b = (s11 * r2 - s12 * r1) / det;
        // Residual of the fit: yy - (a r1 + b r2) for least squares.
        let res = (yy - a * r1 - b * r2).max(0.0);
        let rr = -b;
        if res > STALD_RESID * STALD_RESID * yy || rr <= STALD_RRCUT {
            return;
        }
        let cos = a / (2.0 * rr.sqrt());
        if cos.abs() >= 1.0 || cos.acos() < STALD_MIN_ANGLE {
            return;
        }
        self.st.qprime = q - 1;
        self.st.hprime = self.st.h;
        self.st.eta = 1.0;
        self.st.nscon = 0;
        self.st.stats.stability_order_reductions += 1;
        self.st.stald.clear();
    }
}
