//! The step cost target of the shear band demo: the 442-particle run (the default scheme,
//! staggered with the hyperviscosity on its velocity points, `rtol = atol = 1e-7`) integrated to 61.5 us by Radau IIA with the run driver's
//! options (`shear_band::run::radau_options`: factor reuse, Jacobian policy, condensation of
//! psi and gamma_p), events located as the demo does. The target is at most 3000 steps and
//! 0.25 s wall on the project's 2-core machine; the bench prints the steps and the split of one
//! run (right-hand side, Jacobian, factorisations, solves) before timing.
//!
//! `cargo bench -p msph-bench --bench shear_band` (`-- sequential` for the run with the two
//! Newton systems always handled one after the other).
//!
//! The model (operators, pattern) is built once, outside the timed loop; each sample
//! integrates from the initial state.

use criterion::{criterion_group, criterion_main, Criterion};
use msph::ode::{Advance, Radau, RadauOptions};
use shear_band::model::ShearBand;
use shear_band::run::{radau_options, RunConfig, TimeIntegrator};
use shear_band::units;
use std::hint::black_box;
use std::time::Instant;

/// Integrates `model` from `y0` to the run's end with `opts`; returns the integrator.
fn run(model: &ShearBand, y0: &[f64], opts: RadauOptions, t_end: f64) -> Radau<ShearBand> {
    let mut radau = Radau::new(model.clone(), 0.0, y0, opts).expect("the run's options");
    loop {
        match radau.advance_to(t_end).expect("the run reaches 61.5 us") {
            Advance::Reached { .. } => break radau,
            Advance::Event { .. } => {}
        }
    }
}

fn shear_band(c: &mut Criterion) {
    let mut config = RunConfig::paper(442).expect("the paper's layout");
    config.integrator = TimeIntegrator::Radau;
    let model = config.model().expect("the paper's model");
    let y0 = model.initial_state(&config.initial);
    let t_end = units::t_from_us(config.t_end_us);
    let options = |sequential: bool| {
        let mut o = radau_options(&config);
        o.common.t_stop = Some(t_end);
        if sequential {
            o.concurrent_min_unknowns = usize::MAX;
        }
        o
    };
    let start = Instant::now();
    let radau = run(&model, &y0, options(false), t_end);
    let (wall, s, lin) = (start.elapsed(), radau.stats(), radau.solve_timings());
    println!(
        "442 particles to 61.5 us: {} steps, {} rhs, {} Jacobians, {} LU pairs, {} solves; one run \
         {:.3} s wall, of it factorisations {:.3} s and solves {:.3} s (wall, condensation included)",
        s.steps,
        s.rhs_calls,
        s.jac_evals,
        s.factorizations,
        lin.solves,
        wall.as_secs_f64(),
        lin.factor.as_secs_f64(),
        lin.solve.as_secs_f64()
    );
    let mut g = c.benchmark_group("shear_band_442_to_61.5us");
    g.sample_size(10);
    for (name, sequential) in [("radau", false), ("radau_sequential", true)] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(run(&model, &y0, options(sequential), t_end).stats().steps))
        });
    }
    g.finish();
}

criterion_group!(benches, shear_band);
criterion_main!(benches);
