//! Criterion benchmarks of `msph`, in their own workspace crate (the repository's `benches/`) so
//! that the benchmark harness stays out of the test build: `cargo bench -p msph-bench`, or one of
//! `--bench operators` (operator builds), `--bench ode` (BDF on stiff problems), `--bench radau`
//! (Radau IIA) and `--bench shear_band` (the shear band run to 61.5 us).
//!
//! The library holds the pieces of the work-precision race against diffsol
//! (`cargo run --release -p msph-bench --example ode_race`): the race's problems, an msph
//! system seen as diffsol equations, and one timed integration by either crate.

pub mod diffsol_eqn;
pub mod race;
pub mod race_problems;
