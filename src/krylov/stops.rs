//! The typed stops shared by the solvers (one process or distributed: the tests are taken on
//! norms from [`KrylovSpace::dot`](super::KrylovSpace::dot), so every rank stops alike):
//!
//! - divergence ([`DivergenceWatch`], BiCGSTAB): the residual first above `F ||r_0||` at
//!   iteration `k` ([`KrylovOptions::divergence_factor`]) stops the solve at iteration `2 k`
//!   if it has not converged by then (at once if the residual overflows). A transient peak
//!   (BiCGSTAB's residual is not monotone) is given as many iterations to converge as it took
//!   to appear; that it must converge, not merely come back under the limit, is the residual
//!   gap: a peak of `F ||r_0||` leaves the recurrence with a rounding error of about
//!   `eps F ||r_0||` (Sleijpen and van der Vorst, 1996), so at `F = 1e6` no tolerance below
//!   about `1e-10` can be met after it;
//! - stagnation ([`stagnated`], GMRES): a full restart cycle ending with the residual above
//!   `s` times its start ([`KrylovOptions::stagnation_ratio`]).

use super::{KrylovError, KrylovOptions};

/// The divergence test of one solve: feed it every iteration's residual norm.
#[derive(Clone, Debug)]
pub(crate) struct DivergenceWatch {
    /// `F ||r_0||`.
    limit: f64,
    factor: f64,
    /// `||r_0||`.
    r0: f64,
    /// The first iteration above the limit.
    first: Option<usize>,
}

impl DivergenceWatch {
    /// The watch of a solve whose initial residual norm is `r0`.
    pub(crate) fn new(opts: &KrylovOptions, r0: f64) -> Self {
        Self {
            limit: opts.divergence_factor * r0,
            factor: opts.divergence_factor,
            r0,
            first: None,
        }
    }

    /// Whether the residual norm `rnorm` of iteration `iteration` ends the solve as diverged:
    /// `Some(k)` with `k` the first iteration above the limit, once `iteration >= 2 k` or the
    /// norm is not finite. A non-finite norm before any excess returns `None` (the caller
    /// reports a breakdown: nothing grew, a scalar failed).
    pub(crate) fn diverged(&mut self, iteration: usize, rnorm: f64) -> Option<usize> {
        match self.first {
            None => {
                if rnorm.is_finite() && rnorm > self.limit {
                    self.first = Some(iteration);
                }
                None
            }
            Some(k) => (iteration >= 2 * k || !rnorm.is_finite()).then_some(k),
        }
    }

    /// The error, with `residual` the true residual norm at the stop.
    pub(crate) fn error(
        &self,
        method: &'static str,
        iteration: usize,
        first_exceeded: usize,
        residual: f64,
    ) -> KrylovError {
        let r0 = self.r0;
        KrylovError::Diverged {
            method,
            iteration,
            first_exceeded,
            residual: if residual.is_finite() {
                residual / r0.max(f64::MIN_POSITIVE)
            } else {
                f64::INFINITY
            },
            factor: self.factor,
        }
    }
}

/// Whether a full restart cycle that began at residual norm `start` and ended at `end`
/// stagnated: `end > s start` (`s` the stagnation ratio).
pub(crate) fn stagnated(opts: &KrylovOptions, start: f64, end: f64) -> bool {
    end > opts.stagnation_ratio * start
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn divergence_waits_until_twice_the_first_excess() {
        let opts = KrylovOptions::default();
        let mut w = DivergenceWatch::new(&opts, 1.0);
        assert_eq!(w.diverged(1, 10.0), None);
        // First above 1e6 at iteration 5: not yet diverged.
        assert_eq!(w.diverged(5, 2e6), None);
        assert_eq!(w.diverged(9, 3e6), None);
        // Iteration 2k = 10: diverged, naming iteration 5, whatever the residual there.
        assert_eq!(w.diverged(10, 3.0), Some(5));
        // Non-finite after an excess: at once; before one, left to the caller (breakdown).
        let mut w = DivergenceWatch::new(&opts, 1.0);
        assert_eq!(w.diverged(3, f64::NAN), None);
        assert_eq!(w.diverged(4, 5e6), None);
        assert_eq!(w.diverged(5, f64::INFINITY), Some(4));
        let e = w.error("BiCGSTAB", 5, 4, f64::INFINITY);
        assert!(matches!(e, KrylovError::Diverged { residual, .. } if residual.is_infinite()));
        // Off.
        let mut w = DivergenceWatch::new(&opts.clone().divergence_factor(f64::INFINITY), 1.0);
        assert_eq!(w.diverged(1, 1e300), None);
        assert_eq!(w.diverged(2, 1e300), None);
    }

    #[test]
    fn stagnation_compares_with_the_ratio() {
        let opts = KrylovOptions::default();
        assert!(stagnated(&opts, 1.0, 0.995));
        assert!(!stagnated(&opts, 1.0, 0.98));
        let off = opts.stagnation_ratio(f64::INFINITY);
        assert!(!stagnated(&off, 1.0, 1.0));
    }
}
