//! Snapshots: the integrator's state taken out ([`Bdf::snapshot`]) and an integrator rebuilt
//! from it ([`Bdf::from_snapshot`]) that continues bit for bit.

use super::{Bdf, BdfOptions, BdfSnapshot};
use crate::ode::{OdeError, OdeSystem};

impl<S: OdeSystem> Bdf<S> {
    /// The full internal state (see [`BdfSnapshot`]).
    pub fn snapshot(&self) -> BdfSnapshot {
        self.st.clone()
    }

    /// Rebuilds an integrator from a [`BdfSnapshot`]; with the same `options` (and system) it
    /// continues exactly as the run the snapshot was taken from. A snapshot whose arrays do not
    /// fit the system and options is refused with [`OdeError::BadInput`] naming the array.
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
        snap.check_shape(b.st.qmax, b.st.jac.len(), b.st.g_prev.len())?;
        let factored = snap.factored;
        b.st = snap;
        b.st.factored = false;
        if factored {
            let m = b.matrix.as_mut().ok_or_else(|| {
                OdeError::bad(
                    "snapshot has a factorisation but the options use fixed-point iteration",
                )
            })?;
            m.factor(b.st.gammap, &b.st.jac).map_err(OdeError::bad)?;
            b.st.factored = true;
        }
        Ok(b)
    }
}
