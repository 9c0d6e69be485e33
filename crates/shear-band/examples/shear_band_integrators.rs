//! The 442-particle shear band demo (the default scheme, staggered; `--scheme dissipative` or
//! `collocated` for the others) integrated directly to 61.5 us by each
//! of msph's stiff integrators (BDF capped at order 2, and Radau IIA of order 5 with the run
//! driver's factor reuse, Jacobian policy and Newton tolerance, chosen by measurement), at the
//! demo's `rtol = atol = 1e-7`: steps, work counters, wall time with its split (model
//! right-hand side, Jacobian, events, factorisations, solves, the rest), t_ASB and the plastic
//! strain at `y = 0`. For Radau the factorisation and solve columns are wall time with the
//! condensation's eliminations (and overlap where the two Newton systems run concurrently);
//! a line above the table gives each matrix's own factorisation and solve times and how often
//! the two systems ran concurrently.
//!
//! `cargo run --release -p shear-band --example shear_band_integrators [-- --json] [--rtol 1e-7]`
//! (`--radau-only`; `--concurrent-min 18446744073709551615` for sequential Newton systems). The
//! criterion bench of the same run is `cargo bench -p msph-bench --bench shear_band`.
//!
//! The table ends with the t_ASB difference between the methods, checked against 0.01 us: at
//! rtol 1e-7 BDF2's own tolerance error in t_ASB is about 0.006 us (its t_ASB moves by +0.0056 us
//! from rtol 1e-7 to 1e-9), Radau's a few 1e-4 us (measured on the dissipative scheme: 60.39875
//! at 1e-7, 60.39872 at 1e-10; any change of the step sequence, from the Newton tolerance or
//! the factor reuse, moves it by up to 5e-4 us).

use clap::Parser;
use msph::ode::{
    Advance, Bdf, BdfOptions, LinearSolverKind, OdeError, OdeSystem, Radau, RadauOptions, RhsError,
    Tolerance,
};
use msph::sparse::SparsityPattern;
use shear_band::layout::{paper_layout, refined};
use shear_band::model::{Scheme, ShearBand, GAMMA_P};
use shear_band::run::{RunConfig, DEFAULT_PRIMARY_BETA};
use shear_band::scheme::STAGGERED_H_FACTOR;
use shear_band::units;
use std::time::{Duration, Instant};

#[derive(Parser)]
#[command(about = "The 442-particle shear band by BDF (order 2) and Radau IIA: work and results")]
struct Args {
    /// Relative and absolute tolerance.
    #[arg(long, default_value_t = 1e-7)]
    rtol: f64,
    /// Number of particles (a layout of Eq. 3.25).
    #[arg(long, default_value_t = 442)]
    particles: usize,
    /// The 442 layout refined smoothly to this many particles instead
    /// (`shear_band::layout::refined`).
    #[arg(long)]
    refined: Option<usize>,
    /// The staggered scheme's hyperviscosity `eps_0` (0: the bare stress points).
    #[arg(long, default_value_t = shear_band::scheme::STAGGERED_STRENGTH)]
    staggered_dissipation: f64,
    /// Runs of each method (the fastest wall time is reported).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Radau: reuse the LU factors while the step size is within this relative change
    /// (RADAU5: 0; the run driver's value by default).
    #[arg(long, default_value_t = shear_band::run::RADAU_REFACTOR_RATIO)]
    refactor_ratio: f64,
    /// Radau: re-evaluate the Jacobian after a step whose Newton rate exceeded this (RADAU5:
    /// 0.001; the run driver's value by default).
    #[arg(long, default_value_t = shear_band::run::RADAU_JACOBIAN_RATE)]
    jacobian_rate: f64,
    /// Radau: the Newton stopping tolerance (the run driver's value by default; `0`: RADAU5's
    /// default, 1.5e-3 at rtol 1e-7).
    #[arg(long)]
    newton_tol: Option<f64>,
    /// Radau's linear solver: auto (here a banded real and a sparse complex LU), banded or
    /// sparse. BDF uses auto (banded).
    #[arg(long, default_value = "auto")]
    solver: String,
    /// Radau: eliminate the unknowns whose Jacobian row and column hold at most this many
    /// entries (psi and gamma_p: 4; 0: off; the run driver's value by default).
    #[arg(long, default_value_t = shear_band::run::RADAU_CONDENSE_MAX_ENTRIES)]
    condense: usize,
    /// Radau: factorise and solve the real and the complex system concurrently from this many
    /// unknowns (after condensation; the library's default by default).
    #[arg(long)]
    concurrent_min: Option<usize>,
    /// Radau only (for tuning its options).
    #[arg(long)]
    radau_only: bool,
    /// The scheme after the collapse: staggered (the default), dissipative or collocated.
    #[arg(long, default_value = "staggered")]
    scheme: String,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
}

/// The model, timing its right-hand side, Jacobian and event functions.
struct Timed {
    model: ShearBand,
    rhs: Duration,
    jac: Duration,
    events: Duration,
}

impl OdeSystem for Timed {
    fn len(&self) -> usize {
        self.model.len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        let s = Instant::now();
        let r = self.model.rhs(t, y, dydt);
        self.rhs += s.elapsed();
        r
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        self.model.jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        let s = Instant::now();
        let r = self.model.jacobian(t, y, values);
        self.jac += s.elapsed();
        r
    }
    fn num_events(&self) -> usize {
        self.model.num_events()
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        let s = Instant::now();
        self.model.events(t, y, g);
        self.events += s.elapsed();
    }
}

/// One row of the table.
#[derive(serde::Serialize, Clone, Debug)]
struct Row {
    method: String,
    max_order: usize,
    steps: usize,
    rejected: usize,
    rhs: usize,
    jac: usize,
    lu: usize,
    solves: usize,
    wall_s: f64,
    rhs_s: f64,
    jac_s: f64,
    events_s: f64,
    factor_s: f64,
    solve_s: f64,
    other_s: f64,
    t_asb_us: Option<f64>,
    gamma_p0_61_5: f64,
}

/// What a run needs from an integrator.
trait Integrator {
    fn advance(&mut self, t: f64) -> Result<Advance, OdeError>;
    /// `(steps, rejected, rhs, jac, lu)`.
    fn counts(&self) -> (usize, usize, usize, usize, usize);
    /// `(factor, solve, solves)`.
    fn linear(&self) -> (Duration, Duration, usize);
    fn timed(&self) -> &Timed;
}

impl Integrator for Bdf<Timed> {
    fn advance(&mut self, t: f64) -> Result<Advance, OdeError> {
        self.advance_to(t)
    }
    fn counts(&self) -> (usize, usize, usize, usize, usize) {
        let s = self.stats();
        (
            s.steps,
            s.rejected_steps,
            s.rhs_calls,
            s.jac_evals,
            s.factorizations,
        )
    }
    fn linear(&self) -> (Duration, Duration, usize) {
        let t = self.solve_timings().unwrap_or_default();
        (t.factor, t.solve, t.solves)
    }
    fn timed(&self) -> &Timed {
        self.system()
    }
}

impl Integrator for Radau<Timed> {
    fn advance(&mut self, t: f64) -> Result<Advance, OdeError> {
        self.advance_to(t)
    }
    fn counts(&self) -> (usize, usize, usize, usize, usize) {
        let s = self.stats();
        (
            s.steps,
            s.rejected_steps,
            s.rhs_calls,
            s.jac_evals,
            s.factorizations,
        )
    }
    fn linear(&self) -> (Duration, Duration, usize) {
        let t = self.solve_timings();
        (t.factor, t.solve, t.solves)
    }
    fn timed(&self) -> &Timed {
        self.system()
    }
}

/// Integrates to `t_end_us`, locating t_ASB (the first fall of the stress rate at `y = 0`
/// below `-10 mu` after the run's arming time, as the demo does).
fn run<I: Integrator>(
    method: &str,
    max_order: usize,
    mut integ: I,
    config: &RunConfig,
) -> Result<(Row, I), OdeError> {
    let primary = config
        .betas
        .iter()
        .position(|&b| b == DEFAULT_PRIMARY_BETA)
        .expect("the paper's thresholds hold the primary one");
    let t_end = units::t_from_us(config.t_end_us);
    let start = Instant::now();
    let mut t_asb_us = None;
    let y = loop {
        match integ.advance(t_end)? {
            Advance::Reached { y, .. } => break y,
            Advance::Event {
                index, t, rising, ..
            } => {
                let t_us = units::t_us(t);
                if index == primary
                    && !rising
                    && t_asb_us.is_none()
                    && t_us >= config.onset_armed_from_us
                {
                    t_asb_us = Some(t_us);
                }
            }
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let (steps, rejected, rhs, jac, lu) = integ.counts();
    let (factor, solve, solves) = integ.linear();
    let m = integ.timed();
    let (rhs_s, jac_s, events_s) = (
        m.rhs.as_secs_f64(),
        m.jac.as_secs_f64(),
        m.events.as_secs_f64(),
    );
    let (factor_s, solve_s) = (factor.as_secs_f64(), solve.as_secs_f64());
    let row = Row {
        method: method.into(),
        max_order,
        steps,
        rejected,
        rhs,
        jac,
        lu,
        solves,
        wall_s: wall,
        rhs_s,
        jac_s,
        events_s,
        factor_s,
        solve_s,
        other_s: wall - rhs_s - jac_s - events_s - factor_s - solve_s,
        t_asb_us,
        gamma_p0_61_5: y[config.physics.fields().at(0, GAMMA_P)],
    };
    Ok((row, integ))
}

fn timed(config: &RunConfig) -> Result<(Timed, Vec<f64>), Box<dyn std::error::Error>> {
    let model = config.model()?;
    let y0 = model.initial_state(&config.initial);
    assert_eq!(model.positions()[0], 0.0, "particle 0 sits at y = 0");
    assert_eq!(y0.len(), model.unknowns());
    Ok((
        Timed {
            model,
            rhs: Duration::ZERO,
            jac: Duration::ZERO,
            events: Duration::ZERO,
        },
        y0,
    ))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut config = RunConfig::paper(args.particles)?;
    if let Some(n) = args.refined {
        config.layout = refined(&paper_layout(442)?, n)?;
    }
    if let Some(disc) = config.discretisation_mut() {
        disc.scheme = scheme_by_name(&args.scheme, args.staggered_dissipation)?;
    }
    config.rtol = args.rtol;
    config.atol = args.rtol;
    let t_stop = Some(units::t_from_us(config.t_end_us));
    let solver = match args.solver.as_str() {
        "auto" => LinearSolverKind::Auto,
        "banded" => LinearSolverKind::Banded,
        "sparse" => LinearSolverKind::SparseLu,
        other => return Err(format!("--solver {other}: use auto, banded or sparse").into()),
    };
    let mut rows: Vec<Row> = Vec::new();
    let best = |rows: &mut Vec<Row>, r: Row| match rows.last_mut() {
        Some(last) if last.method == r.method && last.max_order == r.max_order => {
            if r.wall_s < last.wall_s {
                *last = r;
            }
        }
        _ => rows.push(r),
    };
    for _ in 0..if args.radau_only {
        0
    } else {
        args.repeat.max(1)
    } {
        let (sys, y0) = timed(&config)?;
        let mut opts = BdfOptions::default()
            .rtol(config.rtol)
            .atol(Tolerance::Scalar(config.atol))
            .max_order(2)
            .max_steps(config.max_steps);
        opts.common.t_stop = t_stop;
        let bdf = Bdf::new(sys, 0.0, &y0, opts)?;
        best(&mut rows, run("BDF", 2, bdf, &config)?.0);
    }
    for _ in 0..args.repeat.max(1) {
        let (sys, y0) = timed(&config)?;
        let mut opts = RadauOptions::with_tolerances(config.rtol, Tolerance::Scalar(config.atol));
        opts.common.max_steps = config.max_steps;
        opts.common.t_stop = t_stop;
        opts.refactor_ratio = args.refactor_ratio;
        opts.jacobian_rate = args.jacobian_rate;
        opts.newton_tol = match args.newton_tol {
            None => shear_band::run::radau_options(&config).newton_tol,
            Some(0.0) => None,
            given => given,
        };
        opts.common.linear_solver = solver;
        opts.condense_max_entries = args.condense;
        if let Some(m) = args.concurrent_min {
            opts.concurrent_min_unknowns = m;
        }
        let radau = Radau::new(sys, 0.0, &y0, opts)?;
        let (row, radau) = run("Radau IIA", 5, radau, &config)?;
        let (re, cx) = radau.solve_timings_by_matrix();
        if !args.json {
            println!(
                "Radau: {} unknowns condensed; real matrix: LU {:.3} s, {} solves {:.3} s; complex matrix: LU {:.3} s, {} solves {:.3} s",
                radau.condensed_unknowns(), re.factor.as_secs_f64(), re.solves, re.solve.as_secs_f64(),
                cx.factor.as_secs_f64(), cx.solves, cx.solve.as_secs_f64()
            );
            let c = radau.concurrency();
            println!(
                "Radau: factorisations sequential / concurrent {} / {}, Newton solve pairs {} / {}",
                c.factorisations[0], c.factorisations[1], c.solves[0], c.solves[1]
            );
        }
        best(&mut rows, row);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    print_table(&args, &config, &rows)
}

/// The scheme of `--scheme`, the staggered one with the hyperviscosity `staggered_strength`.
fn scheme_by_name(
    name: &str,
    staggered_strength: f64,
) -> Result<Scheme, Box<dyn std::error::Error>> {
    Ok(match name {
        "staggered" => Scheme::Staggered {
            h_factor: STAGGERED_H_FACTOR,
            strength: staggered_strength,
        },
        "dissipative" => Scheme::dissipative(),
        "collocated" => Scheme::Collocated,
        other => {
            return Err(
                format!("--scheme {other}: use staggered, dissipative or collocated").into(),
            )
        }
    })
}

/// Prints the work, the split of the wall time and the results of each method, with the
/// targets; an error if the methods' t_ASB disagree by more than 0.01 us.
fn print_table(
    args: &Args,
    config: &RunConfig,
    rows: &[Row],
) -> Result<(), Box<dyn std::error::Error>> {
    let pattern = timed(config)?.0.model.pattern().clone();
    let (kl, ku) = msph::ode::linsolve::bandwidths(&pattern);
    println!(
        "Jacobian: {} entries, bandwidths kl = {kl}, ku = {ku}",
        pattern.nnz()
    );
    let particles = config.layout.len();
    println!(
        "{} particles, {} unknowns, rtol = atol = {:e}, to {} us (best of {} runs)",
        particles,
        config.physics.fields().per_particle() * particles,
        config.rtol,
        config.t_end_us,
        args.repeat.max(1)
    );
    println!(
        "{:<10} {:>3} {:>6} {:>4} {:>6} {:>5} {:>5} {:>6} | {:>7} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} | {:>10} {:>9}",
        "method", "q", "steps", "rej", "rhs", "jac", "LU", "solves", "wall_s", "rhs", "jac", "events",
        "LU", "solve", "other", "t_ASB_us", "gp(0)"
    );
    let t_asb: Vec<f64> = rows.iter().filter_map(|r| r.t_asb_us).collect();
    for r in rows {
        let met = |ok: bool| if ok { "met" } else { "NOT met" };
        println!(
            "{}: {} steps (target at most 3000: {}), {:.3} s wall (target at most 0.25 s: {})",
            r.method,
            r.steps,
            met(r.steps <= 3000),
            r.wall_s,
            met(r.wall_s <= 0.25)
        );
    }
    for r in rows {
        println!(
            "{:<10} {:>3} {:>6} {:>4} {:>6} {:>5} {:>5} {:>6} | {:>7.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3} | {:>10} {:>9.3}",
            r.method, r.max_order, r.steps, r.rejected, r.rhs, r.jac, r.lu, r.solves, r.wall_s,
            r.rhs_s, r.jac_s, r.events_s, r.factor_s, r.solve_s, r.other_s,
            r.t_asb_us.map_or("none".into(), |t| format!("{t:.5}")), r.gamma_p0_61_5
        );
    }
    if t_asb.len() == rows.len() && rows.len() > 1 {
        let spread = t_asb.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - t_asb.iter().cloned().fold(f64::INFINITY, f64::min);
        let within = spread <= 0.01;
        println!(
            "t_ASB spread between the methods: {spread:.5} us ({} the 0.01 us bound)",
            if within { "within" } else { "OUTSIDE" }
        );
        if !within {
            return Err("t_ASB of the methods disagree by more than 0.01 us".into());
        }
    } else if rows.len() > 1 {
        println!("t_ASB not found by every method");
    }
    Ok(())
}
