//! The integrator's state: everything that evolves from step to step, in one `Clone` type
//! ([`BdfState`]) that is also the snapshot a run is continued from, and the work counters
//! ([`Stats`]).

use super::step::{ETAMX1, LONG_WAIT};
use crate::ode::{worst_components, OdeError};

/// The complete evolving state of a [`Bdf`](super::Bdf) integrator: the Nordsieck array, the step
/// size and order with their history, the corrector's coefficients, the Newton iteration's
/// bookkeeping and Jacobian, the error weights, the stability-limit and event histories, and the
/// counters. [`Bdf::snapshot`](super::Bdf::snapshot) returns it and
/// [`Bdf::from_snapshot`](super::Bdf::from_snapshot) continues from it bit for bit as the
/// uninterrupted run would (with the same options and system); the names follow CVODE.
///
/// Layout: `zn[j]` is row `j` of the Nordsieck array, `z_j = h^j y^(j) / j!`, for
/// `j = 0..=qmax`, each of length `n`; `tau` the last step sizes (`tau[1]` the latest); `jac`
/// the Jacobian values in use (pattern order, or `n*n` row-major), `factored` whether
/// `I - gammap * jac` was factorised (it is refactorised on restore, which reproduces the same
/// factors). Its fields are private: it is stored through the `serde` feature, with which it
/// is `Serialize` and `Deserialize`, every `f64` as the `u64` of its bit pattern, so that any format (JSON text included) restores it bit for
/// bit, NaN and infinities included. Restoring it with other tolerances or another maximum
/// order is refused ([`Bdf::from_snapshot`](super::Bdf::from_snapshot)).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BdfState {
    /// Number of unknowns.
    pub(crate) n: usize,
    /// Maximum order (`fixed_order` or `max_order`).
    pub(crate) qmax: usize,
    /// Current time.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) t: f64,
    /// Step size the Nordsieck array is scaled to.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) h: f64,
    /// Step size for the next step.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) hprime: f64,
    /// Last successful step size.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) hu: f64,
    /// Last step-size ratio.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) eta: f64,
    /// Bound on the next step-size ratio.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) etamax: f64,
    /// Current order.
    pub(crate) q: usize,
    /// Order for the next step.
    pub(crate) qprime: usize,
    /// Steps to wait before considering an order change.
    pub(crate) qwait: usize,
    /// Nordsieck array: `zn[j]` is `z_j`, `j = 0..=qmax`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) zn: Vec<Vec<f64>>,
    /// Last step sizes, `tau[1]` the latest (`qmax + 2` entries).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) tau: Vec<f64>,
    /// Error-test constants `tq[1..=5]` (`tq[0]` unused).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) tq: [f64; 6],
    /// Coefficients of the corrector polynomial (`qmax + 1` entries).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) l: Vec<f64>,
    /// `tq[5]` saved for the order-increase estimate.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) saved_tq5: f64,
    /// `h / l_1` of the current step.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) gamma: f64,
    /// `gamma` at the last factorisation.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) gammap: f64,
    /// `gamma / gammap`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) gamrat: f64,
    /// `1 / l_1`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) rl1: f64,
    /// Newton convergence rate estimate.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) crate_: f64,
    /// Norm of the last correction.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) acnrm: f64,
    /// Steps taken.
    pub(crate) nst: usize,
    /// Steps since the last step-size or order change.
    pub(crate) nscon: usize,
    /// Step of the last factorisation.
    pub(crate) nstlp: usize,
    /// Step of the last Jacobian evaluation.
    pub(crate) nstlj: usize,
    /// Jacobian values in use.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) jac: Vec<f64>,
    /// Whether `jac` may be reused.
    pub(crate) jac_valid: bool,
    /// Whether `I - gammap * jac` was factorised.
    pub(crate) factored: bool,
    /// Whether `jac` was evaluated by the last setup of the iteration matrix (a corrector that
    /// fails with a current Jacobian does not retry with a fresh one).
    pub(crate) jcur: bool,
    /// Error weights `w_i = 1 / (rtol |y_i| + atol_i)`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) ewt: Vec<f64>,
    /// Last correction `y_n - y_n^(0)` (the saved one for order increase is in `zn[qmax]`).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) acor: Vec<f64>,
    /// Whether the next accepted corrector iterate is checked with one more correction (set
    /// by a factorisation with a finite-difference Jacobian on a pattern).
    pub(crate) verify: bool,
    /// Whether a fresh finite-difference Jacobian on the pattern was found to contract slowly
    /// (an incomplete pattern): the corrector is guarded from then on.
    pub(crate) poor_jacobian: bool,
    /// Whether the initial step was chosen.
    pub(crate) started: bool,
    /// Stability-limit-detection history (the last `z_q` vectors, concatenated).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) stald: Vec<f64>,
    /// Time of the last event-function evaluation.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) t_g: f64,
    /// Event-function values at `t_g`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) g_prev: Vec<f64>,
    /// Whether `g_prev` is set.
    pub(crate) events_initialized: bool,
    /// The work counters.
    pub(crate) stats: Stats,
}

/// A snapshot of a [`Bdf`](super::Bdf) integrator is its state.
pub type BdfSnapshot = BdfState;

impl BdfState {
    /// The time the state is at (the end of the last step).
    pub fn t(&self) -> f64 {
        self.t
    }
    /// The solution at [`Self::t`] (the Nordsieck array's first row).
    pub fn y(&self) -> &[f64] {
        &self.zn[0]
    }
    /// The current order.
    pub fn order(&self) -> usize {
        self.q
    }
    /// The work counters up to this state.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The state before the first step: `y0` at `t0`, order `q` (up to `qmax`), `jac_len`
    /// Jacobian values and `num_events` event functions.
    pub(super) fn initial(
        t0: f64,
        y0: &[f64],
        qmax: usize,
        q: usize,
        jac_len: usize,
        num_events: usize,
    ) -> Self {
        let n = y0.len();
        let mut zn = vec![vec![0.0; n]; qmax + 1];
        zn[0].copy_from_slice(y0);
        Self {
            n,
            qmax,
            t: t0,
            h: 0.0,
            hprime: 0.0,
            hu: 0.0,
            eta: 1.0,
            etamax: ETAMX1,
            q,
            qprime: q,
            qwait: q + 1,
            zn,
            tau: vec![0.0; qmax + 2],
            tq: [0.0; 6],
            l: vec![0.0; qmax + 1],
            saved_tq5: 0.0,
            gamma: 0.0,
            gammap: 0.0,
            gamrat: 1.0,
            rl1: 1.0,
            crate_: 1.0,
            acnrm: 0.0,
            nst: 0,
            nscon: 0,
            nstlp: 0,
            nstlj: 0,
            jac: vec![0.0; jac_len],
            jac_valid: false,
            factored: false,
            jcur: false,
            ewt: vec![0.0; n],
            acor: vec![0.0; n],
            verify: false,
            poor_jacobian: false,
            started: false,
            stald: Vec::new(),
            t_g: t0,
            g_prev: vec![0.0; num_events],
            events_initialized: false,
            stats: Stats::default(),
        }
    }

    /// A state holding only this one's solution `zn[0]` and error weights, to recompute the
    /// weights into.
    pub(super) fn clone_shape_ewt(&self) -> Self {
        let mut s = Self::initial(self.t, &self.zn[0], 1, 1, 0, 0);
        s.ewt.clone_from(&self.ewt);
        s
    }

    /// Keeps the order fixed: no order change is ever considered.
    pub(super) fn hold_order(&mut self) {
        self.qwait = LONG_WAIT;
    }

    /// Sets the error weights `w_i = 1 / (rtol |y_i| + atol_i)` from `y = z_0`.
    pub(super) fn set_ewt(&mut self, rtol: f64, atol: &[f64]) {
        for ((w, y), a) in self.ewt.iter_mut().zip(&self.zn[0]).zip(atol) {
            *w = 1.0 / (rtol * y.abs() + a);
        }
    }

    /// The (up to 3) components with the largest weighted last correction.
    pub(super) fn worst(&self) -> Vec<usize> {
        worst_components(&self.acor, &self.ewt)
    }

    /// Checks that the state's arrays have the lengths of an integrator of `n` unknowns, maximum
    /// order `qmax`, `jac_len` Jacobian values and `num_events` event functions, and that its
    /// numbers are in range, so that a corrupt snapshot is refused instead of continued.
    pub(super) fn check_shape(
        &self,
        qmax: usize,
        jac_len: usize,
        num_events: usize,
    ) -> Result<(), OdeError> {
        let n = self.n;
        let bad = |what: String| {
            Err(OdeError::bad(format!(
                "snapshot does not match the integrator: {what}"
            )))
        };
        if self.qmax != qmax {
            return bad(format!(
                "maximum order {} against {qmax} of the options (max_order / fixed_order)",
                self.qmax
            ));
        }
        if self.zn.len() != qmax + 1 {
            return bad(format!(
                "{} Nordsieck rows, need {}",
                self.zn.len(),
                qmax + 1
            ));
        }
        if let Some(j) = self.zn.iter().position(|z| z.len() != n) {
            return bad(format!(
                "Nordsieck row {j} has {} values, need {n}",
                self.zn[j].len()
            ));
        }
        for (name, len, want) in [
            ("tau", self.tau.len(), qmax + 2),
            ("l", self.l.len(), qmax + 1),
            ("ewt", self.ewt.len(), n),
            ("acor", self.acor.len(), n),
            ("jac (Jacobian pattern)", self.jac.len(), jac_len),
            ("g_prev (event functions)", self.g_prev.len(), num_events),
        ] {
            if len != want {
                return bad(format!("{name} has {len} values, need {want}"));
            }
        }
        if !(1..=qmax).contains(&self.q) || !(1..=qmax).contains(&self.qprime) {
            return bad(format!(
                "order {} / next order {} outside 1..={qmax}",
                self.q, self.qprime
            ));
        }
        if !self.stald.len().is_multiple_of(n.max(1)) {
            return bad(format!(
                "stability history of {} values is not whole vectors of {n}",
                self.stald.len()
            ));
        }
        Ok(())
    }
}

/// Counters of the work done.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub struct Stats {
    /// Successful steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub rejected_steps: usize,
    /// All right-hand-side evaluations (including those for Jacobians and the initial step).
    pub rhs_calls: usize,
    /// Right-hand-side evaluations made for finite-difference Jacobians.
    pub rhs_calls_jacobian: usize,
    /// Jacobian evaluations (analytic or finite differences).
    pub jac_evals: usize,
    /// LU factorisations of `M = I - γ J`.
    pub factorizations: usize,
    /// Corrector iterations.
    pub newton_iters: usize,
    /// Corrector convergence failures (including refused and non-finite right-hand sides).
    pub newton_conv_failures: usize,
    /// Steps taken at each order (index = order, 0 unused).
    pub order_counts: [usize; 6],
    /// Order reductions by stability limit detection.
    pub stability_order_reductions: usize,
    /// Event function evaluations.
    pub event_evals: usize,
    /// Number of colours (rhs calls per finite-difference Jacobian).
    pub jacobian_colors: usize,
}
