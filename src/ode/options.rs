//! The options both integrators share ([`StepOptions`]: tolerances, step limits, the end
//! time, the linear solver, the Jacobian check), embedded as `common` in
//! [`BdfOptions`](crate::ode::BdfOptions) and [`RadauOptions`](crate::ode::RadauOptions),
//! their validation, and the builder-style setters every options type of the module has.
//!
//! All options types are `#[non_exhaustive]`: they are built from `Default` (or
//! `with_tolerances`) and the setters, each named after the field it sets:
//!
//! ```
//! use msph::ode::{BdfOptions, RadauOptions, Tolerance};
//! let b = BdfOptions::default().rtol(1e-8).atol(Tolerance::Scalar(1e-10)).max_order(3);
//! let r = RadauOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)).h_max(0.5);
//! assert_eq!(b.common, RadauOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10)).common);
//! assert_eq!((b.max_order, r.common.h_max), (3, 0.5));
//! ```

use crate::ode::OdeError;

/// Absolute tolerance, `atol_i` in the error weights `w_i = 1 / (rtol |y_i| + atol_i)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    /// The same for every component.
    Scalar(f64),
    /// One per component.
    PerComponent(Vec<f64>),
}

impl Tolerance {
    /// The tolerance of component `i`.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Tolerance::Scalar(a) => *a,
            Tolerance::PerComponent(v) => v[i],
        }
    }
}

/// The linear solver for the iteration matrices (`I - γ J`, and Radau's complex one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverKind {
    /// Dense LU if `n <= 64` or there is no pattern; banded LU if the pattern's lower plus upper
    /// bandwidth is at most 64; sparse LU otherwise.
    #[default]
    Auto,
    /// Dense LU with partial pivoting (`n^2` storage, `n^3/3` flops per factorisation).
    Dense,
    /// Banded LU with partial pivoting, bandwidths taken from the pattern.
    Banded,
    /// Sparse LU (faer), symbolic analysis done once.
    SparseLu,
}

/// The options of both integrators: the error control's tolerances, the step limits, the end
/// time, the linear solver and the Jacobian check. (The Jacobian pattern and the event
/// functions belong to the system: [`OdeSystem`](crate::ode::OdeSystem).)
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StepOptions {
    /// Relative tolerance (default `1e-6`).
    pub rtol: f64,
    /// Absolute tolerance (default `1e-9`).
    pub atol: Tolerance,
    /// Initial step; `None` (the default) = the method's estimate from `f(t0, y0)`.
    pub h0: Option<f64>,
    /// Maximum step size (default `f64::INFINITY`).
    pub h_max: f64,
    /// Maximum number of steps in the life of the integrator (default 500 000).
    pub max_steps: usize,
    /// A time never to step past (the last step is shortened to land on it).
    pub t_stop: Option<f64>,
    /// The linear solver (default [`LinearSolverKind::Auto`]; Radau chooses by the real
    /// `n x n` matrix and uses it for both of its systems).
    pub linear_solver: LinearSolverKind,
    /// Before the first step, compare the Jacobian (analytic one and pattern) with central
    /// differences at the initial state ([`check_jacobian`](crate::ode::check_jacobian)) and
    /// refuse a disagreeing one with [`OdeError::JacobianCheck`]
    /// (default `false`: it costs `2n` right-hand sides and `n^2` values, for small instances;
    /// couplings that vanish at the initial state are not seen).
    pub check_jacobian: bool,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-9),
            h0: None,
            h_max: f64::INFINITY,
            max_steps: 500_000,
            t_stop: None,
            linear_solver: LinearSolverKind::Auto,
            check_jacobian: false,
        }
    }
}

/// Builder-style setters `name(mut self, value) -> Self`, one per listed field path (`as Some`:
/// the field is an `Option` and the setter takes the value).
macro_rules! option_setters {
    ($( $(#[$doc:meta])* $name:ident($($path:ident).+): $t:ty $(as $some:ident)? ;)*) => {
        $(
            $(#[$doc])*
            #[must_use]
            pub fn $name(mut self, value: $t) -> Self {
                self.$($path).+ = $crate::ode::options::option_setters!(@wrap value $($some)?);
                self
            }
        )*
    };
    (@wrap $v:ident) => { $v };
    (@wrap $v:ident Some) => { Some($v) };
}

/// The setters of the [`StepOptions`] fields, for an options type with a `common` field.
macro_rules! step_option_setters {
    () => {
        $crate::ode::options::option_setters! {
            /// Sets [`StepOptions::rtol`](crate::ode::StepOptions::rtol).
            rtol(common.rtol): f64;
            /// Sets [`StepOptions::atol`](crate::ode::StepOptions::atol).
            atol(common.atol): crate::ode::Tolerance;
            /// Sets [`StepOptions::h0`](crate::ode::StepOptions::h0).
            h0(common.h0): f64 as Some;
            /// Sets [`StepOptions::h_max`](crate::ode::StepOptions::h_max).
            h_max(common.h_max): f64;
            /// Sets [`StepOptions::max_steps`](crate::ode::StepOptions::max_steps).
            max_steps(common.max_steps): usize;
            /// Sets [`StepOptions::t_stop`](crate::ode::StepOptions::t_stop).
            t_stop(common.t_stop): f64 as Some;
            /// Sets [`StepOptions::linear_solver`](crate::ode::StepOptions::linear_solver).
            linear_solver(common.linear_solver): crate::ode::LinearSolverKind;
            /// Sets [`StepOptions::check_jacobian`](crate::ode::StepOptions::check_jacobian).
            check_jacobian(common.check_jacobian): bool;
        }

        /// The default options with these tolerances.
        pub fn with_tolerances(rtol: f64, atol: crate::ode::Tolerance) -> Self {
            Self::default().rtol(rtol).atol(atol)
        }
    };
}

pub(crate) use {option_setters, step_option_setters};

impl StepOptions {
    /// Checks `y0`, `t0` and these options for a system of `n` unknowns; returns `atol_i` per
    /// component.
    pub(crate) fn validate(&self, n: usize, t0: f64, y0: &[f64]) -> Result<Vec<f64>, OdeError> {
        if y0.len() != n {
            return Err(OdeError::bad(format!(
                "y0 has {} components, the system {n}",
                y0.len()
            )));
        }
        if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
            return Err(OdeError::bad(format!("y0[{i}] = {} is not finite", y0[i])));
        }
        if !t0.is_finite() {
            return Err(OdeError::bad("t0 is not finite"));
        }
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return Err(OdeError::bad(format!(
                "rtol = {} must be finite and >= 0",
                self.rtol
            )));
        }
        let atol: Vec<f64> = (0..n)
            .map(|i| match &self.atol {
                Tolerance::Scalar(a) => Ok(*a),
                Tolerance::PerComponent(v) if v.len() == n => Ok(v[i]),
                Tolerance::PerComponent(v) => Err(OdeError::bad(format!(
                    "atol has {} components, the system {n}",
                    v.len()
                ))),
            })
            .collect::<Result<_, _>>()?;
        if let Some(i) = atol.iter().position(|&a| !(a > 0.0 && a.is_finite())) {
            return Err(OdeError::bad(format!(
                "atol[{i}] = {} must be finite and > 0",
                atol[i]
            )));
        }
        if let Some(h) = self.h0
            && !(h > 0.0 && h.is_finite())
        {
            return Err(OdeError::bad(format!("h0 = {h} must be finite and > 0")));
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(OdeError::bad(format!("h_max = {} must be > 0", self.h_max)));
        }
        if let Some(ts) = self.t_stop
            && (ts.is_nan() || ts < t0)
        {
            return Err(OdeError::bad(format!("t_stop = {ts} is before t0 = {t0}")));
        }
        Ok(atol)
    }
}
