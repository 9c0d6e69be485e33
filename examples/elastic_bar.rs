//! 1D wave propagation in an elastic bar `[0, L]`: `rho v_t = sigma_x`, `sigma_t = E v_x`, fixed
//! at `x = L` (`v = 0`), a step velocity `V0` applied at `x = 0` from `t = 0`, at rest before.
//! MSPH first derivatives (order 2, Gaussian-polynomial kernel, `h = 1.5 Delta`) with mirror
//! planes at both ends, BDF in time with the exact (constant) Jacobian, no artificial viscosity.
//!
//! d'Alembert: a compressive stress front of amplitude `rho c V0` leaves `x = 0` at
//! `c = sqrt(E / rho)`, with `v = V0` behind it; it reflects at the fixed end at `t = L / c` and
//! the stress doubles to `2 rho c V0` (with `v = 0`) behind the reflected front.
//!
//! Measured (see `examples/common/bar.rs`): the front speed as the least-squares slope of the
//! front position against time for `0.2 <= ct/L <= 0.8`, the front being the rightmost
//! crossing of `sigma = -rho c V0 / 2` (mid-jump) or of `-0.05 rho c V0` (leading edge), linearly
//! interpolated between particles; the reflected front's speed from the crossing of
//! `-1.5 rho c V0` for `1.2 <= ct/L <= 1.5`; the plateau amplitudes (medians) and the
//! overshoots `max(-sigma) / amplitude - 1` of the Gibbs-like ringing.
//!
//! ```text
//! cargo run --release --example elastic_bar
//! cargo run --release --example elastic_bar -- --json --sizes 100,200,400,800
//! cargo run --release --example elastic_bar -- --vtk-dir out   # profiles at each output time
//! ```

mod common;

use clap::Parser;
use common::bar::{analyse, analysis_times, simulate, BarSetup};
use serde_json::json;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Elastic bar under a step velocity: MSPH + BDF against d'Alembert")]
struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Numbers of particles.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![100, 200, 400, 800])]
    sizes: Vec<usize>,
    /// Smoothing-length factor `h = c Delta`.
    #[arg(long, default_value_t = 1.5)]
    h_factor: f64,
    /// BDF relative tolerance.
    #[arg(long, default_value_t = 1e-6)]
    rtol: f64,
    /// Write the v and sigma profiles of the largest size as VTK files here.
    #[arg(long)]
    vtk_dir: Option<std::path::PathBuf>,
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    common::check_sizes("--sizes", &args.sizes, 10, 1)?;
    let t0 = Instant::now();
    let mut rows = Vec::new();
    if !args.json {
        println!(
            "bar L = 1, rho = 1, E = 1 (c = 1), V0 = 1; order 2, h = {} Delta, BDF rtol {:e}",
            args.h_factor, args.rtol
        );
        println!(
            "{:>6} | {:>9} {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9} | {:>9} {:>9} | {:>6} {:>7} {:>8}",
            "N",
            "c mid",
            "c 1/3",
            "c edge",
            "c refl",
            "amp",
            "v/V0",
            "overshoot",
            "amp refl",
            "overshoot",
            "steps",
            "rhs",
            "wall s"
        );
    }
    let largest = args.sizes.iter().copied().max().unwrap_or(0);
    for &n in &args.sizes {
        let setup = BarSetup {
            h_factor: args.h_factor,
            rtol: args.rtol,
            atol: args.rtol * 1e-3,
            ..BarSetup::new(n)
        };
        let t = Instant::now();
        let run = simulate(&setup, &analysis_times(&setup))?;
        let wall = t.elapsed().as_secs_f64();
        let a = analyse(&setup, &run);
        if !args.json {
            println!(
                "{:>6} | {:>9.5} {:>9.5} {:>9.5} {:>9.5} | {:>9.4} {:>9.4} {:>8.1}% | {:>9.4} {:>8.1}% | {:>6} {:>7} {:>8.2}",
                n, a.speed_mid, a.speed_third, a.speed_edge, a.speed_reflected, a.amplitude, a.velocity,
                100.0 * a.overshoot, a.amplitude_reflected, 100.0 * a.overshoot_reflected,
                run.stats.steps, run.stats.rhs_calls, wall
            );
        }
        if let (Some(dir), true) = (&args.vtk_dir, n == largest) {
            std::fs::create_dir_all(dir)?;
            let pos: Vec<[f64; 1]> = run.x.iter().map(|&x| [x]).collect();
            for (k, (t, v, s)) in run.snapshots.iter().enumerate() {
                msph::vtk::write_points_file(
                    dir.join(format!("elastic_bar_{n}_{k:03}.vtk")),
                    &format!("MSPH elastic bar, N = {n}, t = {t}"),
                    &pos,
                    &[("v", v), ("sigma", s)],
                )?;
            }
        }
        rows.push(json!({
            "particles": n, "spacing": setup.length / n as f64,
            "front_speed_mid_jump": a.speed_mid, "front_speed_leading_edge": a.speed_edge,
            "front_speed_one_third": a.speed_third,
            "reflected_front_speed": a.speed_reflected,
            "speed_error_mid_jump": a.speed_mid / setup.c() - 1.0,
            "amplitude_over_rho_c_v0": a.amplitude, "velocity_over_v0": a.velocity,
            "overshoot": a.overshoot, "reflected_amplitude_over_rho_c_v0": a.amplitude_reflected,
            "reflected_overshoot": a.overshoot_reflected,
            "steps": run.stats.steps, "rejected_steps": run.stats.rejected_steps,
            "rhs_calls": run.stats.rhs_calls, "jac_evals": run.stats.jac_evals,
            "factorizations": run.stats.factorizations, "wall_seconds": wall,
        }));
    }
    let wall = t0.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"problem": "elastic_bar", "length": 1.0, "rho": 1.0, "e": 1.0, "v0": 1.0,
            "c": 1.0, "order": 2, "kernel": "gaussian", "h_factor": args.h_factor, "rtol": args.rtol,
            "rows": rows, "wall_seconds": wall})
        );
    } else {
        println!("\nwall time {wall:.1} s");
    }
    Ok(())
}
