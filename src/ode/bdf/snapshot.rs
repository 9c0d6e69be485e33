//! Snapshots: the integrator's state taken out ([`Bdf::snapshot`]) and an integrator rebuilt
//! from it ([`Bdf::from_snapshot`]) that continues bit for bit.

use super::{Bdf, BdfOptions, BdfSnapshot};
use crate::ode::events::EventBook;
use crate::ode::{OdeError, OdeSystem};

impl<S: OdeSystem> Bdf<S> {
    /// The full internal state (see [`BdfSnapshot`]).
    pub fn snapshot(&self) -> BdfSnapshot {
        self.st.clone()
    }

    /// Rebuilds an integrator from a [`BdfSnapshot`]; with the same `options` (and system) it
    /// continues exactly as the run the snapshot was taken from. A snapshot whose arrays do not
    /// fit the system and options is refused with [`OdeError::BadInput`] naming the array, and
    /// so is one taken with other tolerances (`rtol`, `atol`: its error weights tell) or
    /// another maximum order. Options that only limit the run from here on (`max_steps`,
    /// `t_stop`, `h_max`, the failure limits) may differ: the run then continues as it would
    /// have with them from the snapshot's time on. A snapshot of the other method
    /// ([`RadauSnapshot`](crate::ode::RadauSnapshot)) is another type.
    pub fn from_snapshot(
        system: S,
        snap: BdfSnapshot,
        options: BdfOptions,
    ) -> Result<Self, OdeError> {
        let n = snap.n;
        if system.len() != n {
            return Err(OdeError::bad(format!(
                "snapshot of {n} unknowns, the system has {}",
                system.len()
            )));
        }
        if snap.zn.is_empty() || snap.zn[0].len() != n {
            return Err(OdeError::bad("snapshot without a solution of n values"));
        }
        let mut b = Self::new(system, snap.t, &snap.zn[0], options)?;
        b.restore(snap)?;
        Ok(b)
    }

    /// Continues this integrator (its system and options) from `snap`, with the checks of
    /// [`Self::from_snapshot`] (a snapshot that fails them leaves the integrator as it was).
    pub fn restore(&mut self, snap: BdfSnapshot) -> Result<(), OdeError> {
        let n = self.st.n;
        if snap.n != n || snap.zn.is_empty() || snap.zn[0].len() != n {
            return Err(OdeError::bad(format!(
                "snapshot of {} unknowns, the system has {n}",
                snap.n
            )));
        }
        snap.check_shape(self.st.qmax, self.st.jac.len(), self.st.g_prev.len())?;
        // The error weights were computed from the snapshot's solution with the tolerances of
        // its run: other tolerances would continue a different run from a state of this one.
        let mut expect = snap.clone_shape_ewt();
        expect.set_ewt(self.opts.common.rtol, &self.atol);
        if let Some(i) = (0..n).find(|&i| expect.ewt[i].to_bits() != snap.ewt[i].to_bits()) {
            return Err(OdeError::bad(format!(
                "the snapshot was taken with other tolerances than rtol = {:e}, atol[{i}] = {:e} \
                 (its error weight {:e} of component {i}, these give {:e}): restore it with the \
                 options of its run",
                self.opts.common.rtol, self.atol[i], snap.ewt[i], expect.ewt[i]
            )));
        }
        let factored = snap.factored;
        if factored && self.matrix.is_none() {
            return Err(OdeError::bad(
                "snapshot has a factorisation but the options use fixed-point iteration",
            ));
        }
        self.st = snap;
        self.st.factored = false;
        if factored && let Some(m) = self.matrix.as_mut() {
            // The same Jacobian and γ give the same factors as the run had.
            m.factor(self.st.gammap, &self.st.jac)
                .map_err(OdeError::bad)?;
            self.st.factored = true;
        }
        self.events = EventBook::new(&self.sys);
        Ok(())
    }
}
