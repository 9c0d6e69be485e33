//! What [`Bdf`] and [`Radau`] have in common, as one trait: a driver written against
//! [`Integrator`] (output times, events, counters, the system) runs with either method.

use super::linsolve::SolveTimings;
use super::{
    Advance, Bdf, BdfSnapshot, EventRecord, OdeError, OdeSystem, Radau, RadauSnapshot, Stats,
};

/// A snapshot of either integrator, through [`Integrator::snapshot`].
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Snapshot {
    /// [`Bdf::snapshot`].
    Bdf(Box<BdfSnapshot>),
    /// [`Radau::snapshot`].
    Radau(Box<RadauSnapshot>),
}

/// A stiff integrator stepping an [`OdeSystem`] forward: [`Bdf`] or [`Radau`]. Every method
/// forwards to the integrator's own method of the same name, documented there.
///
/// ```
/// use msph::ode::{Advance, Bdf, BdfOptions, Integrator, OdeSystem, Radau, RadauOptions, RhsError};
///
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn len(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
///         f[0] = -y[0];
///         Ok(())
///     }
/// }
/// // One driver for both methods.
/// fn y_at(integ: &mut dyn Integrator<System = Decay>, t: f64) -> f64 {
///     match integ.advance_to(t).unwrap() {
///         Advance::Reached { y, .. } => y[0],
///         Advance::Event { .. } => unreachable!("no events"),
///     }
/// }
/// let mut bdf = Bdf::new(Decay, 0.0, &[1.0], BdfOptions::default()).unwrap();
/// let mut radau = Radau::new(Decay, 0.0, &[1.0], RadauOptions::default()).unwrap();
/// for integ in [&mut bdf as &mut dyn Integrator<System = Decay>, &mut radau] {
///     // y(1) = exp(-1); rtol 1e-6 (the default) leaves a global error of a few 1e-6.
///     assert!((y_at(integ, 1.0) - (-1f64).exp()).abs() < 1e-4);
/// }
/// ```
pub trait Integrator {
    /// The system integrated.
    type System: OdeSystem;
    /// The method's short name (`"bdf"`, `"radau"`).
    fn method(&self) -> &'static str;
    /// The current time (end of the last step).
    fn t(&self) -> f64;
    /// The solution at [`Self::t`].
    fn y(&self) -> &[f64];
    /// The step size of the last successful step (0 before the first).
    fn last_step(&self) -> f64;
    /// Work counters.
    fn stats(&self) -> &Stats;
    /// The dense output of the last step at `t`.
    ///
    /// # Errors
    /// `t` outside the last step, or `out` of the wrong length.
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError>;
    /// Steps until `t_out` is reached or an event is located before it.
    ///
    /// # Errors
    /// The integrator's ([`OdeError`]).
    fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError>;
    /// Takes one step and returns the time reached.
    ///
    /// # Errors
    /// The integrator's ([`OdeError`]).
    fn step(&mut self) -> Result<f64, OdeError>;
    /// Restarts the integration at `t` (in the last step) from the state `y`.
    ///
    /// # Errors
    /// A `y` of the wrong length or not finite, a `t` outside the last step.
    fn reset(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError>;
    /// Takes the non-terminal events passed since the last call.
    fn take_events(&mut self) -> Vec<EventRecord>;
    /// The integrator's whole state.
    fn snapshot(&self) -> Snapshot;
    /// Continues from a snapshot of this method with this integrator's system and options.
    ///
    /// # Errors
    /// A snapshot of the other method, or one that does not fit.
    fn restore(&mut self, snapshot: Snapshot) -> Result<(), OdeError>;
    /// The system.
    fn system(&self) -> &Self::System;
    /// The system, mutable.
    fn system_mut(&mut self) -> &mut Self::System;
    /// Time spent factorising and solving the Newton systems (zero for a Newton solve
    /// without factorisations).
    fn solve_timings(&self) -> SolveTimings;
}

impl<S: OdeSystem> Integrator for Bdf<S> {
    type System = S;
    fn method(&self) -> &'static str {
        "bdf"
    }
    fn t(&self) -> f64 {
        Bdf::t(self)
    }
    fn y(&self) -> &[f64] {
        Bdf::y(self)
    }
    fn last_step(&self) -> f64 {
        Bdf::last_step(self)
    }
    fn stats(&self) -> &Stats {
        Bdf::stats(self)
    }
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        Bdf::interpolate(self, t, out)
    }
    fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        Bdf::advance_to(self, t_out)
    }
    fn step(&mut self) -> Result<f64, OdeError> {
        Bdf::step(self)
    }
    fn reset(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        Bdf::reset(self, t, y)
    }
    fn take_events(&mut self) -> Vec<EventRecord> {
        Bdf::take_events(self)
    }
    fn snapshot(&self) -> Snapshot {
        Snapshot::Bdf(Box::new(Bdf::snapshot(self)))
    }
    fn restore(&mut self, snapshot: Snapshot) -> Result<(), OdeError> {
        match snapshot {
            Snapshot::Bdf(s) => Bdf::restore(self, *s),
            _ => Err(OdeError::bad(
                "a Radau snapshot cannot continue a Bdf integrator",
            )),
        }
    }
    fn system(&self) -> &S {
        Bdf::system(self)
    }
    fn system_mut(&mut self) -> &mut S {
        Bdf::system_mut(self)
    }
    fn solve_timings(&self) -> SolveTimings {
        Bdf::solve_timings(self).unwrap_or_default()
    }
}

impl<S: OdeSystem> Integrator for Radau<S> {
    type System = S;
    fn method(&self) -> &'static str {
        "radau"
    }
    fn t(&self) -> f64 {
        Radau::t(self)
    }
    fn y(&self) -> &[f64] {
        Radau::y(self)
    }
    fn last_step(&self) -> f64 {
        Radau::last_step(self)
    }
    fn stats(&self) -> &Stats {
        Radau::stats(self)
    }
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        Radau::interpolate(self, t, out)
    }
    fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        Radau::advance_to(self, t_out)
    }
    fn step(&mut self) -> Result<f64, OdeError> {
        Radau::step(self)
    }
    fn reset(&mut self, t: f64, y: &[f64]) -> Result<(), OdeError> {
        Radau::reset(self, t, y)
    }
    fn take_events(&mut self) -> Vec<EventRecord> {
        Radau::take_events(self)
    }
    fn snapshot(&self) -> Snapshot {
        Snapshot::Radau(Box::new(Radau::snapshot(self)))
    }
    fn restore(&mut self, snapshot: Snapshot) -> Result<(), OdeError> {
        match snapshot {
            Snapshot::Radau(s) => Radau::restore(self, *s),
            _ => Err(OdeError::bad(
                "a BDF snapshot cannot continue a Radau integrator",
            )),
        }
    }
    fn system(&self) -> &S {
        Radau::system(self)
    }
    fn system_mut(&mut self) -> &mut S {
        Radau::system_mut(self)
    }
    fn solve_timings(&self) -> SolveTimings {
        Radau::solve_timings(self)
    }
}
