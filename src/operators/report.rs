//! What a build reports: [`ParticleReport`] per stencil and the [`BuildSummary`] of the counts a
//! user must not miss.

use super::MomentSystem;
#[cfg(doc)]
use super::{IllConditioned, Operators, PoorQuality, Stability};

/// What the build found at one stencil (a particle, or a target point).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ParticleReport {
    /// Neighbours in its support (itself and ghosts included).
    pub neighbours: usize,
    /// The lowest Taylor order any output was built at here (below the requested order only
    /// under [`IllConditioned::FallBack`]; the boundary fit of [`MomentSystem::BoundaryFit`]
    /// counts as the requested order, which it reproduces and one more).
    pub order: usize,
    /// The 1-norm condition estimate of the (row-equilibrated, scaled) moment matrix solved.
    pub condition: f64,
    /// The truncation-bound factor `q = sum_j |h^d w_j| |xi_j|^{p+1}` over its lattice value,
    /// the largest over the outputs (1 at the centre of a lattice with `h = 1.5 Delta`; NaN for
    /// a fallback). It predicts the error where the condition estimate does not: a lopsided
    /// support has a modest condition and a large `q`.
    pub quality: f64,
    /// `max |sum_j h^d w_j Theta_beta(xi_j) - c_beta|`: how well the weights reproduce the basis
    /// (round-off, about `condition * 1e-16`).
    pub moment_residual: f64,
    /// `h` used over the rule's `h` (1 unless the adaptive step enlarged the support).
    pub growth: f64,
    /// The smoothing length used.
    pub h: f64,
    /// Whether the quality still exceeds the limit (kept under [`PoorQuality::Report`]).
    pub poor: bool,
    /// The normalised first moment of the support ([`MomentSystem`]; NaN for a fallback).
    pub first_moment: f64,
    /// The third moment of the order-2 second-derivative weights solved by Eq. 2.5,
    /// `t = |sum_j h^2 w_j |xi_j|^2 xi_j|` (`xi_j = (x_j - x_i) / h`): the size of the leading,
    /// `O(h)`, truncation term of the Laplacian, zero on a symmetric support (a lattice
    /// interior), about 0.6 on a lattice wall ([`MomentSystem::TruncationFit`]). NaN without a
    /// second-derivative output at order 2, or for a fallback.
    pub third_moment: f64,
    /// Whether the least-squares form of the moment system, or the boundary fit, was solved
    /// ([`MomentSystem`]).
    pub least_squares: bool,
    /// The Gershgorin indicator of the Laplacian row, `(w_ii + sum_{j != i} |w_ij|) / |w_ii|`
    /// after the stability pass ([`Stability`]): at most 0 when no neighbour weight is negative
    /// (the row's disc lies in the closed left half-plane), twice the negative weight over the
    /// diagonal otherwise, infinite for a diagonal that is not negative. NaN without a
    /// Laplacian output, or at target points.
    pub gershgorin: f64,
    /// Whether the Laplacian row was replaced by the positive least-norm stencil
    /// ([`Stability::Positive`]).
    pub positive: bool,
    /// Whether the Laplacian row has no positive stencil because its support lies in a closed
    /// half-space through the particle (a wall row, which a boundary condition replaces); set
    /// by the stability pass where it found no positive stencil.
    pub one_sided: bool,
}

impl ParticleReport {
    /// The report of an order-`p` solve `sv` over `neighbours` points with the support grown
    /// by `growth` from the rule's `h0`.
    pub(super) fn solved(
        sv: &super::stencil::Solved,
        neighbours: usize,
        p: usize,
        h0: f64,
        growth: f64,
        poor: bool,
    ) -> Self {
        Self {
            neighbours,
            order: p,
            condition: sv.condition,
            quality: sv.quality,
            moment_residual: sv.residual,
            growth,
            h: h0 * growth,
            poor,
            first_moment: sv.first_moment,
            third_moment: sv.third_moment,
            least_squares: sv.least_squares,
            gershgorin: f64::NAN,
            positive: false,
            one_sided: false,
        }
    }

    pub(super) fn placeholder() -> Self {
        Self {
            neighbours: 0,
            order: 0,
            condition: 0.0,
            quality: f64::NAN,
            moment_residual: 0.0,
            growth: 1.0,
            h: 0.0,
            poor: false,
            first_moment: f64::NAN,
            third_moment: f64::NAN,
            least_squares: false,
            gershgorin: f64::NAN,
            positive: false,
            one_sided: false,
        }
    }
}

/// The counts of a build a user must not miss ([`Operators::summary`]; its `Display` is one
/// paragraph).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct BuildSummary {
    /// Stencils built (particles, or target points).
    pub stencils: usize,
    /// Stencils whose support the adaptive step enlarged.
    pub enlarged: usize,
    /// Stencils with an output at a lower order ([`IllConditioned::FallBack`]).
    pub fell_back: usize,
    /// Stencils whose quality still exceeds the limit ([`PoorQuality::Report`]).
    pub poor: usize,
    /// Stencils solved by the least-squares form of the moment system or the boundary fit
    /// ([`MomentSystem`]).
    pub least_squares: usize,
    /// Stencils whose first (or third) moment exceeds the fit's threshold but where no fit
    /// passed: they keep Eq. 2.5 ([`MomentSystem::BoundaryFit`],
    /// [`MomentSystem::TruncationFit`]).
    pub unfitted: usize,
    /// The moment system asked for.
    pub system: MomentSystem,
    /// The worst quality and the stencil that has it.
    pub worst_quality: (f64, usize),
    /// The largest condition estimate and the stencil that has it.
    pub worst_condition: (f64, usize),
    /// The largest growth of h and the stencil that has it.
    pub max_growth: (f64, usize),
    /// Laplacian rows replaced by the positive stencil ([`Stability::Positive`]).
    pub positive: usize,
    /// Laplacian rows whose Gershgorin disc still reaches into the right half-plane
    /// ([`ParticleReport::gershgorin`] above round-off): rows with no positive stencil on their
    /// largest support (on a wall, where a boundary condition replaces them), or every row with
    /// negative weights under [`Stability::Report`].
    pub not_positive: usize,
    /// Of the rows counted in [`Self::not_positive`], those whose support is not one-sided
    /// ([`ParticleReport::one_sided`]; not on a wall): the rows a user must look at. Under
    /// [`Stability::Report`] no row is tested and every row counted in [`Self::not_positive`]
    /// is counted here.
    pub not_positive_interior: usize,
    /// The largest Gershgorin indicator and the stencil that has it (NaN without a Laplacian).
    pub worst_gershgorin: (f64, usize),
    /// Mean neighbours per stencil.
    pub mean_neighbours: f64,
    /// Wall time of the support stage (rule, ghosts, neighbour search), seconds; zero when a
    /// [`crate::support::Support`] was given.
    pub search_seconds: f64,
    /// Wall time of the solves (and enlargement), seconds.
    pub solve_seconds: f64,
}

impl BuildSummary {
    pub(super) fn from_reports(
        r: &[ParticleReport],
        search_seconds: f64,
        solve_seconds: f64,
        order: usize,
        system: MomentSystem,
    ) -> Self {
        let argmax = |f: &dyn Fn(&ParticleReport) -> f64| {
            r.iter()
                .enumerate()
                .map(|(i, p)| (f(p), i))
                .filter(|(v, _)| !v.is_nan())
                .fold(
                    (f64::NAN, 0),
                    |a, b| if a.0.is_nan() || b.0 > a.0 { b } else { a },
                )
        };
        Self {
            stencils: r.len(),
            enlarged: r.iter().filter(|p| p.growth > 1.0).count(),
            fell_back: r.iter().filter(|p| p.order < order).count(),
            poor: r.iter().filter(|p| p.poor).count(),
            least_squares: r.iter().filter(|p| p.least_squares).count(),
            unfitted: system.fit_thresholds().map_or(0, |(tm, tt)| {
                r.iter()
                    .filter(|p| (p.first_moment > tm || p.third_moment > tt) && !p.least_squares)
                    .count()
            }),
            system,
            worst_quality: argmax(&|p| p.quality),
            worst_condition: argmax(&|p| p.condition),
            max_growth: argmax(&|p| p.growth),
            positive: r.iter().filter(|p| p.positive).count(),
            not_positive: r.iter().filter(|p| p.gershgorin > 1e-12).count(),
            not_positive_interior: r
                .iter()
                .filter(|p| p.gershgorin > 1e-12 && !p.one_sided)
                .count(),
            worst_gershgorin: argmax(&|p| p.gershgorin),
            mean_neighbours: r.iter().map(|p| p.neighbours as f64).sum::<f64>()
                / r.len().max(1) as f64,
            search_seconds,
            solve_seconds,
        }
    }
}

impl std::fmt::Display for BuildSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} stencils, {:.1} neighbours each: {} by least squares ({:?}; {} truncated left unfitted), {} enlarged (largest growth {:.2} at {}), {} fell back to a lower order, {} of poor quality; worst quality {:.3} at {}, worst condition {:.3e} at {}; {} Laplacian rows refitted positive, {} not positive ({} off the walls), worst Gershgorin indicator {:.3e} at {}",
            self.stencils,
            self.mean_neighbours,
            self.least_squares,
            self.system,
            self.unfitted,
            self.enlarged,
            self.max_growth.0,
            self.max_growth.1,
            self.fell_back,
            self.poor,
            self.worst_quality.0,
            self.worst_quality.1,
            self.worst_condition.0,
            self.worst_condition.1,
            self.positive,
            self.not_positive,
            self.not_positive_interior,
            self.worst_gershgorin.0,
            self.worst_gershgorin.1
        )
    }
}
