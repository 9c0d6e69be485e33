//! The tests of `msph::ode`: orders, stiff problems, events, Jacobians, snapshots, errors.
//!
//! One test binary with a module a concern, so that the dependency graph is linked once.

mod brusselator;
mod concurrent;
mod condense;
mod errors;
mod events;
mod jacobian;
mod order;
mod radau;
mod snapshot;
mod stability;
mod stiff;
