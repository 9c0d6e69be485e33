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
mod refine;
mod resolution;
mod scenes;
mod schemes;
mod spectrum;
mod staggered;
mod study;

/// A small graded layout like Eq. 3.25 (fine, graded by 1.05, coarse), closed at y = 1, for
/// short runs.
fn small_layout() -> Vec<f64> {
    shear_band::layout::GradedLayout {
        particles: 40,
        fine: 0.004,
        fine_until: 10,
        ratio: 1.05,
        coarse_from: 20,
        coarse: 0.05,
    }
    .positions()
    .unwrap()
}

/// A deterministic draw uniform in `[-0.5, 0.5)` from the generator state `state` (a 64-bit
/// LCG), so that the tests need no random-number crate.
fn centred_uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}
