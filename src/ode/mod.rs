//! Stiff ODE integration: a variable-order, variable-step BDF method in Nordsieck form
//! ([`Bdf`], below), and the three-stage Radau IIA method of order 5 ([`Radau`], A- and
//! L-stable, for problems with eigenvalues near the imaginary axis where BDF3-5 are unstable;
//! see its own documentation). Both take an [`OdeSystem`] with its Jacobian, [`Tolerance`]s,
//! events, dense output, [`Advance`] and `Clone` snapshots, and report [`Stats`] and the time
//! spent factorising and solving ([`linsolve::SolveTimings`]).
//!
//! # The problem
//!
//! [`Bdf`] integrates `y' = f(t, y)`, `y(t0) = y0` for a system described by the [`OdeSystem`]
//! trait: the right-hand side, optionally the sparsity pattern of `df/dy` (a
//! [`crate::sparse::SparsityPattern`]), an analytic Jacobian and event
//! functions. Integration runs forward in time (`t_out > t`).
//!
//! # The method
//!
//! The implementation follows CVODE (Hindmarsh et al., ACM TOMS 31, 2005; Byrne and Hindmarsh,
//! ACM TOMS 1, 1975) closely:
//!
//! * **Form.** Fixed-leading-coefficient BDF of orders 1 to 5 in *Nordsieck* form: the history is
//!   the array `z_j = h^j y^(j)(t_n) / j!`, `j = 0..=q`. A step predicts `z <- z P` (Pascal
//!   triangle), solves the corrector for `Δ = y_n - y_n^(0)`,
//!
//!   `G(Δ) = Δ - γ f(t_n, y_n^(0) + Δ) + z_1^(0)/l_1 = 0`,  `γ = h / l_1`,
//!
//!   and corrects `z <- z + Δ l`, where the vector `l` of the fixed-leading-coefficient form is
//!   rebuilt each step from the last `q` step sizes (CVODE's `cvSetBDF`). A step-size change by
//!   a factor `η` scales `z_j` by `η^j`; an order change adjusts `z` as `cvAdjustOrder` does.
//! * **Error estimate.** The local truncation error is `tq_2 ||Δ||` in the weighted RMS norm
//!   `||v|| = sqrt(mean((v_i w_i)^2))`, `w_i = 1 / (rtol |y_i| + atol_i)`, with `tq_2` the error
//!   constant of the variable-step formula (`cvSetTqBDF`). A step passes if it is `<= 1`.
//! * **Step and order selection.** After a successful step the step ratio for the current order is
//!   `η_q = 1 / ((6 E_q)^(1/(q+1)) + 1e-6)`. Once `q + 1` steps have been taken at order `q`, the
//!   estimates of orders `q - 1` (from `z_q`, safety factor 6) and `q + 1` (from the difference of
//!   successive corrections, safety factor 10) are formed too and the order with the largest `η`
//!   is chosen. The step changes only if `η >= 1.5`, at most by 10 (10^4 after the first step),
//!   and never above `h_max`.
//! * **Failures.** After an error-test failure the step is retried with
//!   `η = max(0.1, 1/((6 E)^(1/(q+1)) + 1e-6))` (at most 0.2 after two failures); after three the
//!   order is reduced, at order 1 the history is rebuilt from `f`; seven failures at one step are
//!   an error. A Newton convergence failure (or a refused / non-finite right-hand side) retries
//!   with `h/4`, after refreshing a stale Jacobian; ten at one step are an error.
//! * **Newton iteration.** Modified Newton with `M = I - γ J`. `J` is kept across steps and
//!   re-evaluated after 50 steps or when the iteration fails with a stale `J`; `M` is refactorised
//!   when `γ` changed by more than 30 % since the last factorisation, after 20 steps, or on
//!   failure. With a stale `γ` the correction is scaled by `2 / (1 + γ/γ_old)`. Each iteration
//!   updates the rate `c = max(0.3 c, ||δ_m|| / ||δ_{m-1}||)` and the iteration is accepted when
//!   `||δ_m|| min(1, c) <= 0.1 / tq_2` (a tenth of the error-test tolerance); it fails after
//!   `max_newton_iters` (3) iterations or if `||δ_m|| > 2 ||δ_{m-1}||`. Unlike CVODE, `c` is reset
//!   to 1 at each step, so a first iterate is accepted only if `||δ_0|| <= 0.1 / tq_2`: carrying a
//!   small rate over from earlier steps let stale-Jacobian iterates pass on OREGO and E5, the
//!   residual `z_1 - h f(y_n)` drifted and steps were rejected repeatedly. A *slow* rate is
//!   trusted instead of `min(1, c)`: for `c > 0.5` the test uses `0.5 c / (1 - c)` (the
//!   remaining error of an iteration converging linearly at rate `c`, scaled to be continuous
//!   at 0.5), no iterate passes at `c >= 1`, and after an iteration that ended with `c > 0.5`
//!   the next first iterate is not accepted on its own norm. A poor iteration matrix (an
//!   incomplete pattern, a wrong analytic entry) then costs iterations and steps, never
//!   accuracy (CVODE's `min(1, c)` accepts `||δ_m|| <= tol` at any rate). Corrections at the
//!   level of round-off (`1e-4` of the tolerance) pass whatever the rate.
//!   [`NewtonKind::FixedPoint`] replaces the linear solve by `δ = -G` for non-stiff problems.
//! * **Jacobians.** Analytic when [`OdeSystem::jacobian`] returns `Ok(true)`, otherwise by forward
//!   differences with Curtis-Powell-Reid column grouping (a greedy colouring of the column
//!   intersection graph of the pattern), so a banded system costs about its bandwidth in
//!   right-hand-side calls. See [`jacobian`].
//! * **Linear algebra.** Dense LU with partial pivoting, banded LU with partial pivoting (LAPACK
//!   `dgbtrf` storage) or sparse LU through `faer` with one symbolic analysis reused for every
//!   refactorisation; see [`linsolve`] and [`LinearSolverKind`].
//! * **Stability limit detection.** BDF3-5 are not A-stable: for eigenvalues `hλ` near the
//!   imaginary axis (undamped oscillations, waves) they amplify oscillatory modes, the error test
//!   then keeps the step small and the solution is polluted at high order. With
//!   [`BdfOptions::stability_limit_detection`] (on by default) the integrator looks for such a
//!   mode, in the spirit of CVODE's STALD but with a simpler test: at orders `q >= 3`, after
//!   `q + 5` steps at a constant step size and order, it fits the two-term recurrence
//!   `z_q(n+1) = a z_q(n) + b z_q(n-1)` to the last four Nordsieck vectors `z_q` (weighted least
//!   squares over all components). A mode `z_q(n) ~ Re(c R^n)` of the step's amplification
//!   factor `R` satisfies it with `a = 2 Re R`, `b = -|R|^2`. The order is reduced by one if the
//!   recurrence explains `z_q` (relative residual below 0.1: one mode dominates), `|R| > 1` (it
//!   grows at a fixed step) and `R` rotates by more than 0.45 rad per step (fewer than 14 steps
//!   per period, which an oscillation the error test resolves at order >= 3 does not need). The
//!   usual order selection may raise the order again later. Reductions are counted in
//!   [`Stats::stability_order_reductions`]. On `x' = -ω (y - cos t) - sin t`,
//!   `y' = ω (x - sin t) + cos t` with `ω = 1000` at `rtol = 1e-3` it cuts the steps from about
//!   63 000 to 400 and the error from `2e-2` to `5e-6`; on the stiff test set it is neutral; on
//!   some resolved-wave problems it costs up to 50 % more steps (false detections): turn it off
//!   there.
//! * **Dense output and events.** [`Bdf::interpolate`] evaluates the Nordsieck polynomial
//!   anywhere in the last step; [`Bdf::advance_to`] never shortens steps to hit output times
//!   (except that it never passes [`StepOptions::t_stop`]) and locates sign changes of the event
//!   functions by the Illinois method on that polynomial.
//!
//! # Using it on a large model
//!
//! * **Pattern.** Return the pattern of `df/dy` from [`OdeSystem::jacobian_pattern`] (it is
//!   queried once, in [`Bdf::new`]). Every entry that can be non-zero must be in it: a missing
//!   entry is treated as zero by the finite differences, Newton then converges slowly or not at
//!   all and the integrator crawls (tiny steps, many failures; the convergence test keeps the
//!   answer right). Extra entries only cost colours. The finite-difference Jacobian costs one
//!   rhs call per colour ([`Stats::jacobian_colors`]), i.e. about the maximum number of
//!   columns sharing a row. [`check_jacobian`] compares the pattern and an analytic Jacobian
//!   with central differences at a state and names the entries that disagree or are missing:
//!   run it once on a small instance of the model (it costs `2n` right-hand sides, `n^2`
//!   values).
//! * **Memory.** Without a pattern the iteration matrix is dense: `8 n^2` bytes for the factors,
//!   as much again for the Jacobian and twice that for its finite-difference index (Radau's
//!   complex matrix about 9 times the real one). The integrators estimate this before
//!   allocating and refuse a size beyond the available memory with
//!   [`OdeError::MatrixTooLarge`] (give the pattern, or a narrower band).
//! * **Solver choice.** `Auto` takes dense LU for `n <= 64` (or no pattern), banded LU when the
//!   pattern's `kl + ku <= 64` (order the unknowns so that coupled ones are close: interleave
//!   fields per particle / grid point), sparse LU otherwise (fill-reducing ordering and symbolic
//!   analysis once, numeric refactorisation about every 10 steps).
//! * **Domain.** Return an [`RhsError`] for states outside the model's domain: the step is
//!   retried smaller; finite differences try the other side of a bound. Build it with
//!   [`RhsError::from_source`] from the model's own error: if the integration fails on it,
//!   [`OdeError::rhs_source`] gives that error back (no side channel in the model needed).
//! * **Failures** are typed ([`OdeError`]): they name the time, step, order and the dominant
//!   components; a non-finite Jacobian entry is [`OdeError::NonFiniteJacobian`] with its row and
//!   column, a non-finite right-hand side [`OdeError::NonFiniteRhs`] with its component.
//! * **Changing the model between steps** through [`Bdf::system_mut`]: call
//!   [`Bdf::invalidate_jacobian`] if `df/dy` changed, and re-create the integrator (or restart
//!   from a snapshot with a new state) if `f` jumps.
//! * **Checkpoints.** [`Bdf::snapshot`] returns the integrator's state ([`BdfSnapshot`], the
//!   `Clone` type [`BdfState`] with named fields and the [`Stats`]; `Serialize`/`Deserialize`
//!   with the crate's `serde` feature, exact through any format); [`Bdf::from_snapshot`] with
//!   the same options and system continues bit for bit (the factorisation is recomputed from
//!   the saved Jacobian, which reproduces it exactly) and refuses a snapshot whose arrays do
//!   not fit or that was taken with other tolerances. [`Integrator::snapshot`] and
//!   [`Integrator::restore`] do the same for either method ([`Snapshot`]).
//!
//! # A sparse system with a pattern
//!
//! The heat equation `u_t = u_xx` on `n` points (Dirichlet ends), `f_i = (u_{i-1} - 2 u_i +
//! u_{i+1}) / dx^2`: its Jacobian is tridiagonal. With the pattern the finite-difference
//! Jacobian costs 3 right-hand sides (three colours) and the banded LU `O(n)`; without it,
//! `n` right-hand sides and a dense `n x n` LU. Check the pattern once on a small instance:
//!
//! ```
//! use msph::ode::{check_jacobian, Advance, Bdf, BdfOptions, JacobianCheckOptions, LinearSolverKind, OdeSystem, RhsError};
//! use msph::sparse::SparsityPattern;
//!
//! struct Heat(usize);
//! impl OdeSystem for Heat {
//!     fn len(&self) -> usize { self.0 }
//!     fn rhs(&mut self, _t: f64, u: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         let n = self.0;
//!         let c = ((n + 1) * (n + 1)) as f64;
//!         for i in 0..n {
//!             let left = if i > 0 { u[i - 1] } else { 0.0 };
//!             let right = if i + 1 < n { u[i + 1] } else { 0.0 };
//!             f[i] = c * (left - 2.0 * u[i] + right);
//!         }
//!         Ok(())
//!     }
//!     fn jacobian_pattern(&self) -> Option<SparsityPattern> {
//!         let n = self.0;
//!         SparsityPattern::from_rows(n, (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect()))
//!     }
//! }
//!
//! // The pattern holds every coupling (checked at a generic state of a small instance).
//! let u: Vec<f64> = (0..20).map(|i| (i as f64 * 0.3).sin()).collect();
//! let report = check_jacobian(&mut Heat(20), 0.0, &u, &JacobianCheckOptions::default()).unwrap();
//! assert!(report.is_ok(), "{report}");
//!
//! let n = 2000;
//! let u0: Vec<f64> = (0..n).map(|i| (std::f64::consts::PI * (i + 1) as f64 / (n + 1) as f64).sin()).collect();
//! let mut bdf = Bdf::new(Heat(n), 0.0, &u0, BdfOptions::default()).unwrap();
//! assert_eq!(bdf.linear_solver(), Some(LinearSolverKind::Banded));
//! let Advance::Reached { y, .. } = bdf.advance_to(0.01).unwrap() else { unreachable!() };
//! // The first sine mode decays as exp(-π² t) (up to the O(dx²) of the discretisation).
//! let decay = (-std::f64::consts::PI.powi(2) * 0.01).exp();
//! assert!((y[n / 2] - decay).abs() < 1e-4);
//! assert_eq!(bdf.stats().jacobian_colors, 3);
//! ```
//!
//! # Events
//!
//! [`OdeSystem::events`] gives functions `g_k(t, y)`; a sign change of one over a step is
//! located by the Illinois method on the dense output. [`OdeSystem::event_kind`] sets each one's
//! direction ([`EventDirection`]: rising, falling or both) and whether it is terminal
//! (`advance_to` returns [`Advance::Event`]) or only recorded (taken with
//! [`Bdf::take_events`] / [`Radau::take_events`]). After a terminal event the model may change
//! the state and continue the same integrator with [`Bdf::reset`] / [`Radau::reset`], which
//! restarts the step history at the event (order 1, a new initial step) and does not take the
//! state's leaving the root for a new event. A bouncing ball, ten bounces in one integrator:
//!
//! ```
//! use msph::ode::{Advance, Bdf, BdfOptions, EventDirection, EventKind, OdeSystem, RhsError, Tolerance};
//!
//! struct Ball;
//! impl OdeSystem for Ball {
//!     fn len(&self) -> usize { 2 } // height, velocity
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = y[1];
//!         f[1] = -9.81;
//!         Ok(())
//!     }
//!     fn num_events(&self) -> usize { 1 }
//!     fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) { g[0] = y[0]; }
//!     fn event_kind(&self, _k: usize) -> EventKind { EventKind::terminal(EventDirection::Falling) }
//! }
//!
//! let opts = BdfOptions::default().rtol(1e-8).atol(Tolerance::Scalar(1e-10));
//! let mut ball = Bdf::new(Ball, 0.0, &[10.0, 0.0], opts).unwrap();
//! let mut impacts = Vec::new();
//! while impacts.len() < 10 {
//!     match ball.advance_to(100.0).unwrap() {
//!         Advance::Event { t, y, .. } => {
//!             impacts.push(t);
//!             ball.reset(t, &[0.0, -0.8 * y[1]]).unwrap(); // bounce: lose 20 % of the speed
//!         }
//!         Advance::Reached { .. } => break,
//!     }
//! }
//! // First impact at sqrt(2 h / g), then flights of 2 v_k / g.
//! let v1 = (2.0f64 * 9.81 * 10.0).sqrt();
//! assert!((impacts[0] - v1 / 9.81).abs() < 1e-6);
//! assert!((impacts[1] - impacts[0] - 2.0 * 0.8 * v1 / 9.81).abs() < 1e-6);
//! ```
//!
//! An event function must be finite wherever it is evaluated: a NaN is
//! [`OdeError::NonFiniteEvent`] naming the function and the time (a root could hide behind it).
//!
//! # Dense output
//!
//! `advance_to(t_out)` steps past `t_out` and interpolates there; [`Bdf::interpolate`] /
//! [`Radau::interpolate`] evaluate the last step's polynomial anywhere in it. For output on a
//! whole interval, step with `step()` and interpolate each step's stretch:
//!
//! ```
//! use msph::ode::{Integrator, OdeSystem, Radau, RadauOptions, RhsError, Tolerance};
//!
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn len(&self) -> usize { 1 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = -y[0];
//!         Ok(())
//!     }
//! }
//! let opts = RadauOptions::with_tolerances(1e-8, Tolerance::Scalar(1e-10));
//! let mut r = Radau::new(Decay, 0.0, &[1.0], opts).unwrap();
//! let grid: Vec<f64> = (0..=100).map(|i| i as f64 * 0.05).collect(); // [0, 5]
//! let mut out = Vec::new();
//! let mut y = [0.0];
//! let mut next = 0;
//! while next < grid.len() {
//!     if grid[next] <= r.t() {
//!         if r.stats().steps == 0 { y[0] = r.y()[0]; } else { r.interpolate(grid[next], &mut y).unwrap(); }
//!         out.push(y[0]);
//!         next += 1;
//!     } else {
//!         r.step().unwrap();
//!     }
//! }
//! for (t, y) in grid.iter().zip(&out) {
//!     assert!((y - (-t).exp()).abs() < 1e-6);
//! }
//! ```
//!
//! # Snapshot and resume
//!
//! `snapshot()` returns the whole state ([`BdfState`], [`RadauState`]: opaque, with accessors
//! for its time, solution and counters); `from_snapshot` with the same system and options
//! continues bit for bit. With the crate's `serde` feature the states serialise, every `f64` as
//! the `u64` of its bit pattern, so any format (JSON included) keeps them exact:
//!
//! ```
//! # #[cfg(feature = "serde")] {
//! use msph::ode::{Bdf, BdfOptions, BdfSnapshot, test_problems::Rober};
//!
//! let mut a = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], BdfOptions::default()).unwrap();
//! a.advance_to(1.0).unwrap();
//! let text = serde_json::to_string(&a.snapshot()).unwrap(); // written to disk, read back
//! let snap: BdfSnapshot = serde_json::from_str(&text).unwrap();
//! let mut b = Bdf::from_snapshot(Rober, snap, BdfOptions::default()).unwrap();
//! a.advance_to(100.0).unwrap();
//! b.advance_to(100.0).unwrap();
//! assert_eq!(a.y(), b.y()); // bit for bit
//! # }
//! ```
//!
//! # Example
//!
//! The Robertson chemical kinetics problem to `t = 40`:
//!
//! ```
//! use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};
//!
//! struct Robertson;
//! impl OdeSystem for Robertson {
//!     fn len(&self) -> usize { 3 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
//!         f[2] = 3e7 * y[1] * y[1];
//!         f[1] = -f[0] - f[2];
//!         Ok(())
//!     }
//! }
//!
//! // The tolerances of CVODE's cvRoberts_dns example.
//! let atol = Tolerance::PerComponent(vec![1e-8, 1e-14, 1e-6]);
//! let opts = BdfOptions::default().rtol(1e-4).atol(atol);
//! let mut bdf = Bdf::new(Robertson, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
//! let Advance::Reached { y, .. } = bdf.advance_to(40.0).unwrap() else { unreachable!() };
//! // y1(40) = 0.715827...; the global error is a few times rtol.
//! assert!((y[0] - 0.7158271).abs() < 1e-3);
//! assert!(bdf.stats().steps < 150);
//! ```

use crate::sparse::SparsityPattern;

mod advance;
mod bdf;
mod error;
mod events;
mod integrator;
pub mod jacobian;
pub mod jacobian_check;
pub mod linsolve;
mod options;
pub mod radau;
#[cfg(feature = "serde")]
mod serde_bits;
pub mod test_problems;

pub use advance::Advance;
pub use bdf::{Bdf, BdfOptions, BdfSnapshot, BdfState, NewtonKind, Stats};
pub use error::{OdeError, RhsError};
pub use events::{EventDirection, EventKind, EventRecord};
pub use integrator::{Integrator, Snapshot};
pub use jacobian_check::{check_jacobian, JacobianCheckOptions, JacobianEntry, JacobianReport};
pub use options::{LinearSolverKind, StepOptions, Tolerance};
pub use radau::{Concurrency, Radau, RadauOptions, RadauSnapshot, RadauState};

/// Unit roundoff of `f64`.
pub(crate) const UROUND: f64 = f64::EPSILON;

/// A system of ODEs `y' = f(t, y)`.
pub trait OdeSystem {
    /// Number of unknowns.
    fn len(&self) -> usize;
    /// Whether the system has no unknowns.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Evaluates `dydt = f(t, y)`. May refuse a state with an [`RhsError`].
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError>;
    /// Sparsity pattern of `df/dy` (CSR, `len x len`). `None` = dense.
    ///
    /// It is queried once, when the integrator is built. It must contain every entry the analytic
    /// Jacobian fills, and for finite differences every entry that can be non-zero (a missing
    /// entry is silently treated as zero, which slows or breaks Newton convergence).
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        None
    }
    /// Analytic Jacobian: fill `values` (one per entry of [`Self::jacobian_pattern`], in CSR
    /// order; or `n*n` row-major when the pattern is `None`). Return `Ok(false)` if not provided
    /// (then finite differences are used).
    fn jacobian(&mut self, _t: f64, _y: &[f64], _values: &mut [f64]) -> Result<bool, RhsError> {
        Ok(false)
    }
    /// Number of event functions `g_k(t, y)` whose sign changes are located.
    fn num_events(&self) -> usize {
        0
    }
    /// Evaluates the event functions `g_k(t, y)`, `k < num_events()`. They must be finite
    /// wherever the integrator evaluates them (a non-finite value is
    /// [`OdeError::NonFiniteEvent`]).
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
    /// The direction and terminal flag of event function `index` (default: both directions,
    /// terminal). Queried once, when the integrator is built.
    fn event_kind(&self, _index: usize) -> EventKind {
        EventKind::default()
    }
}

/// A boxed system (e.g. `Box<dyn OdeSystem>`) is a system.
impl<T: OdeSystem + ?Sized> OdeSystem for Box<T> {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        (**self).rhs(t, y, dydt)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        (**self).jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        (**self).jacobian(t, y, values)
    }
    fn num_events(&self) -> usize {
        (**self).num_events()
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        (**self).events(t, y, g)
    }
    fn event_kind(&self, index: usize) -> EventKind {
        (**self).event_kind(index)
    }
}

/// A mutable reference to a system is a system, so the caller can keep ownership.
impl<T: OdeSystem + ?Sized> OdeSystem for &mut T {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        (**self).rhs(t, y, dydt)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        (**self).jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        (**self).jacobian(t, y, values)
    }
    fn num_events(&self) -> usize {
        (**self).num_events()
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        (**self).events(t, y, g)
    }
    fn event_kind(&self, index: usize) -> EventKind {
        (**self).event_kind(index)
    }
}

/// The weighted RMS norm `sqrt(mean((v_i w_i)^2))`.
pub(crate) fn wrms(v: &[f64], w: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let s: f64 = v.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum();
    (s / v.len() as f64).sqrt()
}

/// Indices of the (up to) 3 largest `|v_i w_i|`, largest first.
pub(crate) fn worst_components(v: &[f64], w: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    let key = |i: usize| {
        let x = (v[i] * w[i]).abs();
        if x.is_nan() {
            f64::INFINITY
        } else {
            x
        }
    };
    idx.sort_by(|&a, &b| {
        key(b)
            .partial_cmp(&key(a))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    idx.truncate(3);
    idx
}
