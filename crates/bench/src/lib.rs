//! Criterion benchmarks of `msph`, in their own workspace crate so that the benchmark harness
//! stays out of the library's test build: `cargo bench -p msph-bench` (`--bench operators`,
//! `--bench ode`).
