//! The typed errors of the operator core.
//!
//! Every error names the particle it concerns, the offending value and what to change, so that
//! a user with a million particles can find the one that failed.

use thiserror::Error;

/// Why a cloud, a neighbour search or an operator could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MsphError {
    /// A coordinate is NaN or infinite.
    #[error("particle {particle}: coordinate {axis} is {value}, not finite; give every particle finite coordinates")]
    NonFinitePosition {
        /// Index of the particle.
        particle: usize,
        /// The axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The value found.
        value: f64,
    },
    /// A smoothing length is zero, negative or not finite.
    #[error("particle {particle}: smoothing length h = {value} is not a positive finite number; give every particle h > 0")]
    BadSmoothingLength {
        /// Index of the particle.
        particle: usize,
        /// The value found.
        value: f64,
    },
    /// A volume m/rho is zero, negative or not finite.
    #[error("particle {particle}: volume m/rho = {value} is not a positive finite number; give every particle a volume > 0")]
    BadVolume {
        /// Index of the particle.
        particle: usize,
        /// The value found.
        value: f64,
    },
    /// Two particles sit at the same place (closer than round-off relative to h).
    #[error("particles {particle} and {other} coincide (distance {distance:e}, h = {h:e}); remove one of them or merge their volumes")]
    CoincidentParticles {
        /// Index of the first particle.
        particle: usize,
        /// Index of the second particle (for a ghost: its source particle).
        other: usize,
        /// Their distance.
        distance: f64,
        /// The smoothing length of `particle`.
        h: f64,
    },
    /// Input arrays of different lengths.
    #[error("{what}: expected {expected} entries, found {found}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// Fewer neighbours than the Taylor order needs.
    #[error("particle {particle}: {neighbours} particles in its support, the order-{order} moment system needs at least {needed}; increase h (the h factor) or lower the order")]
    TooFewNeighbours {
        /// Index of the particle.
        particle: usize,
        /// Neighbours found (the particle itself included).
        neighbours: usize,
        /// The number needed: the size of the moment matrix.
        needed: usize,
        /// The Taylor order.
        order: usize,
    },
    /// The moment matrix B of Eq. 2.5 is singular or too ill-conditioned to trust.
    #[error("particle {particle}: moment matrix of order {order} is ill-conditioned (1-norm condition estimate {condition:.3e} > limit {limit:.1e}, {neighbours} neighbours); increase h, add particles around it, or use IllConditioned::FallBack")]
    IllConditioned {
        /// Index of the particle.
        particle: usize,
        /// The Taylor order at which it failed.
        order: usize,
        /// Neighbours in its support (itself included).
        neighbours: usize,
        /// The 1-norm condition estimate (infinite when exactly singular).
        condition: f64,
        /// The limit in force.
        limit: f64,
    },
    /// A derivative was asked of a higher degree than the Taylor order gives.
    #[error("the {requested} needs Taylor order {needed}, but the operators are built at order {order}; raise the order")]
    OrderTooLow {
        /// What was asked for.
        requested: String,
        /// The order it needs.
        needed: usize,
        /// The order in force.
        order: usize,
    },
    /// A mirror plane with real particles on both sides of it.
    #[error("mirror plane {plane} (x_{axis} = {position}) lies inside the cloud: particle {above} is on one side, particle {below} on the other; a mirror plane must bound the cloud (move it to the cloud's edge, or remove the particles beyond it)")]
    MirrorInsideCloud {
        /// The index of the plane.
        plane: usize,
        /// Its axis.
        axis: usize,
        /// Its position.
        position: f64,
        /// A particle above it.
        above: usize,
        /// A particle below it.
        below: usize,
    },
    /// A target point's stencil could not be built. The message names the target once: the
    /// inner error's own `particle N: ` prefix, the same index, is left out.
    #[error("{}", at_target_message(*target, source))]
    AtTarget {
        /// The index of the target point.
        target: usize,
        /// What failed there (its `particle` field is the target's index).
        source: Box<MsphError>,
    },
    /// An output whose stencil failed the quality test even with the largest support allowed.
    #[error("particle {particle}: the {output} stencil fails the quality test (truncation bound {quality:.2e} times its lattice value, limit {limit:.1e}) with h enlarged {growth:.2}x (the most the adaptive step allowed); add particles around it, raise the growth limit (OperatorBuilder::adaptive), or keep the best stencil and count it with OperatorBuilder::on_poor_quality(PoorQuality::Report) (the default at target points, where one outside the sources' convex hull extrapolates)")]
    PoorStencil {
        /// Index of the particle.
        particle: usize,
        /// The output.
        output: String,
        /// The quality measure reached (1 on a lattice).
        quality: f64,
        /// The limit in force.
        limit: f64,
        /// The smoothing-length growth reached.
        growth: f64,
    },
    /// Under [`crate::operators::Stability::Strict`]: no positive Laplacian stencil exists at
    /// an interior particle, even on its largest support.
    #[error("particle {particle}: its Laplacian row has negative neighbour weights (Gershgorin indicator {gershgorin:.3e}: the row's disc reaches into the right half-plane) and no positive stencil exists on its support of {neighbours} points or on the enlarged ones (its neighbours do not surround it); add particles around it, raise the adaptive step's growth limit, or build with Stability::Positive, which keeps and counts such rows")]
    NotPositive {
        /// Index of the particle.
        particle: usize,
        /// The row's Gershgorin indicator ([`crate::operators::ParticleReport::gershgorin`]).
        gershgorin: f64,
        /// Points in its support.
        neighbours: usize,
    },
    /// A fallback was allowed, but no lower order can estimate this output.
    #[error("particle {particle}: the {output} needs Taylor order {needed} or more, and the stencil fails there ({reason}); a lower order cannot estimate it: increase h or add particles around it")]
    FallBackImpossible {
        /// Index of the particle.
        particle: usize,
        /// The output.
        output: String,
        /// The lowest order that can estimate it.
        needed: usize,
        /// Why the stencil failed at the requested order.
        reason: Box<MsphError>,
    },
    /// No point to serve, or fewer points than the basis has terms.
    #[error("the cloud cannot be served: {why} (particle {particle}); {fix}")]
    Unservable {
        /// The particle concerned.
        particle: usize,
        /// What is wrong.
        why: String,
        /// What to do.
        fix: &'static str,
    },
    /// An axis index not below the dimension.
    #[error("axis {axis} does not exist in {dim} dimensions")]
    BadAxis {
        /// The axis given.
        axis: usize,
        /// The dimension.
        dim: usize,
    },
    /// A boundary flag that cannot be used: a zero or non-finite normal, or a boundary
    /// condition asked of a particle without a normal.
    #[error("particle {particle}: {why}; {fix}")]
    BadBoundary {
        /// The particle.
        particle: usize,
        /// What is wrong.
        why: String,
        /// What to do.
        fix: &'static str,
    },
    /// A Taylor order above what the kernel's smoothness supplies to the paper's moment system
    /// (Eq. 2.5 tests with the kernel's derivatives up to the order).
    #[error(
        "the {kernel} kernel supplies derivatives up to order {max_order} only, the moment system \
         of order {order} needs them up to {order}: use MomentSystem::LeastSquares (kernel \
         values only), a kernel smooth to that order (gaussian, exponential), or order at most \
         {max_order}"
    )]
    KernelOrder {
        /// The kernel's name.
        kernel: &'static str,
        /// The order asked for.
        order: usize,
        /// The kernel's highest order ([`crate::kernel::Kernel::max_order`]).
        max_order: usize,
    },
    /// A parameter outside its range.
    #[error("{name} = {value}: {why}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        why: &'static str,
    },
    /// A weight beyond the range of the scalar it is to be stored in.
    #[error("row {row} (the particle or target), column {column}: weight {value:e} lies beyond the range of {scalar}; keep the weights in f64, or rescale the coordinates (a k-th derivative's weights scale as h^-k)")]
    WeightOutOfRange {
        /// The row of the entry: the particle or target whose stencil it belongs to.
        row: usize,
        /// The column of the entry: the neighbour (over the extended cloud for raw weights).
        column: usize,
        /// The `f64` weight.
        value: f64,
        /// The scalar asked for, `"f32"`.
        scalar: &'static str,
    },
}

/// `target N: ` and the inner message without its `particle N: ` prefix when `N` is the
/// target's own index (the inner error's convention), so that the index is not repeated.
fn at_target_message(target: usize, source: &MsphError) -> String {
    let inner = source.to_string();
    let own = format!("particle {target}: ");
    format!(
        "target {target}: {}",
        inner.strip_prefix(&own).unwrap_or(&inner)
    )
}

/// Shorthand for results of the operator core.
pub type Result<T> = std::result::Result<T, MsphError>;

/// `Ok` if an input has the length required, else [`MsphError::LengthMismatch`] naming it.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(MsphError::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_target_is_named_once() {
        let e = MsphError::AtTarget {
            target: 150,
            source: Box::new(MsphError::BadSmoothingLength {
                particle: 150,
                value: -1.0,
            }),
        };
        assert_eq!(
            e.to_string(),
            "target 150: smoothing length h = -1 is not a positive finite number; give every particle h > 0"
        );
        // Another particle's index stays.
        let e = MsphError::AtTarget {
            target: 3,
            source: Box::new(MsphError::BadVolume {
                particle: 7,
                value: 0.0,
            }),
        };
        assert!(e.to_string().starts_with("target 3: particle 7: "), "{e}");
    }
}
