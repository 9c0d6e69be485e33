//! Transient heat conduction in the unit square plate, `theta_t = kappa Lap theta`, `theta = 0`
//! on the edges, discretised with the order-2 MSPH Laplacian on lattice clouds (uniform,
//! jittered, graded) and scattered ones with points on the edges (random, Halton, clustered:
//! `msph::boundary::BoundaryCloud`), and integrated by the adaptive BDF or Radau IIA method
//! (`msph::ode`) with the exact Jacobian.
//!
//! Two initial conditions:
//! - `sine`: `theta(x, y, 0) = sin(pi x) sin(pi y)`, exact `exp(-2 pi^2 kappa t) sin(pi x) sin(pi y)`;
//! - `uniform`: `theta(x, y, 0) = 1` inside (0 on the edges), exact by the Fourier series
//!   `sum_{m, n odd} 16 / (pi^2 m n) sin(m pi x) sin(n pi y) exp(-(m^2 + n^2) pi^2 kappa t)`,
//!   summed until the terms fall below 1e-17 (at `kappa t = 0.05`, `m, n <= 9` suffice).
//!
//! The boundary particles are held at zero and eliminated (`msph::boundary::Dirichlet`): the
//! unknowns are the interior particles, `y' = kappa L_II y`, whose Jacobian `kappa L_II`
//! (constant) is handed to the integrator on the operator's own sparsity pattern. Each row
//! reports the audit of `L_II` (`msph::audit`: its spectral abscissa, which must be negative
//! for the semi-discretisation to decay, and its spectral radius).
//!
//! ```text
//! cargo run --release --example heat_plate
//! cargo run --release --example heat_plate -- --json
//! cargo run --release --example heat_plate -- --sizes 11,21,41,81,161 --initial uniform
//! cargo run --release --example heat_plate -- --clouds random,halton --particles 1000,4000,16000
//! cargo run --release --example heat_plate -- --integrator radau --kernel quartic
//! cargo run --release --example heat_plate -- --vtk-dir out   # ParaView files
//! ```

mod common;

use clap::Parser;
use common::clouds::{audit_json, clouds_by_names, CloudSpec};
use common::heat::{exact, Heat};
use common::Norms;
use msph::boundary::Dirichlet;
use msph::ode::{Advance, Bdf, BdfOptions, Integrator, Radau, RadauOptions, Tolerance};
use msph::prelude::{kernel_by_name, Derivative, OperatorBuilder};
use msph::validation::fitted_order;
use serde_json::{json, Value as Json};
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Transient heat conduction in a square plate: MSPH + BDF / Radau")]
struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Particles per axis of the lattice clouds (uniform, jittered, graded).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![11, 21, 41, 81])]
    sizes: Vec<usize>,
    /// Interior points of the scattered clouds (random, halton, clustered), plus the edge
    /// points at spacing 1 / (ceil(sqrt(n)) + 1).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![400, 1600, 6400])]
    particles: Vec<usize>,
    /// Clouds: uniform, jittered, graded, random, halton, clustered.
    #[arg(long, alias = "kinds", value_delimiter = ',', num_args = 1.., default_values_t = vec!["uniform".to_string(), "jittered".to_string(), "graded".to_string()])]
    clouds: Vec<String>,
    /// Initial conditions: sine, uniform.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec!["sine".to_string(), "uniform".to_string()])]
    initial: Vec<String>,
    /// Kernel: gaussian, quartic, cubic or exponential.
    #[arg(long, default_value = "gaussian")]
    kernel: String,
    /// Integrator: bdf or radau.
    #[arg(long, default_value = "bdf")]
    integrator: String,
    /// Diffusivity.
    #[arg(long, default_value_t = 1.0)]
    kappa: f64,
    /// Final time.
    #[arg(long, default_value_t = 0.05)]
    t_final: f64,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// Absolute tolerance of the integrator.
    #[arg(long, default_value_t = 1e-11)]
    atol: f64,
    /// Audit (spectral abscissa and radius of L_II) up to this many unknowns; above, the
    /// numbers are null (dense up to 1500, Arnoldi above).
    #[arg(long, default_value_t = 20_000)]
    audit_max: usize,
    /// Write `heat_plate_<initial>_<cloud>_<n>.vtk` (theta, exact, error at the final time) here.
    #[arg(long)]
    vtk_dir: Option<std::path::PathBuf>,
}

/// One run: the audit of L_II, errors at `t_final` and the integrator's work.
fn run(
    cloud: CloudSpec,
    n: usize,
    initial: &str,
    args: &Args,
) -> Result<Json, Box<dyn std::error::Error>> {
    let t_all = Instant::now();
    let bc = cloud.build::<2>(n, common::h_factor(2))?;
    let kernel = kernel_by_name(&args.kernel).ok_or("unknown kernel")?;
    let t = Instant::now();
    let ops = OperatorBuilder::new(&bc.cloud, &kernel)
        .request(Derivative::Laplacian)
        .build()?;
    let lap = ops.matrix(Derivative::Laplacian)?;
    let build_s = t.elapsed().as_secs_f64();
    let sys = Dirichlet::on_boundary(&lap, &bc.flags)?;
    let audit = audit_json(sys.matrix(), args.audit_max);
    let sys = sys.scaled(args.kappa);
    let theta0: Vec<f64> = bc
        .positions()
        .iter()
        .map(|x| match initial {
            "sine" => exact("sine", x, 0.0),
            _ => 1.0,
        })
        .collect();
    let y0 = sys.gather(&theta0)?;
    let t = Instant::now();
    let heat = Heat::new(sys.matrix().clone());
    let mut integ: Box<dyn Integrator<System = Heat>> = match args.integrator.as_str() {
        "bdf" => Box::new(Bdf::new(
            heat,
            0.0,
            &y0,
            BdfOptions::default()
                .rtol(args.rtol)
                .atol(Tolerance::Scalar(args.atol))
                .t_stop(args.t_final),
        )?),
        "radau" => {
            let mut o = RadauOptions::with_tolerances(args.rtol, Tolerance::Scalar(args.atol));
            o.common.t_stop = Some(args.t_final);
            Box::new(Radau::new(heat, 0.0, &y0, o)?)
        }
        other => return Err(format!("unknown integrator {other}: bdf or radau").into()),
    };
    let outcome = loop {
        match integ.advance_to(args.t_final) {
            Ok(Advance::Reached { y, .. }) => break Ok(y),
            Ok(Advance::Event { .. }) => {}
            Err(e) => break Err(e.to_string()),
        }
    };
    let integrate_s = t.elapsed().as_secs_f64();
    let s = integ.stats().clone();
    let mut row = json!({
        "cloud": cloud.name(), "initial": initial, "size": n, "particles": bc.len(),
        "per_axis": (!cloud.scattered()).then_some(n),
        "unknowns": sys.unknowns().len(), "spacing": bc.spacing,
        "integrator": integ.method(),
        "steps": s.steps, "newton_iters": s.newton_iters, "rejected_steps": s.rejected_steps,
        "rhs_calls": s.rhs_calls, "jac_evals": s.jac_evals, "factorizations": s.factorizations,
        "operator_build_seconds": build_s, "integrate_seconds": integrate_s,
    });
    for (k, v) in audit.as_object().into_iter().flatten() {
        row[k] = v.clone();
    }
    let y = match outcome {
        Ok(y) => y,
        Err(e) => {
            row["failure"] = json!(e);
            row["error"] = json!({"max": null, "l2": null});
            row["wall_seconds"] = json!(t_all.elapsed().as_secs_f64());
            return Ok(row);
        }
    };
    let theta = sys.scatter(&y, &vec![0.0; bc.len()])?;
    let kt = args.kappa * args.t_final;
    let ex: Vec<f64> = bc
        .positions()
        .iter()
        .map(|x| exact(initial, x, kt))
        .collect();
    let err: Vec<f64> = theta.iter().zip(&ex).map(|(a, b)| a - b).collect();
    let norms = Norms::of(&err, bc.cloud.volumes(), &vec![true; err.len()]);
    if let Some(dir) = &args.vtk_dir {
        std::fs::create_dir_all(dir)?;
        msph::vtk::write_points_file(
            dir.join(format!("heat_plate_{initial}_{}_{n}.vtk", cloud.name())),
            &format!(
                "MSPH heat plate, {initial} initial temperature, {} cloud, t = {}",
                cloud.name(),
                args.t_final
            ),
            bc.positions(),
            &[("theta", &theta), ("exact", &ex), ("error", &err)],
        )?;
    }
    let peak = ex.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    row["error"] = norms.json();
    row["relative_max_error"] = json!(norms.max / peak);
    row["exact_max"] = json!(peak);
    row["wall_seconds"] = json!(t_all.elapsed().as_secs_f64());
    Ok(row)
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    common::check_sizes("--sizes", &args.sizes, 5, 1)?;
    common::check_sizes("--particles", &args.particles, 4, 1)?;
    let clouds = clouds_by_names(&args.clouds)?;
    let t0 = Instant::now();
    let mut out = Vec::new();
    for initial in &args.initial {
        if initial != "sine" && initial != "uniform" {
            return Err(format!("unknown initial condition {initial}: sine or uniform").into());
        }
        for &cloud in &clouds {
            if !args.json {
                println!(
                    "\n{initial} initial temperature, {} cloud, {} kernel, kappa = {}, t = {}, {} rtol {:e} atol {:e}",
                    cloud.name(), args.kernel, args.kappa, args.t_final, args.integrator, args.rtol, args.atol
                );
                println!(
                    "{:>6} {:>9} {:>10} {:>10} {:>10} {:>9} {:>6} {:>7} {:>5} {:>8}",
                    "n",
                    "particles",
                    "abscissa",
                    "max err",
                    "L2 err",
                    "rel max",
                    "steps",
                    "newton",
                    "LU",
                    "wall s"
                );
            }
            let sizes = if cloud.scattered() {
                &args.particles
            } else {
                &args.sizes
            };
            let mut rows = Vec::new();
            for &n in sizes {
                let r = run(cloud, n, initial, &args)?;
                if !args.json {
                    let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
                    let u = |k: &str| r[k].as_u64().unwrap_or(0);
                    println!(
                        "{:>6} {:>9} {:>10} {:>10.3e} {:>10.3e} {:>9.2e} {:>6} {:>7} {:>5} {:>8.2}{}",
                        n,
                        u("particles"),
                        // "-" where the audit was skipped (null in --json).
                        r["spectral_abscissa"]
                            .as_f64()
                            .map_or("-".to_string(), |a| format!("{a:.3e}")),
                        r["error"]["max"].as_f64().unwrap_or(f64::NAN),
                        r["error"]["l2"].as_f64().unwrap_or(f64::NAN),
                        f("relative_max_error"),
                        u("steps"),
                        u("newton_iters"),
                        u("factorizations"),
                        f("wall_seconds"),
                        r["failure"].as_str().map_or(String::new(), |e| format!("  failed: {e}")),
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
            // The Laplacian is O(h^2) inside a lattice and O(h) on scattered clouds.
            let predicted = if cloud.scattered() { 1.0 } else { 2.0 };
            if !args.json {
                // "-" with fewer than two sizes (null in --json).
                let o = |v: f64| {
                    if v.is_finite() {
                        format!("{v:.2}")
                    } else {
                        "-".to_string()
                    }
                };
                println!(
                    "  measured order: max {}, L2 {} (predicted {predicted})",
                    o(omax),
                    o(ol2)
                );
            }
            out.push(
                json!({"initial": initial, "cloud": cloud.name(), "rows": rows,
                            "order_max": omax, "order_l2": ol2, "predicted_order": predicted}),
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"problem": "heat_plate", "kappa": args.kappa, "t_final": args.t_final,
            "rtol": args.rtol, "atol": args.atol, "kernel": args.kernel, "order": 2,
            "integrator": args.integrator,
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
