//! Transient heat conduction in the unit square plate, `theta_t = kappa Lap theta`, `theta = 0`
//! on the edges, discretised with the order-2 MSPH Laplacian on uniform, jittered and graded
//! clouds and integrated by the adaptive BDF method (`msph::ode`) with the exact Jacobian.
//!
//! Two initial conditions:
//! - `sine`: `theta(x, y, 0) = sin(pi x) sin(pi y)`, exact `exp(-2 pi^2 kappa t) sin(pi x) sin(pi y)`;
//! - `uniform`: `theta(x, y, 0) = 1` inside (0 on the edges), exact by the Fourier series
//!   `sum_{m, n odd} 16 / (pi^2 m n) sin(m pi x) sin(n pi y) exp(-(m^2 + n^2) pi^2 kappa t)`,
//!   summed until the terms fall below 1e-17 (at `kappa t = 0.05`, `m, n <= 9` suffice).
//!
//! The boundary particles are held at zero and eliminated: the unknowns are the interior
//! particles, `y' = kappa L_II y`, whose Jacobian `kappa L_II` (constant) is handed to the
//! integrator on the operator's own sparsity pattern.
//!
//! ```text
//! cargo run --release --example heat_plate
//! cargo run --release --example heat_plate -- --json
//! cargo run --release --example heat_plate -- --sizes 11,21,41,81,161 --initial uniform
//! cargo run --release --example heat_plate -- --vtk-dir out   # ParaView files
//! ```

mod common;

use clap::Parser;
use common::dirichlet::restrict;
use common::heat::{exact, Heat};
use common::Norms;
use msph::ode::{Advance, Bdf, BdfOptions, Tolerance};
use msph::prelude::{Derivative, GaussianPolynomial, OperatorBuilder};
use msph::validation::{fitted_order, unit_box, CloudKind};
use serde_json::{json, Value as Json};
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Transient heat conduction in a square plate: MSPH + BDF")]
struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Particles per axis.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![11, 21, 41, 81])]
    sizes: Vec<usize>,
    /// Cloud kinds: uniform, jittered, graded.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec!["uniform".to_string(), "jittered".to_string(), "graded".to_string()])]
    kinds: Vec<String>,
    /// Initial conditions: sine, uniform.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec!["sine".to_string(), "uniform".to_string()])]
    initial: Vec<String>,
    /// Diffusivity.
    #[arg(long, default_value_t = 1.0)]
    kappa: f64,
    /// Final time.
    #[arg(long, default_value_t = 0.05)]
    t_final: f64,
    /// BDF relative tolerance.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// BDF absolute tolerance.
    #[arg(long, default_value_t = 1e-11)]
    atol: f64,
    /// Write `heat_plate_<initial>_<cloud>_<n>.vtk` (theta, exact, error at the final time) here.
    #[arg(long)]
    vtk_dir: Option<std::path::PathBuf>,
}

/// One run: errors at `t_final` and the integrator's work.
fn run(
    kind: CloudKind,
    n: usize,
    initial: &str,
    args: &Args,
) -> Result<Json, Box<dyn std::error::Error>> {
    let t_all = Instant::now();
    let bc = unit_box::<2>(n, kind)?;
    let cloud = bc.cloud(common::h_factor(2))?;
    let t = Instant::now();
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()?;
    let lap = ops.matrix(Derivative::Laplacian)?;
    let build_s = t.elapsed().as_secs_f64();
    let zero = vec![0.0; bc.len()];
    let sys = restrict(&lap, &bc.on_boundary, &zero, args.kappa);
    let y0: Vec<f64> = sys
        .unknowns
        .iter()
        .map(|&i| match initial {
            "sine" => exact("sine", &bc.positions[i], 0.0),
            _ => 1.0,
        })
        .collect();
    let opts = BdfOptions {
        rtol: args.rtol,
        atol: Tolerance::Scalar(args.atol),
        t_stop: Some(args.t_final),
        ..Default::default()
    };
    let t = Instant::now();
    let mut bdf = Bdf::new(Heat::new(sys.matrix), 0.0, &y0, opts)?;
    let y = match bdf.advance_to(args.t_final)? {
        Advance::Reached { y, .. } => y,
        Advance::Event { .. } => return Err("unexpected event".into()),
    };
    let integrate_s = t.elapsed().as_secs_f64();
    let mut theta = vec![0.0; bc.len()];
    for (k, &i) in sys.unknowns.iter().enumerate() {
        theta[i] = y[k];
    }
    let kt = args.kappa * args.t_final;
    let ex: Vec<f64> = bc.positions.iter().map(|x| exact(initial, x, kt)).collect();
    let err: Vec<f64> = theta.iter().zip(&ex).map(|(a, b)| a - b).collect();
    let norms = Norms::of(&err, &bc.volumes, &vec![true; err.len()]);
    if let Some(dir) = &args.vtk_dir {
        std::fs::create_dir_all(dir)?;
        msph::vtk::write_points_file(
            dir.join(format!("heat_plate_{initial}_{}_{n}.vtk", kind.name())),
            &format!(
                "MSPH heat plate, {initial} initial temperature, {} cloud, t = {}",
                kind.name(),
                args.t_final
            ),
            &bc.positions,
            &[("theta", &theta), ("exact", &ex), ("error", &err)],
        )?;
    }
    let peak = ex.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let s = bdf.stats();
    Ok(json!({
        "cloud": kind.name(), "initial": initial, "per_axis": n, "particles": bc.len(),
        "unknowns": sys.unknowns.len(), "spacing": bc.spacing,
        "error": norms.json(), "relative_max_error": norms.max / peak,
        "exact_max": peak,
        "steps": s.steps, "rejected_steps": s.rejected_steps, "rhs_calls": s.rhs_calls,
        "jac_evals": s.jac_evals, "factorizations": s.factorizations,
        "linear_solver": format!("{:?}", bdf.linear_solver()),
        "operator_build_seconds": build_s, "integrate_seconds": integrate_s,
        "wall_seconds": t_all.elapsed().as_secs_f64(),
    }))
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    common::check_sizes("--sizes", &args.sizes, 5, 1)?;
    let t0 = Instant::now();
    let mut out = Vec::new();
    for initial in &args.initial {
        if initial != "sine" && initial != "uniform" {
            return Err(format!("unknown initial condition {initial}: sine or uniform").into());
        }
        for kname in &args.kinds {
            let kind = common::kind_by_name(kname)?;
            if !args.json {
                println!(
                    "\n{initial} initial temperature, {} cloud, kappa = {}, t = {}, BDF rtol {:e} atol {:e}",
                    kind.name(), args.kappa, args.t_final, args.rtol, args.atol
                );
                println!(
                    "{:>5} {:>9} {:>10} {:>10} {:>9} {:>6} {:>6} {:>5} {:>5} {:>8}",
                    "n",
                    "particles",
                    "max err",
                    "L2 err",
                    "rel max",
                    "steps",
                    "rhs",
                    "jac",
                    "LU",
                    "wall s"
                );
            }
            let mut rows = Vec::new();
            for &n in &args.sizes {
                let r = run(kind, n, initial, &args)?;
                if !args.json {
                    println!(
                        "{:>5} {:>9} {:>10.3e} {:>10.3e} {:>9.2e} {:>6} {:>6} {:>5} {:>5} {:>8.2}",
                        n,
                        r["particles"].as_u64().unwrap_or(0),
                        r["error"]["max"].as_f64().unwrap_or(f64::NAN),
                        r["error"]["l2"].as_f64().unwrap_or(f64::NAN),
                        r["relative_max_error"].as_f64().unwrap_or(f64::NAN),
                        r["steps"].as_u64().unwrap_or(0),
                        r["rhs_calls"].as_u64().unwrap_or(0),
                        r["jac_evals"].as_u64().unwrap_or(0),
                        r["factorizations"].as_u64().unwrap_or(0),
                        r["wall_seconds"].as_f64().unwrap_or(f64::NAN)
                    );
                }
                rows.push(r);
            }
            let h: Vec<f64> = rows
                .iter()
                .map(|r| r["spacing"].as_f64().unwrap_or(f64::NAN))
                .collect();
            let col = |k: &str| -> Vec<f64> {
                rows.iter()
                    .map(|r| r["error"][k].as_f64().unwrap_or(f64::NAN))
                    .collect()
            };
            let (omax, ol2) = (fitted_order(&h, &col("max")), fitted_order(&h, &col("l2")));
            if !args.json {
                println!("  measured order: max {omax:.2}, L2 {ol2:.2} (predicted 2)");
            }
            out.push(
                json!({"initial": initial, "cloud": kind.name(), "rows": rows,
                            "order_max": omax, "order_l2": ol2, "predicted_order": 2.0}),
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"problem": "heat_plate", "kappa": args.kappa, "t_final": args.t_final,
            "rtol": args.rtol, "atol": args.atol, "kernel": "gaussian", "order": 2,
            "h_factor": common::h_factor(2), "results": out, "wall_seconds": wall,
            "threads": rayon::current_num_threads()})
        );
    } else {
        println!(
            "\nwall time {wall:.1} s on {} threads",
            rayon::current_num_threads()
        );
    }
    Ok(())
}
