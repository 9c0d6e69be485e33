//! The tests of the shear band application: the model, its run driver, checkpoints and
//! measurements against the paper and the finite element reference.
//!
//! One test binary with a module a concern, so that the dependency graph is linked once.

mod checkpoint;
mod cli;
mod elastic_pair;
mod energy;
mod extremes;
mod figures;
mod homogeneous;
mod jacobian;
mod memory;
mod outdir;
mod paper;
mod preflight;
mod progress;
mod resolution;
mod scenes;
mod schemes;
mod spectrum;
mod staggered;
mod study;
