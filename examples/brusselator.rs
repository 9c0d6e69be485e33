//! The 1D Brusselator with `N` grid points (`2N` unknowns, banded Jacobian) on `t ∈ [0, 10]`.
//!
//! Prints set-up and integration wall time, work counters and the max abs error at `t = 10`
//! against a reference computed by the same integrator at `rtol = atol = 1e-12` (in the same
//! run, not timed). `--json` prints one JSON object instead.
//!
//! `cargo run --release --example brusselator -- --n 1000 --solver banded`

use clap::{Parser, ValueEnum};
use msph::ode::test_problems::Brusselator1D;
use msph::ode::{Advance, Bdf, BdfOptions, LinearSolverKind, Tolerance};
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Solver {
    Auto,
    Dense,
    Banded,
    Sparse,
}

#[derive(Parser, Debug)]
#[command(about = "1D Brusselator integrated by msph's BDF")]
struct Args {
    /// Number of interior grid points (at least 1).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    n: u32,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-7)]
    rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-7)]
    atol: f64,
    /// Linear solver.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    solver: Solver,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn solve(
    n: usize,
    rtol: f64,
    atol: f64,
    kind: LinearSolverKind,
) -> (Vec<f64>, f64, f64, msph::ode::Stats, LinearSolverKind) {
    let t0 = Instant::now();
    let sys = Brusselator1D::new(n);
    let y0 = sys.initial_state();
    let opts = BdfOptions::default()
        .rtol(rtol)
        .atol(Tolerance::Scalar(atol))
        .linear_solver(kind);
    let mut bdf = Bdf::new(sys, 0.0, &y0, opts).expect("valid options");
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let y = match bdf.advance_to(10.0).expect("integration succeeds") {
        Advance::Reached { y, .. } => y,
        Advance::Event { .. } => unreachable!("no events"),
    };
    let wall = t1.elapsed().as_secs_f64();
    let used = bdf.linear_solver().expect("Newton");
    (y, setup, wall, bdf.stats().clone(), used)
}

fn main() {
    let args = Args::parse();
    let kind = match args.solver {
        Solver::Auto => LinearSolverKind::Auto,
        Solver::Dense => LinearSolverKind::Dense,
        Solver::Banded => LinearSolverKind::Banded,
        Solver::Sparse => LinearSolverKind::SparseLu,
    };
    let (y, setup, wall, stats, used) = solve(args.n as usize, args.rtol, args.atol, kind);
    let (yref, _, ref_wall, ref_stats, _) = solve(args.n as usize, 1e-12, 1e-12, kind);
    let err = y
        .iter()
        .zip(&yref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let solver = match used {
        LinearSolverKind::Dense => "dense",
        LinearSolverKind::Banded => "banded",
        LinearSolverKind::SparseLu => "sparse",
        LinearSolverKind::Auto => "auto",
    };
    if args.json {
        let j = serde_json::json!({
            "n": args.n, "rtol": args.rtol, "atol": args.atol, "solver": solver,
            "wall_s": wall, "setup_s": setup, "steps": stats.steps, "rejected_steps": stats.rejected_steps,
            "rhs_calls": stats.rhs_calls, "rhs_calls_jacobian": stats.rhs_calls_jacobian,
            "jac_evals": stats.jac_evals, "factorizations": stats.factorizations,
            "newton_iters": stats.newton_iters, "newton_conv_failures": stats.newton_conv_failures,
            "max_abs_err": err,
        });
        println!("{j}");
    } else {
        println!(
            "1D Brusselator, N = {} ({} unknowns), rtol = {:e}, atol = {:e}, solver {solver}",
            args.n,
            2 * args.n,
            args.rtol,
            args.atol
        );
        println!("set-up        {:9.3} ms", setup * 1e3);
        println!("integration   {:9.3} ms", wall * 1e3);
        println!(
            "steps         {:6} ({} rejected)",
            stats.steps, stats.rejected_steps
        );
        println!(
            "rhs calls     {:6} ({} for Jacobians, {} colours)",
            stats.rhs_calls, stats.rhs_calls_jacobian, stats.jacobian_colors
        );
        println!("Jacobians     {:6}", stats.jac_evals);
        println!("LU            {:6}", stats.factorizations);
        println!(
            "Newton iters  {:6} ({} convergence failures)",
            stats.newton_iters, stats.newton_conv_failures
        );
        println!("orders        {:?}", &stats.order_counts[1..]);
        println!("max abs error {:9.3e} (against rtol = atol = 1e-12)", err);
        println!(
            "(reference: {} steps, {:.1} ms)",
            ref_stats.steps,
            ref_wall * 1e3
        );
    }
}
