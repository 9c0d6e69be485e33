//! The shear band at its extremes, with step budgets larger than a test can afford: runs past
//! localisation at rtol 1e-3 to 1e-10, strong thermal softening (affine `a` up to and beyond
//! `1 / theta_max(0)`, where the flow stress vanishes at the start), exponential softening, and
//! the homogeneous state, printing one table row per case: how far it got, why it stopped
//! (the typed error naming time, step, components and the model's last refusal), the onset
//! time and the energy balance of `shear_band::energy`.
//!
//! ```text
//! cargo run --release --example shear_band_extremes -- --particles 198 --max-steps 2000000 --t-end 62.5
//! ```

use clap::Parser;
use shear_band::run::{run, RunConfig};
use shear_band::{InitialConditions, Softening};

#[derive(Parser, Debug)]
#[command(about = "The shear band run at its extremes, one table row a case")]
struct Cli {
    /// Particles: 198, 267, 354 or 442.
    #[arg(long, default_value_t = 198)]
    particles: usize,
    /// The integrator's step budget per case.
    #[arg(long, default_value_t = 200_000)]
    max_steps: usize,
    /// Final time, microseconds.
    #[arg(long, default_value_t = 62.5)]
    t_end: f64,
}

fn main() {
    let cli = Cli::parse();
    let base = || {
        let mut c = RunConfig::paper(cli.particles).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        });
        c.t_end_us = cli.t_end;
        c.max_steps = cli.max_steps;
        c.snapshot_times_us = vec![];
        c
    };
    let mut cases: Vec<(String, RunConfig)> = Vec::new();
    for rtol in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let mut c = base();
        c.rtol = rtol;
        c.atol = rtol;
        cases.push((format!("rtol {rtol:e}"), c));
    }
    for a in [1.0, 2.0, 4.0, 4.99, 5.0] {
        let mut c = base();
        c.material.softening = Softening::by_name("affine", a).expect("a known law");
        cases.push((format!("affine a = {a}"), c));
    }
    let mut c = base();
    c.material.softening = Softening::by_name("exponential", 4.0).expect("a known law");
    cases.push(("exponential a = 4".into(), c));
    let mut c = base();
    c.initial = InitialConditions::homogeneous();
    cases.push(("homogeneous".into(), c));

    println!(
        "{:<20} {:>10} {:>9} {:>10} {:>11} {:>11} {:>8}  outcome",
        "case", "reached us", "steps", "t_ASB us", "residual", "relative", "wall s"
    );
    for (name, c) in cases {
        match run(&c, &mut |_| {}) {
            Ok(s) => println!(
                "{name:<20} {:>10.4} {:>9} {:>10} {:>11.3e} {:>11.3e} {:>8.2}  {}",
                s.t_reached_us,
                s.work.steps,
                s.t_asb_us.map_or("-".into(), |t| format!("{t:.3}")),
                s.energy.residual(),
                s.conservation_residual,
                s.wall_s,
                s.failure.unwrap_or_else(|| "completed".into())
            ),
            Err(e) => println!(
                "{name:<20} {:>10} {:>9} {:>10} {:>11} {:>11} {:>8}  error: {e}",
                "-", "-", "-", "-", "-", "-"
            ),
        }
    }
}
