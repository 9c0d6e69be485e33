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
//!   residual `z_1 - h f(y_n)` drifted and steps were rejected repeatedly.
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
//!   (except that it never passes [`BdfOptions::t_stop`]) and locates sign changes of the event
//!   functions by the Illinois method on that polynomial.
//!
//! # Using it on a large model
//!
//! * **Pattern.** Return the pattern of `df/dy` from [`OdeSystem::jacobian_pattern`] (it is
//!   queried once, in [`Bdf::new`]). Every entry that can be non-zero must be in it: a missing
//!   entry is silently treated as zero by the finite differences, Newton then converges slowly
//!   or not at all and the integrator crawls (tiny steps, many failures). Extra entries only cost
//!   colours. The finite-difference Jacobian costs one rhs call per colour
//!   ([`Stats::jacobian_colors`]), i.e. about the maximum number of columns sharing a row.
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
//!   with the crate's `serde` feature); [`Bdf::from_snapshot`] with the same options and system
//!   continues bit for bit (the factorisation is recomputed from the saved Jacobian, which
//!   reproduces it exactly) and refuses a snapshot whose arrays do not fit.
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
//! let opts = BdfOptions { rtol: 1e-4, atol, ..Default::default() };
//! let mut bdf = Bdf::new(Robertson, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
//! let Advance::Reached { y, .. } = bdf.advance_to(40.0).unwrap() else { unreachable!() };
//! // y1(40) = 0.715827...; the global error is a few times rtol.
//! assert!((y[0] - 0.7158271).abs() < 1e-3);
//! assert!(bdf.stats().steps < 150);
//! ```

use crate::sparse::SparsityPattern;

mod bdf;
mod error;
mod events;
mod integrator;
pub mod jacobian;
pub mod linsolve;
pub mod radau;
pub mod test_problems;

pub use bdf::{
    Advance, Bdf, BdfOptions, BdfSnapshot, BdfState, LinearSolverKind, NewtonKind, Stats, Tolerance,
};
pub use error::{OdeError, RhsError};
pub use integrator::Integrator;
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
    /// Evaluates the event functions `g_k(t, y)`, `k < num_events()`.
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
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
