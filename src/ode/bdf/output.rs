//! Dense output and output times: the Nordsieck polynomial of the last step evaluated anywhere
//! in it, and [`Bdf::advance_to`], which steps past an output time (never shortening steps for
//! it, only to land on `t_stop`) and stops at the first event before it.

use super::Bdf;
use crate::ode::EventRecord;
use crate::ode::{OdeError, OdeSystem, UROUND};

/// The result of [`Bdf::advance_to`].
#[derive(Clone, Debug, PartialEq)]
pub enum Advance {
    /// The output time (or `t_stop`, if it comes first) was reached; `y` is the solution there.
    Reached {
        /// The time reached.
        t: f64,
        /// The solution at `t`.
        y: Vec<f64>,
    },
    /// Event function `index` changed sign at `t` before the output time.
    Event {
        /// Index of the event function.
        index: usize,
        /// Location of the root.
        t: f64,
        /// The solution at `t`.
        y: Vec<f64>,
        /// `true` if `g` went from negative to positive.
        rising: bool,
    },
}

impl Bdf<dyn OdeSystem + '_> {
    /// [`Bdf::interpolate`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn interpolate_dyn(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        if out.len() != self.st.n {
            return Err(OdeError::bad(format!(
                "output has {} components, the system {}",
                out.len(),
                self.st.n
            )));
        }
        let fuzz = 100.0 * UROUND * (self.st.t.abs() + self.st.hu.abs());
        let tlo = self.st.t - self.st.hu;
        if !(t >= tlo - fuzz && t <= self.st.t + fuzz) {
            return Err(OdeError::bad(format!(
                "t = {t} is outside the last step [{tlo}, {}]",
                self.st.t
            )));
        }
        if self.st.nst == 0 || !self.st.started {
            out.copy_from_slice(&self.st.zn[0]);
            return Ok(());
        }
        let s = (t - self.st.t) / self.st.h;
        out.copy_from_slice(&self.st.zn[self.st.q]);
        for j in (0..self.st.q).rev() {
            for (o, z) in out.iter_mut().zip(&self.st.zn[j]) {
                *o = *o * s + z;
            }
        }
        Ok(())
    }

    /// [`Bdf::advance_to`] (compiled once: see [`Bdf::erased_mut`]).
    pub(super) fn advance_to_dyn(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        if !t_out.is_finite() {
            return Err(OdeError::bad("t_out is not finite"));
        }
        let t_floor = if self.st.nst > 0 {
            (self.st.t - self.st.hu).max(self.st.t_g)
        } else {
            self.st.t
        };
        if t_out < t_floor {
            return Err(OdeError::bad(format!(
                "t_out = {t_out} is behind the solution: the integrator is at t = {}, and output \
                 times from {t_floor} on can be reached (integration goes forward only)",
                self.st.t
            )));
        }
        if self.st.nst == 0 && t_out == self.st.t {
            // Nothing to integrate: the initial state (as Radau returns it).
            return Ok(Advance::Reached {
                t: t_out,
                y: self.st.zn[0].clone(),
            });
        }
        self.ensure_started(Some(t_out))?;
        self.sync_events()?;
        let t_end = self.opts.common.t_stop.map_or(t_out, |ts| ts.min(t_out));
        loop {
            if let Some((index, t, g, rising)) = self.find_event()? {
                if t <= t_end {
                    self.st.g_prev = g;
                    self.st.t_g = t;
                    let mut y = vec![0.0; self.st.n];
                    self.interpolate_dyn(t, &mut y)?;
                    if !self.events.is_terminal(index) {
                        let record = EventRecord {
                            index,
                            t,
                            y,
                            rising,
                        };
                        self.events.log.push(record);
                        continue;
                    }
                    self.events.last = Some((index, t));
                    return Ok(Advance::Event {
                        index,
                        t,
                        y,
                        rising,
                    });
                }
                let mut y = vec![0.0; self.st.n];
                self.interpolate_dyn(t_end, &mut y)?;
                return Ok(Advance::Reached { t: t_end, y });
            } else if !self.st.g_prev.is_empty() && self.st.t > self.st.t_g {
                let g = self.work.g_tmp.clone();
                self.st.g_prev = g;
                self.st.t_g = self.st.t;
            }
            if self.st.t >= t_end {
                let mut y = vec![0.0; self.st.n];
                self.interpolate_dyn(t_end, &mut y)?;
                return Ok(Advance::Reached { t: t_end, y });
            }
            self.step_inner()?;
        }
    }
}
