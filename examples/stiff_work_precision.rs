//! Work-precision table of the BDF integrator on the stiff test set: correct digits (scd and
//! mescd) against steps, right-hand-side calls and wall time for `rtol = 1e-4 ... 1e-10`, with
//! the absolute tolerances of the test set's experiments (`StiffProblem::atol`).
//!
//! `cargo run --release --example stiff_work_precision [-- --method radau]` (`--method bdf`, the
//! default, or `radau` for Radau IIA of order 5; `--no-stald` turns BDF's stability limit
//! detection off).

use clap::Parser;
use msph::ode::test_problems::StiffProblem;
use msph::ode::{Advance, Bdf, BdfOptions, OdeError, Radau, RadauOptions, Stats, Tolerance};
use std::time::Instant;

/// The integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    /// Variable-order BDF (orders 1-5).
    Bdf,
    /// Radau IIA of order 5.
    Radau,
}

#[derive(Parser)]
#[command(
    about = "Work-precision table of msph's stiff integrators on the stiff test set (rtol 1e-4 ... 1e-10)"
)]
struct Args {
    /// The integrator.
    #[arg(long, value_enum, default_value_t = Method::Bdf)]
    method: Method,
    /// Turn the stability limit detection of the integrator off.
    #[arg(long)]
    no_stald: bool,
}

/// Integrates `p` to its end with `method` at `rtol` (and the test set's atol).
fn solve(
    p: StiffProblem,
    method: Method,
    rtol: f64,
    stald: bool,
) -> (Result<Advance, OdeError>, Stats) {
    let atol = Tolerance::Scalar(p.atol(rtol));
    match method {
        Method::Bdf => {
            let opts = BdfOptions::default()
                .rtol(rtol)
                .atol(atol)
                .stability_limit_detection(stald);
            let mut bdf = Bdf::new(p.system(), 0.0, &p.y0(), opts).expect("valid options");
            let res = bdf.advance_to(p.t_end());
            (res, bdf.stats().clone())
        }
        Method::Radau => {
            let opts = RadauOptions::with_tolerances(rtol, atol);
            let mut r = Radau::new(p.system(), 0.0, &p.y0(), opts).expect("valid options");
            let res = r.advance_to(p.t_end());
            (res, r.stats().clone())
        }
    }
}

fn main() {
    let args = Args::parse();
    let stald = !args.no_stald;
    println!("method {:?}", args.method);
    println!(
        "{:<6} {:>6} {:>8} {:>6} {:>7} {:>5} {:>7} {:>5} {:>5} {:>9}",
        "prob", "rtol", "scd", "mescd", "steps", "rej", "rhs", "jac", "lu", "wall_ms"
    );
    for p in StiffProblem::ALL {
        let mut fit = Vec::new();
        for k in 4..=10 {
            let rtol = 10f64.powi(-k);
            let t0 = Instant::now();
            let (res, s) = solve(p, args.method, rtol, stald);
            let wall = t0.elapsed().as_secs_f64() * 1e3;
            match res {
                Ok(Advance::Reached { y, .. }) => {
                    let mescd = p.mescd(&y, rtol);
                    fit.push((k as f64, mescd));
                    println!(
                        "{:<6} {:>6.0e} {:>8.2} {:>6.2} {:>7} {:>5} {:>7} {:>5} {:>5} {:>9.2}",
                        p.name(),
                        rtol,
                        p.scd(&y),
                        mescd,
                        s.steps,
                        s.rejected_steps,
                        s.rhs_calls,
                        s.jac_evals,
                        s.factorizations,
                        wall
                    )
                }
                Ok(other) => println!("{:<6} {:>6.0e} unexpected {other:?}", p.name(), rtol),
                Err(e) => println!("{:<6} {:>6.0e} failed: {e}", p.name(), rtol),
            }
        }
        let n = fit.len() as f64;
        let (mx, my) = (
            fit.iter().map(|f| f.0).sum::<f64>() / n,
            fit.iter().map(|f| f.1).sum::<f64>() / n,
        );
        let slope = fit.iter().map(|f| (f.0 - mx) * (f.1 - my)).sum::<f64>()
            / fit.iter().map(|f| (f.0 - mx) * (f.0 - mx)).sum::<f64>();
        println!(
            "{:<6} mescd against requested digits: fitted slope {slope:.2}",
            p.name()
        );
    }
    println!(
        "scd counts every component relatively, also those far below atol (ROBER's y2 ~ 8e-14, \
         E5's y1 ~ 1e-290); mescd measures them against atol/rtol."
    );
}
