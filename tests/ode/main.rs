//! The tests of `msph::ode`: orders, stiff problems, events, Jacobians, snapshots, errors.
//!
//! One test binary with a module a concern, so that the dependency graph is linked once.

mod bouncing;
mod brusselator;
mod concurrent;
mod condense;
mod dense_output;
mod errors;
mod events;
mod jacobian;
mod order;
mod poor_jacobian;
mod radau;
mod snapshot;
#[cfg(feature = "serde")]
mod snapshot_text;
mod stability;
mod stiff;
mod surface;
