//! Radau IIA with its two Newton systems (the real `γ̂/h I - J` and the complex
//! `(α̂ + i β̂)/h I - J`) factorised and solved one after the other or concurrently
//! (`RadauOptions::concurrent_min_unknowns`), on two banded problems of different cost per
//! unknown: the 1D Brusselator (bandwidths 2) with `N = 250, 1000, 4000` (500 to 8000 unknowns)
//! and the shear band at 198 and 442 particles (condensed: 594 and 1326 unknowns, bandwidths
//! 18). Where `concurrent` is not faster than `sequential`, handing the second system to
//! another thread does not pay; the library's default threshold comes from this table.
//!
//! `cargo bench -p msph-bench --bench radau`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use msph::ode::test_problems::Brusselator1D;
use msph::ode::{Advance, OdeSystem, Radau, RadauOptions, Tolerance};
use shear_band::run::{radau_options, RunConfig, TimeIntegrator};
use shear_band::units;
use std::hint::black_box;

/// Integrates `sys` from `y0` to `t_end`; returns the steps.
fn run<S: OdeSystem>(
    sys: S,
    y0: &[f64],
    mut opts: RadauOptions,
    t_end: f64,
    concurrent: bool,
) -> usize {
    opts.common.t_stop = Some(t_end);
    opts.concurrent_min_unknowns = if concurrent { 0 } else { usize::MAX };
    let mut radau = Radau::new(sys, 0.0, y0, opts).expect("options");
    loop {
        if let Advance::Reached { .. } = radau.advance_to(t_end).expect("the run") {
            break radau.stats().steps;
        }
    }
}

fn brusselator(c: &mut Criterion) {
    let mut g = c.benchmark_group("radau_brusselator_to_1");
    g.sample_size(10);
    for n in [250, 1000, 4000] {
        let sys = Brusselator1D::new(n);
        let y0 = sys.initial_state();
        let opts = RadauOptions::with_tolerances(1e-6, Tolerance::Scalar(1e-6));
        for (name, concurrent) in [("sequential", false), ("concurrent", true)] {
            g.bench_with_input(BenchmarkId::new(name, 2 * n), &n, |b, _| {
                b.iter(|| black_box(run(sys, &y0, opts.clone(), 1.0, concurrent)))
            });
        }
    }
    g.finish();
}

fn shear_band(c: &mut Criterion) {
    let mut g = c.benchmark_group("radau_shear_band_to_61.5us");
    g.sample_size(10);
    for particles in [198, 442] {
        let mut config = RunConfig::paper(particles).expect("the paper's layout");
        config.integrator = TimeIntegrator::Radau;
        let model = config.model().expect("the paper's model");
        let y0 = model.initial_state(&config.initial);
        let t_end = units::t_from_us(config.t_end_us);
        let opts = radau_options(&config);
        for (name, concurrent) in [("sequential", false), ("concurrent", true)] {
            g.bench_with_input(BenchmarkId::new(name, particles), &particles, |b, _| {
                b.iter(|| black_box(run(model.clone(), &y0, opts.clone(), t_end, concurrent)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, brusselator, shear_band);
criterion_main!(benches);
