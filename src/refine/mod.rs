//! Refinement of a particle cloud where a solution asks for it, and the remap of fields from
//! the old particles to the new ones.
//!
//! A meshless method needs no mesh to refine: particles are added. Two stages:
//!
//! 1. **Insertion**, from a per-particle request (a target spacing `t_i`):
//!    - on a line, [`refine_line`]: the stretches of the line where the request (graded by
//!      [`LineOptions::grading`]) is finer than the layout are laid out anew, by
//!      equidistribution of the graded spacing function, between old particles that are kept;
//!      the ratio of neighbouring spacings stays below the grading (plus a rounding of
//!      `1 / (2 M)` for a stretch of `M` intervals) inside a stretch, and at its ends below
//!      the old layout's ratio times the same rounding (module [`line`](self::refine_line));
//!    - in any dimension, [`refine_cloud`]: passes that insert the midpoints of the links from
//!      each particle whose request is finer than its spacing to its `3^D - 1` nearest
//!      neighbours (edge midpoints and cell centres on a lattice), a candidate kept only at a
//!      distance of at least [`InsertOptions::min_distance`] times half the particle's spacing
//!      from every particle and every candidate kept before it. A pass at most halves the
//!      spacing, so neighbouring spacings differ by at most a factor of about 2 per pass; a
//!      request graded by [`grade_request`] keeps successive passes apart.
//!
//!    The new cloud gets volumes and smoothing lengths by the cloud's own rules (a closure the
//!    caller gives, e.g. [`Cloud::from_positions`]).
//! 2. **Remap** ([`remap_operator`]): the MSPH value estimate (Eq. 2.9's `F_1` at Taylor order
//!    `order`) at the new particles from the old ones, built by [`OperatorBuilder::targets`],
//!    with the fields' parities at mirror planes. At order `p` it reproduces every polynomial
//!    of degree at most `p` (the moment conditions of the value row); a new particle that
//!    coincides with an old one takes its value exactly (an identity row), so a refinement
//!    changes nothing where it keeps the particles.
//!
//! [`OperatorBuilder::targets`]: crate::operators::OperatorBuilder::targets

mod cloud;
mod line;
mod remap;
#[cfg(test)]
mod tests;

pub use cloud::{grade_request, refine_cloud, InsertOptions, Refined};
pub use line::{refine_line, LineOptions, LineRefinement};
pub use remap::{remap_operator, RemapOptions};
