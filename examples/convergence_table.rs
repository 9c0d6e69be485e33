//! Convergence tables of the order-2 MSPH value, gradient and Laplacian in 2D and 3D, on
//! uniform, jittered and graded clouds of the unit box, interior and near-boundary particles
//! apart, for the test function `exp(q.x) sin(k.x + phi)` of `msph::validation::TestFunction`.
//!
//! ```text
//! cargo run --release --example convergence_table             # readable tables
//! cargo run --release --example convergence_table -- --json   # one JSON object
//! cargo run --release --example convergence_table -- --max-2d 161 --max-3d 41
//! ```

mod common;

use clap::Parser;
use common::{kinds, last_pair_orders, measure, orders, predicted, row_json, Row, OUTPUTS};
use serde_json::json;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "MSPH operator convergence tables in 2D and 3D")]
struct Args {
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
    /// Largest number of particles per axis in 2D (sizes 11, 21, 41, ... up to it).
    #[arg(long, default_value_t = 161)]
    max_2d: usize,
    /// Largest number of particles per axis in 3D (sizes 9, 13, 17, 25, 33, 49, ... up to it).
    #[arg(long, default_value_t = 41)]
    max_3d: usize,
}

fn table<const D: usize>(sizes: &[usize], json_out: bool) -> msph::Result<serde_json::Value> {
    let mut out = Vec::new();
    for kind in kinds() {
        let rows: Vec<Row> = sizes
            .iter()
            .map(|&n| measure::<D>(n, kind))
            .collect::<msph::Result<_>>()?;
        let mut ord = serde_json::Map::new();
        if !json_out {
            println!(
                "\n{D}D {} cloud, h = {} d_2D (Gaussian-polynomial kernel, order 2)",
                kind.name(),
                common::h_factor(D)
            );
            println!(
                "{:>8} {:>9} {:>9} | {:>29} | {:>29} | {:>29} | {:>7}",
                "n/axis",
                "particles",
                "spacing",
                "value  int max / L2, bdy max",
                "gradient",
                "Laplacian",
                "build s"
            );
            for r in &rows {
                print!("{:>8} {:>9} {:>9.3e}", r.per_axis, r.particles, r.spacing);
                for k in 0..3 {
                    let s = r.output(k);
                    print!(
                        " | {:>9.2e} {:>9.2e} {:>9.2e}",
                        s.interior.max, s.interior.l2, s.boundary.max
                    );
                }
                println!(" | {:>7.2}", r.build_seconds);
            }
        }
        for (k, name) in OUTPUTS.iter().enumerate() {
            let o = orders(&rows, k);
            let lp = last_pair_orders(&rows, k);
            let (pi, pb) = predicted(&kind, k);
            if !json_out {
                println!(
                    "  {name:>9} order: interior max {:5.2} L2 {:5.2} (last pair {:5.2} {:5.2}; predicted {pi}), boundary max {:5.2} L2 {:5.2} (last pair {:5.2} {:5.2}; predicted {pb})",
                    o[0], o[1], lp[0], lp[1], o[2], o[3], lp[2], lp[3]
                );
            }
            ord.insert(
                name.to_string(),
                json!({"interior_max": o[0], "interior_l2": o[1], "boundary_max": o[2],
                       "boundary_l2": o[3], "predicted_interior": pi, "predicted_boundary": pb,
                       "last_pair": {"interior_max": lp[0], "interior_l2": lp[1],
                                     "boundary_max": lp[2], "boundary_l2": lp[3]}}),
            );
        }
        out.push(json!({
            "dim": D, "cloud": kind.name(), "h_factor": common::h_factor(D),
            "rows": rows.iter().map(row_json).collect::<Vec<_>>(), "orders": ord,
        }));
    }
    Ok(json!(out))
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let t = Instant::now();
    let s2: Vec<usize> = [11, 21, 41, 81, 161, 321, 641]
        .into_iter()
        .filter(|&n| n <= args.max_2d)
        .collect();
    let s3: Vec<usize> = [9, 13, 17, 25, 33, 41, 49, 65, 81]
        .into_iter()
        .filter(|&n| n <= args.max_3d)
        .collect();
    // A convergence order is a fit over at least two sizes.
    common::check_sizes(&format!("--max-2d {}", args.max_2d), &s2, 11, 2)?;
    common::check_sizes(&format!("--max-3d {}", args.max_3d), &s3, 9, 2)?;
    let t2 = table::<2>(&s2, args.json)?;
    let t3 = table::<3>(&s3, args.json)?;
    let wall = t.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            json!({"kernel": "gaussian", "order": 2, "tables_2d": t2, "tables_3d": t3,
                   "wall_seconds": wall, "threads": rayon::current_num_threads()})
        );
    } else {
        println!(
            "\nwall time {wall:.1} s on {} threads",
            rayon::current_num_threads()
        );
    }
    Ok(())
}
