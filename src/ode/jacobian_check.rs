//! A check of a system's Jacobian and sparsity pattern against central finite differences at
//! one state ([`check_jacobian`]).
//!
//! The integrators trust [`OdeSystem::jacobian_pattern`] and [`OdeSystem::jacobian`]: an entry
//! missing from the pattern is treated as zero by the finite differences, a wrong analytic entry
//! is used as given. Neither falsifies the solution (the Newton iteration's convergence test
//! catches the poor iteration matrix), but both can cost hundreds of times the steps, silently.
//! The check compares, column by column, the dense central difference
//!
//! `J_ij ≈ (f_i(y + σ_j e_j) - f_i(y - σ_j e_j)) / (2 σ_j)`,  `σ_j = u^{1/3} max(|y_j|, s_j)`
//!
//! (truncation error `O(σ_j^2)`, `u` the unit roundoff, `s_j` the component's typical size)
//! with the analytic Jacobian on its pattern (if the system has one) and with the pattern (an
//! entry outside it that is not zero). Two values disagree if
//! `|J_ij - J̃_ij| > rel_tol max(|J_ij|, |J̃_ij|) + ν_ij`, with `ν_ij` the round-off of the
//! difference quotient, `ν_ij = 100 u max(|f_i(y ± σ_j e_j)|) / σ_j`.
//!
//! It costs `2n` right-hand-side evaluations and `n^2` values: run it once on a small instance
//! of the model, at a state inside the run (at the initial state many couplings may vanish,
//! e.g. a species of zero concentration, and would not show).
//!
//! ```
//! use msph::ode::{check_jacobian, JacobianCheckOptions, OdeSystem, RhsError};
//!
//! /// `y0' = -y0 + y1^2`, `y1' = -10 y1`, with a wrong sign in `df0/dy1`.
//! struct Sys;
//! impl OdeSystem for Sys {
//!     fn len(&self) -> usize { 2 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
//!         f[0] = -y[0] + y[1] * y[1];
//!         f[1] = -10.0 * y[1];
//!         Ok(())
//!     }
//!     fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
//!         j.copy_from_slice(&[-1.0, -2.0 * y[1], 0.0, -10.0]); // should be +2 y1
//!         Ok(true)
//!     }
//! }
//! let report = check_jacobian(&mut Sys, 0.0, &[1.0, 0.5], &JacobianCheckOptions::default()).unwrap();
//! assert!(!report.is_ok());
//! assert_eq!((report.disagreeing[0].row, report.disagreeing[0].column), (0, 1));
//! println!("{report}"); // names df[0]/dy[1]: given -1, finite differences 1
//! ```

use super::{OdeError, OdeSystem, Tolerance};
use crate::sparse::SparsityPattern;

/// Options of [`check_jacobian`] (built from `Default` with the setters, named after the fields).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct JacobianCheckOptions {
    /// Relative disagreement above which an entry is reported (default `1e-4`; the central
    /// difference's truncation error is about `u^{2/3} ≈ 4e-11` relative on smooth functions).
    pub rel_tol: f64,
    /// Typical size `s_j` of each component, the floor of the increment `σ_j` where `y_j` is
    /// near zero (default `Scalar(1e-6)`).
    pub typical: Tolerance,
    /// At most this many entries of each kind are kept in the report (default 100; the
    /// counts are complete).
    pub max_reported: usize,
}

impl Default for JacobianCheckOptions {
    fn default() -> Self {
        Self {
            rel_tol: 1e-4,
            typical: Tolerance::Scalar(1e-6),
            max_reported: 100,
        }
    }
}

impl JacobianCheckOptions {
    crate::ode::options::option_setters! {
        /// Sets [`JacobianCheckOptions::rel_tol`].
        rel_tol(rel_tol): f64;
        /// Sets [`JacobianCheckOptions::typical`].
        typical(typical): Tolerance;
        /// Sets [`JacobianCheckOptions::max_reported`].
        max_reported(max_reported): usize;
    }
}

/// One entry `df[row]/dy[column]` of a [`JacobianReport`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianEntry {
    /// The component of `f`.
    pub row: usize,
    /// The component of `y`.
    pub column: usize,
    /// The system's value (0 for an entry missing from the pattern).
    pub given: f64,
    /// The central finite difference.
    pub finite_difference: f64,
}

/// What [`check_jacobian`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct JacobianReport {
    /// Number of unknowns.
    pub n: usize,
    /// Whether the system has an analytic Jacobian ([`OdeSystem::jacobian`] returned `true`).
    pub analytic: bool,
    /// Whether the system has a pattern ([`OdeSystem::jacobian_pattern`]).
    pub has_pattern: bool,
    /// Entries of the analytic Jacobian that disagree with the finite differences (largest
    /// disagreement first, at most `max_reported`).
    pub disagreeing: Vec<JacobianEntry>,
    /// How many entries disagree.
    pub disagreeing_count: usize,
    /// Non-zero entries of the finite differences outside the pattern (largest first, at
    /// most `max_reported`).
    pub missing_from_pattern: Vec<JacobianEntry>,
    /// How many entries are missing from the pattern.
    pub missing_count: usize,
    /// Right-hand-side evaluations made.
    pub rhs_calls: usize,
}

impl JacobianReport {
    /// Whether nothing disagrees and nothing is missing from the pattern.
    pub fn is_ok(&self) -> bool {
        self.disagreeing_count == 0 && self.missing_count == 0
    }
}

impl std::fmt::Display for JacobianReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_ok() {
            return write!(
                f,
                "Jacobian check of {} unknowns: {} agrees with finite differences{}",
                self.n,
                if self.analytic {
                    "the analytic Jacobian"
                } else {
                    "no analytic Jacobian; the pattern"
                },
                if self.has_pattern {
                    ", no entry missing from the pattern"
                } else {
                    ""
                }
            );
        }
        writeln!(f, "Jacobian check of {} unknowns:", self.n)?;
        if self.disagreeing_count > 0 {
            writeln!(
                f,
                "  {} analytic entries disagree with finite differences (fix OdeSystem::jacobian):",
                self.disagreeing_count
            )?;
            for e in &self.disagreeing {
                writeln!(
                    f,
                    "    df[{}]/dy[{}]: given {:e}, finite differences {:e}",
                    e.row, e.column, e.given, e.finite_difference
                )?;
            }
        }
        if self.missing_count > 0 {
            writeln!(
                f,
                "  {} non-zero entries are missing from the pattern (add them to OdeSystem::jacobian_pattern):",
                self.missing_count
            )?;
            for e in &self.missing_from_pattern {
                writeln!(
                    f,
                    "    df[{}]/dy[{}]: finite differences {:e}",
                    e.row, e.column, e.finite_difference
                )?;
            }
        }
        Ok(())
    }
}

/// Compares the system's Jacobian and pattern with central finite differences at `(t, y)`
/// (see the [module documentation](self)).
///
/// # Errors
/// [`OdeError::BadInput`] for a `y` of the wrong length, a non-finite `y` or a pattern of the
/// wrong size; [`OdeError::InitialRhs`] if the right-hand side refuses a perturbed state or
/// returns a non-finite value there (the message names the column).
pub fn check_jacobian<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64],
    opts: &JacobianCheckOptions,
) -> Result<JacobianReport, OdeError> {
    let n = sys.len();
    if y.len() != n {
        return Err(OdeError::bad(format!(
            "y has {} components, the system {n}",
            y.len()
        )));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(OdeError::bad(format!("y[{i}] = {} is not finite", y[i])));
    }
    let pattern = sys.jacobian_pattern();
    if let Some(p) = &pattern
        && (p.nrows() != n || p.ncols() != n)
    {
        return Err(OdeError::bad(format!(
            "Jacobian pattern is {}x{}, the system has {n} unknowns",
            p.nrows(),
            p.ncols()
        )));
    }
    let mut given = vec![0.0; pattern.as_ref().map_or(n * n, SparsityPattern::nnz)];
    let analytic = sys
        .jacobian(t, y, &mut given)
        .map_err(|e| rhs_failure(t, format!("the analytic Jacobian refused y: {e}"), Some(e)))?;
    let (fd, noise, rhs_calls) = central_differences(sys, t, y, opts)?;
    let mut disagreeing = Vec::new();
    let mut missing = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let d = fd[i * n + j];
            let pos = match &pattern {
                Some(p) => p.find(i, j),
                None => Some(i * n + j),
            };
            let nu = noise[i * n + j];
            match pos {
                Some(k) if analytic => {
                    let g = given[k];
                    let gap = (g - d).abs();
                    // A NaN gap (a non-finite given value) disagrees too.
                    let agrees = gap <= opts.rel_tol * g.abs().max(d.abs()) + nu;
                    if !agrees {
                        disagreeing.push((gap, entry(i, j, g, d)));
                    }
                }
                Some(_) => {}
                None => {
                    if d.abs() > nu {
                        missing.push((d.abs(), entry(i, j, 0.0, d)));
                    }
                }
            }
        }
    }
    let (disagreeing_count, missing_count) = (disagreeing.len(), missing.len());
    Ok(JacobianReport {
        n,
        analytic,
        has_pattern: pattern.is_some(),
        disagreeing: largest(disagreeing, opts.max_reported),
        disagreeing_count,
        missing_from_pattern: largest(missing, opts.max_reported),
        missing_count,
        rhs_calls,
    })
}

fn entry(row: usize, column: usize, given: f64, finite_difference: f64) -> JacobianEntry {
    JacobianEntry {
        row,
        column,
        given,
        finite_difference,
    }
}

/// The `max` entries with the largest key, largest first (NaN first).
fn largest(mut v: Vec<(f64, JacobianEntry)>, max: usize) -> Vec<JacobianEntry> {
    let key = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    v.sort_by(|a, b| key(b.0).total_cmp(&key(a.0)));
    v.into_iter().take(max).map(|(_, e)| e).collect()
}

fn rhs_failure(t: f64, message: String, source: Option<super::RhsError>) -> OdeError {
    OdeError::InitialRhs { t, message, source }
}

/// The dense central differences (row-major), their round-off estimates `ν_ij`, and the
/// number of right-hand-side calls.
fn central_differences<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64],
    opts: &JacobianCheckOptions,
) -> Result<(Vec<f64>, Vec<f64>, usize), OdeError> {
    let n = y.len();
    let u = f64::EPSILON;
    let cbrt_u = u.cbrt();
    let mut fd = vec![0.0; n * n];
    let mut noise = vec![0.0; n * n];
    let (mut yp, mut fp, mut fm) = (y.to_vec(), vec![0.0; n], vec![0.0; n]);
    let mut calls = 0;
    for j in 0..n {
        let s = if let Tolerance::PerComponent(v) = &opts.typical
            && v.len() != n
        {
            return Err(OdeError::bad(format!(
                "typical has {} components, the system {n}",
                v.len()
            )));
        } else {
            opts.typical.get(j).abs()
        };
        let sigma = cbrt_u * y[j].abs().max(s);
        let (plus, minus) = (y[j] + sigma, y[j] - sigma);
        let width = plus - minus;
        for (side, out) in [(plus, &mut fp), (minus, &mut fm)] {
            yp[j] = side;
            calls += 1;
            sys.rhs(t, &yp, out).map_err(|e| {
                rhs_failure(
                    t,
                    format!("the right-hand side refused y perturbed in column {j}: {e}"),
                    Some(e),
                )
            })?;
            if let Some(i) = out.iter().position(|v| !v.is_finite()) {
                return Err(rhs_failure(
                    t,
                    format!("f[{i}] is not finite at y perturbed in column {j}"),
                    None,
                ));
            }
        }
        yp[j] = y[j];
        for i in 0..n {
            fd[i * n + j] = (fp[i] - fm[i]) / width;
            noise[i * n + j] = 100.0 * u * fp[i].abs().max(fm[i].abs()) / (0.5 * width);
        }
    }
    Ok((fd, noise, calls))
}
