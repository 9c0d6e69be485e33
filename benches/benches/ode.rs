//! Benchmarks of the BDF integrator: the 1D Brusselator (N = 1000, 2000 unknowns) with the
//! banded and the sparse LU, and ROBER to 1e11 (dense, analytic Jacobian).
//!
//! `cargo bench --bench ode`

use criterion::{criterion_group, criterion_main, Criterion};
use msph::ode::test_problems::{Brusselator1D, StiffProblem};
use msph::ode::{Bdf, BdfOptions, LinearSolverKind, Tolerance};
use std::hint::black_box;

fn brusselator(c: &mut Criterion) {
    let mut g = c.benchmark_group("brusselator_n1000");
    g.sample_size(20);
    for (name, kind) in [
        ("banded", LinearSolverKind::Banded),
        ("sparse", LinearSolverKind::SparseLu),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let sys = Brusselator1D::new(1000);
                let y0 = sys.initial_state();
                let opts = BdfOptions::default()
                    .rtol(1e-7)
                    .atol(Tolerance::Scalar(1e-7))
                    .linear_solver(kind);
                let mut bdf = Bdf::new(sys, 0.0, &y0, opts).unwrap();
                black_box(bdf.advance_to(10.0).unwrap())
            })
        });
    }
    g.finish();
}

fn rober(c: &mut Criterion) {
    c.bench_function("rober_1e11_rtol1e-8", |b| {
        b.iter(|| {
            let p = StiffProblem::Rober;
            let opts = BdfOptions::default()
                .rtol(1e-8)
                .atol(Tolerance::Scalar(p.atol(1e-8)));
            let mut bdf = Bdf::new(p.system(), 0.0, &p.y0(), opts).unwrap();
            black_box(bdf.advance_to(p.t_end()).unwrap())
        })
    });
}

criterion_group!(benches, brusselator, rober);
criterion_main!(benches);
