//! The tests of the operator pipeline: kernels, neighbours, moments, operators, and the
//! problems and convergence studies built on them.
//!
//! One test binary with a module a concern, so that the dependency graph is linked once.

#[path = "../common/mod.rs"]
mod common;
#[path = "../../examples/common/mod.rs"]
mod examples_common;

mod audit;
mod audit_sparse;
mod convergence;
mod convergence_2d3d;
mod derived;
mod errors;
mod fuzz_operators;
mod invariance;
mod kernels;
mod neighbours;
mod orders;
mod pde;
mod problems;
mod reproduction;
mod scatter;
mod stencils;
mod stress_operators;
mod targets;
