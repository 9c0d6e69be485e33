//! The output and event path both integrators share: dense output inside the last step,
//! the event functions' evaluation and search over the last step, [`advance_to`]'s loop
//! (step past the output time, interpolate, stop at the first terminal event before it) and
//! the checks of a restart. Each method supplies its steps and its interpolant through
//! [`Stepper`].

use super::events::{check_finite, locate_first_root, EventBook, EventRecord, Root};
use super::{OdeError, UROUND};

/// The result of `advance_to` ([`Bdf::advance_to`](super::Bdf::advance_to),
/// [`Radau::advance_to`](super::Radau::advance_to)).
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

/// What the shared path needs of an integrator (implemented by BDF and Radau on their
/// `dyn OdeSystem` form).
pub(crate) trait Stepper {
    /// Number of unknowns.
    fn n(&self) -> usize;
    /// Current time (end of the last step).
    fn t(&self) -> f64;
    /// The last accepted step size (0 before the first step).
    fn last_step(&self) -> f64;
    /// Whether a step was accepted since the start (or the last reset).
    fn stepped(&self) -> bool;
    /// The solution at [`Self::t`].
    fn y_now(&self) -> &[f64];
    /// The method's interpolant at `t` of the last step (checked by [`interpolate`]).
    fn dense(&self, t: f64, out: &mut [f64]);
    /// The time of the event functions' reference values, the values, and whether they are set.
    fn event_track(&mut self) -> (&mut f64, &mut Vec<f64>, &mut bool);
    /// The event functions' kinds, the recorded events and the restart mask.
    fn book(&mut self) -> &mut EventBook;
    /// Evaluates the system's event functions at `(t, y)` into `g` (counted).
    fn system_events(&mut self, t: f64, y: &[f64], g: &mut [f64]);
    /// The options' `t_stop`.
    fn t_stop(&self) -> Option<f64>;
    /// Chooses the initial step if not done yet (`t_out` bounds it).
    fn ensure_started(&mut self, t_out: Option<f64>) -> Result<(), OdeError>;
    /// One step from a started integrator.
    fn step_inner(&mut self) -> Result<(), OdeError>;
}

/// The [`Stepper`] methods that read the same fields in both integrators (`st.t_g`,
/// `st.g_prev`, `st.events_initialized`, `st.stats`, `events`, `sys`, `opts.common`, and the
/// method's own `ensure_started` and `step_inner`), expanded inside each `impl Stepper`.
macro_rules! stepper_plumbing {
    ($ty:ident) => {
        fn event_track(&mut self) -> (&mut f64, &mut Vec<f64>, &mut bool) {
            let st = &mut self.st;
            (&mut st.t_g, &mut st.g_prev, &mut st.events_initialized)
        }
        fn book(&mut self) -> &mut $crate::ode::events::EventBook {
            &mut self.events
        }
        fn system_events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
            self.st.stats.event_evals += 1;
            self.sys.events(t, y, g);
        }
        fn t_stop(&self) -> Option<f64> {
            self.opts.common.t_stop
        }
        fn ensure_started(&mut self, t_out: Option<f64>) -> Result<(), OdeError> {
            $ty::ensure_started(self, t_out)
        }
        fn step_inner(&mut self) -> Result<(), OdeError> {
            $ty::step_inner(self)
        }
    };
}

pub(crate) use stepper_plumbing;

/// The interval `[t - h_last - fuzz, t + fuzz]` of the last step.
fn last_step_bounds(m: &(impl Stepper + ?Sized)) -> (f64, f64, f64) {
    let (t, h) = (m.t(), m.last_step());
    (t - h, t, 100.0 * UROUND * (t.abs() + h.abs()))
}

/// Dense output at `t` in the last step into `out`.
///
/// # Errors
/// [`OdeError::BadInput`] for an `out` of the wrong length or a `t` outside the last step.
pub(crate) fn interpolate(
    m: &(impl Stepper + ?Sized),
    t: f64,
    out: &mut [f64],
) -> Result<(), OdeError> {
    let n = m.n();
    if out.len() != n {
        return Err(OdeError::bad(format!(
            "output has {} components, the system {n}",
            out.len()
        )));
    }
    let (tlo, thi, fuzz) = last_step_bounds(m);
    if !(t >= tlo - fuzz && t <= thi + fuzz) {
        return Err(OdeError::bad(format!(
            "t = {t} is outside the last step [{tlo}, {thi}]"
        )));
    }
    m.dense(t, out);
    Ok(())
}

/// The solution at `t` of the last step.
fn solution_at(m: &(impl Stepper + ?Sized), t: f64) -> Result<Vec<f64>, OdeError> {
    let mut y = vec![0.0; m.n()];
    if t == m.t() {
        y.copy_from_slice(m.y_now());
    } else {
        interpolate(m, t, &mut y)?;
    }
    Ok(y)
}

/// Evaluates the event functions at `t` in the last step into `out`; a non-finite value is
/// [`OdeError::NonFiniteEvent`].
fn eval_events(
    m: &mut (impl Stepper + ?Sized),
    t: f64,
    out: &mut Vec<f64>,
) -> Result<(), OdeError> {
    let y = solution_at(m, t)?;
    out.resize(m.event_track().1.len(), 0.0);
    m.system_events(t, &y, out);
    check_finite(out, t)
}

/// Brings the event functions' reference values at `t_g` up to date before a search:
/// evaluated at the start on the first call (the function of a restart's terminal event
/// masked), or at the beginning of the last step if steps were taken by `step` since.
fn sync_events(m: &mut (impl Stepper + ?Sized)) -> Result<(), OdeError> {
    let (t_g, g_prev, initialized) = m.event_track();
    if g_prev.is_empty() {
        return Ok(());
    }
    let (t_g, initialized) = (*t_g, *initialized);
    let t = if !initialized {
        m.t()
    } else if m.stepped() && t_g < m.t() - m.last_step() {
        m.t() - m.last_step()
    } else {
        return Ok(());
    };
    let mut g = Vec::new();
    eval_events(m, t, &mut g)?;
    if !initialized {
        m.book().apply_mask(&mut g);
    }
    let track = m.event_track();
    (*track.0, *track.1, *track.2) = (t, g, true);
    Ok(())
}

/// The earliest event in `(t_g, t]`, or the event functions' values at `t` if none.
fn find_event(m: &mut (impl Stepper + ?Sized)) -> Result<Result<Root, Vec<f64>>, OdeError> {
    let tn = m.t();
    let mut g_new = Vec::new();
    eval_events(m, tn, &mut g_new)?;
    let tol = 4.0 * UROUND * (tn.abs() + m.last_step().abs());
    let (t_g, g_prev) = {
        let track = m.event_track();
        (*track.0, track.1.clone())
    };
    let kinds = std::mem::take(&mut m.book().kinds);
    let root = locate_first_root(t_g, &g_prev, tn, &g_new, tol, &kinds, &mut |t, g| {
        eval_events(m, t, g)
    });
    m.book().kinds = kinds;
    Ok(root?.ok_or(g_new))
}

/// `advance_to` of both methods: steps until `t() >= t_out` (or `t_stop`) and returns the
/// dense output at `t_out` (at `t_stop` if that comes first), or the first terminal event
/// before it (recording the non-terminal ones passed). Steps are never shortened for output
/// times; `advance_to(t0)` before any step returns `y0`.
///
/// # Errors
/// [`OdeError::BadInput`] for a `t_out` that is not finite or behind the last step; the
/// stepping's errors.
pub(crate) fn advance_to(m: &mut (impl Stepper + ?Sized), t_out: f64) -> Result<Advance, OdeError> {
    if !t_out.is_finite() {
        return Err(OdeError::bad("t_out is not finite"));
    }
    let t_floor = if m.stepped() {
        (m.t() - m.last_step()).max(*m.event_track().0)
    } else {
        m.t()
    };
    if t_out < t_floor {
        return Err(OdeError::bad(format!(
            "t_out = {t_out} is behind the solution: the integrator is at t = {}, and output \
             times from {t_floor} on can be reached (integration goes forward only)",
            m.t()
        )));
    }
    if !m.stepped() && t_out == m.t() {
        // Nothing to integrate: the initial state.
        return Ok(Advance::Reached {
            t: t_out,
            y: m.y_now().to_vec(),
        });
    }
    m.ensure_started(Some(t_out))?;
    sync_events(m)?;
    let t_end = m.t_stop().map_or(t_out, |ts| ts.min(t_out));
    loop {
        let has_events = !m.event_track().1.is_empty();
        if has_events && m.t() > *m.event_track().0 {
            match find_event(m)? {
                Ok((index, t, g, rising)) if t <= t_end => {
                    let track = m.event_track();
                    (*track.0, *track.1) = (t, g);
                    let y = solution_at(m, t)?;
                    if !m.book().is_terminal(index) {
                        let record = EventRecord {
                            index,
                            t,
                            y,
                            rising,
                        };
                        m.book().log.push(record);
                        continue;
                    }
                    m.book().last = Some((index, t));
                    return Ok(Advance::Event {
                        index,
                        t,
                        y,
                        rising,
                    });
                }
                Ok(_) => {
                    return Ok(Advance::Reached {
                        t: t_end,
                        y: solution_at(m, t_end)?,
                    })
                }
                Err(g_new) => {
                    let t = m.t();
                    let track = m.event_track();
                    (*track.0, *track.1) = (t, g_new);
                }
            }
        }
        if m.t() >= t_end {
            return Ok(Advance::Reached {
                t: t_end,
                y: solution_at(m, t_end)?,
            });
        }
        m.step_inner()?;
    }
}

/// Checks a restart at `t` from `y` (`reset` of both methods): `y` of the system's length and
/// finite, `t` in the last step and not after `t_stop`; then marks the last terminal event for
/// masking if it was at `t`.
///
/// # Errors
/// [`OdeError::BadInput`] naming what is wrong.
pub(crate) fn check_reset(
    m: &mut (impl Stepper + ?Sized),
    t: f64,
    y: &[f64],
) -> Result<(), OdeError> {
    let n = m.n();
    if y.len() != n {
        return Err(OdeError::bad(format!(
            "reset: y has {} components, the system {n}",
            y.len()
        )));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(OdeError::bad(format!(
            "reset: y[{i}] = {} is not finite",
            y[i]
        )));
    }
    let (tlo, thi, fuzz) = last_step_bounds(m);
    if !(t >= tlo - fuzz && t <= thi + fuzz) {
        return Err(OdeError::bad(format!(
            "reset at t = {t} outside the last step [{tlo}, {thi}]"
        )));
    }
    if let Some(ts) = m.t_stop()
        && t > ts
    {
        return Err(OdeError::bad(format!(
            "reset at t = {t} after t_stop = {ts}"
        )));
    }
    m.book().restart_at(t);
    Ok(())
}
