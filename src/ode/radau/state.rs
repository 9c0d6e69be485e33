//! The Radau IIA integrator's state: everything that evolves from step to step, in one `Clone`
//! type that is also the snapshot a run is continued from.

use crate::ode::{OdeError, Stats};

/// The complete evolving state of a [`Radau`](super::Radau) integrator: the solution, the step
/// size, the collocation polynomial of the last step (dense output and the Newton iteration's
/// starting values), the Jacobian in use, the step-size controller's and the Newton iteration's
/// memory, the event history and the counters. The names follow Hairer's RADAU5.
/// [`Radau::snapshot`](super::Radau::snapshot) returns it and
/// [`Radau::from_snapshot`](super::Radau::from_snapshot) continues from it bit for bit (the
/// factorisations are recomputed from the saved Jacobian and step size). Its fields are
/// private: it is stored through the `serde` feature, with which it is `Serialize` and
/// `Deserialize`, every `f64` as the `u64` of its bit pattern (exact through any format, JSON
/// text included, NaN and infinities too). It holds no tolerances:
/// restore it with the options of its run (other `rtol` / `atol` continue the state under the
/// new tolerances, a different run).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RadauState {
    /// Number of unknowns.
    pub(crate) n: usize,
    /// Current time (end of the last step).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) t: f64,
    /// The solution at `t`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) y: Vec<f64>,
    /// `f(t, y)`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) f0: Vec<f64>,
    /// The step size of the next attempt.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) h: f64,
    /// The last successful step size (0 before the first step).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) h_old: f64,
    /// The collocation polynomial of the last step, `3n` values (RADAU5's `CONT(N+1..4N)`):
    /// `y(t + s h_old) = y + s (c1 + (s - c2 + 1)(c2' + (s - c1 + 1) c3'))`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) cont: Vec<f64>,
    /// The Jacobian values in use (pattern order, or `n*n` row-major).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) jac: Vec<f64>,
    /// Whether `jac` may be used.
    pub(crate) jac_valid: bool,
    /// Whether `jac` was evaluated at the current `(t, y)` (RADAU5's `CALJAC`).
    pub(crate) jac_current: bool,
    /// The step size the iteration matrices were factorised for (0: not factorised).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) h_factored: f64,
    /// The last Newton contraction rate.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) theta: f64,
    /// `θ / (1 - θ)` of the last iteration (RADAU5's `FACCON`).
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) faccon: f64,
    /// Whether no step was accepted yet.
    pub(crate) first: bool,
    /// Whether the last attempt was rejected.
    pub(crate) reject: bool,
    /// The last accepted step size and error, for Gustafsson's predictive controller.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) h_acc: f64,
    /// See `h_acc`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) err_acc: f64,
    /// Whether the initial step was chosen.
    pub(crate) started: bool,
    /// Time of the last event-function evaluation.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) t_g: f64,
    /// Event-function values at `t_g`.
    #[cfg_attr(feature = "serde", serde(with = "crate::ode::serde_bits"))]
    pub(crate) g_prev: Vec<f64>,
    /// Whether `g_prev` is set.
    pub(crate) events_initialized: bool,
    /// The work counters (`factorizations` counts pairs: the real and the complex matrix).
    pub(crate) stats: Stats,
}

/// A snapshot of a [`Radau`](super::Radau) integrator is its state.
pub type RadauSnapshot = RadauState;

impl RadauState {
    /// The time the state is at (the end of the last step).
    pub fn t(&self) -> f64 {
        self.t
    }
    /// The solution at [`Self::t`].
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// The work counters up to this state.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    pub(super) fn initial(t0: f64, y0: &[f64], jac_len: usize, num_events: usize) -> Self {
        let n = y0.len();
        Self {
            n,
            t: t0,
            y: y0.to_vec(),
            f0: vec![0.0; n],
            h: 0.0,
            h_old: 0.0,
            cont: vec![0.0; 3 * n],
            jac: vec![0.0; jac_len],
            jac_valid: false,
            jac_current: false,
            h_factored: 0.0,
            theta: 0.0,
            faccon: 1.0,
            first: true,
            reject: false,
            h_acc: 0.0,
            err_acc: 0.0,
            started: false,
            t_g: t0,
            g_prev: vec![0.0; num_events],
            events_initialized: false,
            stats: Stats::default(),
        }
    }

    /// Refuses a state whose arrays do not fit an integrator of `n` unknowns, `jac_len`
    /// Jacobian values and `num_events` event functions.
    pub(super) fn check_shape(
        &self,
        n: usize,
        jac_len: usize,
        num_events: usize,
    ) -> Result<(), OdeError> {
        for (name, len, want) in [
            ("y", self.y.len(), n),
            ("f0", self.f0.len(), n),
            ("cont", self.cont.len(), 3 * n),
            ("jac (Jacobian pattern)", self.jac.len(), jac_len),
            ("g_prev (event functions)", self.g_prev.len(), num_events),
        ] {
            if len != want {
                return Err(OdeError::bad(format!(
                    "snapshot does not match the integrator: {name} has {len} values, need {want}"
                )));
            }
        }
        if self.n != n || !(self.h >= 0.0 && self.h.is_finite()) || !self.t.is_finite() {
            return Err(OdeError::bad(format!(
                "snapshot does not match the integrator: n = {} (need {n}), t = {}, h = {}",
                self.n, self.t, self.h
            )));
        }
        Ok(())
    }
}
