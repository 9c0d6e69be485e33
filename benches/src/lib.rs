//! Criterion benchmarks of `msph`, in their own workspace crate (the repository's `benches/`) so
//! that the benchmark harness stays out of the test build: `cargo bench -p msph-bench`, or one of
//! `--bench operators` (operator builds), `--bench ode` (BDF on stiff problems), `--bench radau`
//! (Radau IIA) and `--bench shear_band` (the shear band run to 61.5 us).
