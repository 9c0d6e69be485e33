//! The model holds only what a scene needs: each scene's reduced model timed against the
//! full model of the same scene (`numerics.all_terms = true`: every field and term, with
//! `kappa = 0` or `n = 0` multiplying its term by zero), in one sitting, alternating the two.
//!
//! ```text
//! cargo run --release -p shear-band --example shear_band_physics
//! cargo run --release -p shear-band --example shear_band_physics -- --scenes adiabatic no-hardening --repeat 5
//! ```
//!
//! Per scene and variant: the unknowns per particle, the Jacobian's entries, the operators
//! built, the median wall time of one right-hand side and of one Jacobian evaluation at the
//! initial state (over many calls), and the median wall time of the whole run (`--repeat`
//! runs; the run's t_ASB and steps, which the two variants need not share to the last digit:
//! the integrator's error norm covers the unknowns it carries).

use clap::Parser;
use msph::ode::OdeSystem;
use shear_band::run::{run, RunConfig};
use shear_band::scene::Scene;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "Reduced models against the full model, per scene")]
struct Args {
    /// Scene files in crates/shear-band/scenes (without .toml).
    #[arg(long, num_args = 1.., default_values_t = ["adiabatic".to_string(), "no-hardening".to_string()])]
    scenes: Vec<String>,
    /// Whole runs per variant (medians are reported).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Right-hand side and Jacobian calls per timing.
    #[arg(long, default_value_t = 2000)]
    calls: usize,
}

fn config(name: &str, all_terms: bool) -> Result<RunConfig, Box<dyn std::error::Error>> {
    let path = format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)?;
    let mut scene = Scene::from_toml(&text, &path)?;
    scene.numerics.all_terms = Some(all_terms);
    scene.output.out = None;
    let (resolved, problem) = scene.resolve()?;
    let mut c = resolved.run_config(&problem)?;
    c.out_dir = None;
    Ok(c)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// Median seconds per call of `f` over `calls` calls, in 5 batches after one batch not
/// counted (warm-up).
fn per_call(calls: usize, mut f: impl FnMut()) -> f64 {
    let batch = (calls / 5).max(1);
    median(
        (0..6)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..batch {
                    f();
                }
                t.elapsed().as_secs_f64() / batch as f64
            })
            .skip(1)
            .collect(),
    )
}

struct Row {
    unknowns: usize,
    nnz: usize,
    operators: String,
    rhs_us: f64,
    jac_us: f64,
    runs: Vec<f64>,
    steps: usize,
    t_asb_us: Option<f64>,
}

fn kernels(c: &RunConfig, calls: usize) -> Result<Row, Box<dyn std::error::Error>> {
    let mut model = c.model()?;
    let u = model.initial_state(&c.initial);
    let mut f = vec![0.0; u.len()];
    let mut values = vec![0.0; model.pattern().nnz()];
    let rhs_us = 1e6 * per_call(calls, || model.rhs(0.0, &u, &mut f).unwrap());
    let jac_us = 1e6
        * per_call(calls / 4, || {
            model.jacobian(0.0, &u, &mut values).unwrap();
        });
    Ok(Row {
        unknowns: model.fields().per_particle(),
        nnz: model.pattern().nnz(),
        operators: model.operators().names().join(", "),
        rhs_us,
        jac_us,
        runs: Vec::new(),
        steps: 0,
        t_asb_us: None,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    println!("| scene | model | unknowns / particle | Jacobian entries | rhs (us) | Jacobian (us) | run (s) | steps | t_ASB (us) | operators |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for name in &args.scenes {
        let configs = [config(name, false)?, config(name, true)?];
        let mut rows = Vec::new();
        for c in &configs {
            rows.push(kernels(c, args.calls)?);
        }
        // Whole runs, the two variants in turn, so that a drift of the machine hits both.
        for _ in 0..args.repeat.max(1) {
            for (c, row) in configs.iter().zip(rows.iter_mut()) {
                let s = run(c, &mut |_| {})?;
                row.runs.push(s.wall_s);
                row.steps = s.work.steps;
                row.t_asb_us = s.t_asb_us;
            }
        }
        for (label, row) in ["reduced", "full (all_terms)"].iter().zip(rows) {
            println!(
                "| {name} | {label} | {} | {} | {:.1} | {:.1} | {:.3} | {} | {} | {} |",
                row.unknowns,
                row.nnz,
                row.rhs_us,
                row.jac_us,
                median(row.runs),
                row.steps,
                row.t_asb_us.map_or("-".into(), |t| format!("{t:.4}")),
                row.operators
            );
        }
    }
    Ok(())
}
