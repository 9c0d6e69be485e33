//! The adiabatic shear band of Batra and Zhang (2004), Sec. 3, by MSPH: one run, written as it
//! goes (CSV time history at y = 0, spatial snapshots), PNG figures like the paper's Figs.
//! 2(b-d), 3(a-b) and 6, and a summary beside the paper's values (or one JSON object with
//! `--json`).
//!
//! ```text
//! cargo run --release --example adiabatic_shear -- --particles 442
//! cargo run --release --example adiabatic_shear -- --scene crates/shear-band/scenes/paper-442.toml --json
//! cargo run --release --example adiabatic_shear -- --t-end-us 62 --resume
//! ```
//!
//! The run writes a checkpoint into its output folder every `--checkpoint-every-us` simulated
//! microseconds and every `--checkpoint-every-s` wall-clock seconds, at the end, and on Ctrl-C
//! or SIGTERM (which stop the run at the next output time, leaving the CSV files valid, and
//! print the command that continues it); `--resume` continues the run found there to the end
//! time given (the same options otherwise), with the same results, bit for bit, as an
//! uninterrupted run. An output folder that holds another run's files is refused unless
//! `--replace` is given. Before the run, a cheap check warns about configurations known to go
//! wrong (`--no-check` skips it); the progress bar shows the step rate and the time left, and
//! warns when the rate collapses.
//!
//! A scene ([`shear_band::scene`]) states the whole problem in physical units (material,
//! loading, initial state) and the numerics and outputs; every key is also an option
//! (`--density-kg-m3`, `--t-end-us`, `--kernel`, ...), and options override the scene file. The
//! run writes its resolved scene, every default included, as `scene.toml` into its output
//! folder: `--scene <out>/scene.toml` reruns it.

mod cli;
mod figure;
mod plots;
mod report;

use clap::Parser;
use cli::Cli;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use shear_band::run::{
    preflight, run_controlled, Progress, RateMonitor, RunConfig, RunControl, RunSummary,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn main() {
    // The signal watch first: Ctrl-C or SIGTERM from here on stops the process cleanly (before
    // the run: at once, nothing written; during it: at the next output time, with a checkpoint).
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        if let Err(e) = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst)) {
            eprintln!(
                "warning: no signal handler ({e}); Ctrl-C and SIGTERM will not write a checkpoint"
            );
        }
    }
    let cli = Cli::parse();
    let file = cli::scene_file(&cli).unwrap_or_else(|e| fail(e));
    let resolved = cli::resolve(&cli, file).unwrap_or_else(|e| fail(e));
    for d in &resolved.dropped {
        eprintln!("warning: {d}");
    }
    let config = resolved.config;
    config.validate().unwrap_or_else(|e| fail(e));
    checks(&cli, &config, &stop);
    let bar = progress_bar(cli.json);
    let mut monitor = RateMonitor::new();
    let mut progress = |p: &Progress| show(&bar, &mut monitor, p);
    let control = RunControl::new(
        Some(resolved.checkpoint_every_us),
        Some(resolved.checkpoint_every_s),
        cli.resume,
        Some(stop),
    )
    .replacing(cli.replace)
    .with_scene(format!(
        "# The resolved scene of this run (shear-band {}); rerun it with\n# cargo run --release --example adiabatic_shear -- --scene <this file>\n{}",
        env!("CARGO_PKG_VERSION"),
        resolved.scene.to_toml()
    ));
    let summary = run_controlled(&config, &control, &mut progress).unwrap_or_else(|e| fail(e));
    bar.finish_and_clear();
    let out = resolved.out;
    if summary.stopped && config.refine.is_some() {
        eprintln!(
            "stopped by a signal at {:.4} us; a run that refines its layout keeps no checkpoint (it would not carry the layout): rerun it from the start",
            summary.t_reached_us
        );
    } else if summary.stopped {
        eprintln!(
            "stopped by a signal at {:.4} us; checkpoint in {}. Continue with the same options and --resume:\n  {}",
            summary.t_reached_us,
            out.display(),
            resume_command()
        );
    }
    if resolved.plots
        && let Err(e) = plots::all(&out, &summary)
    {
        eprintln!("warning: figures not written: {e}");
    }
    if let Some(w) = report::resolution_warning(&summary) {
        eprintln!("warning: {w}");
    }
    if cli.json {
        println!("{}", report::json(&config, &summary));
    } else {
        report::table(&config, &summary, &out);
    }
    exit(&summary);
}

/// The checks before the run: warnings, never a refusal (the user may want the experiment).
/// They run beside the signal watch: Ctrl-C or SIGTERM during them ends the process at once,
/// before anything is written (exit 130).
fn checks(cli: &Cli, config: &RunConfig, stop: &AtomicBool) {
    let stopped = || {
        eprintln!("stopped by a signal during the checks before the run; nothing was written");
        std::process::exit(130);
    };
    if stop.load(Ordering::SeqCst) {
        stopped();
    }
    if cli.no_check && !cli.check_spectrum {
        return;
    }
    let (audit, show) = (!cli.no_check, cli.check_spectrum);
    let (tx, rx) = std::sync::mpsc::channel();
    let job = config.clone();
    std::thread::spawn(move || {
        let _ = tx.send(run_checks(&job, audit, show));
    });
    let lines = loop {
        match rx.recv_timeout(std::time::Duration::from_millis(20)) {
            Ok(lines) => break lines,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if stop.load(Ordering::SeqCst) {
                    eprintln!(
                        "stopped by a signal during the checks before the run; nothing was written"
                    );
                    std::process::exit(130);
                }
            }
            Err(e) => fail(format!("the checks before the run stopped: {e}")),
        }
    };
    for line in lines.unwrap_or_else(|e| fail(e)) {
        eprintln!("{line}");
    }
}

/// The checks' messages: the warnings of [`preflight`] (with `audit`) and the spectrum's
/// extremes (with `show`).
fn run_checks(config: &RunConfig, audit: bool, show: bool) -> Result<Vec<String>, String> {
    let mut lines = Vec::new();
    if audit {
        for w in preflight(config, true).map_err(|e| e.to_string())? {
            lines.push(format!("warning: {w} (--no-check skips these checks)"));
        }
    }
    if show {
        let model = config.model().map_err(|e| e.to_string())?;
        let e = shear_band::run::elastic_spectrum_of(&model).map_err(|e| e.to_string())?;
        let verdict = if e.is_stable() {
            "stable".to_string()
        } else {
            format!(
                "UNSTABLE: a mode grows by {:.3e} over the run (try --elastic-pair adjoint)",
                e.growth_over(config.scales.t_from_us(config.t_end_us))
            )
        };
        lines.push(format!(
            "elastic spectrum: max Re {:.3e}, spectral radius {:.3e}: {verdict}",
            e.max_re, e.radius
        ));
    }
    Ok(lines)
}

fn progress_bar(hidden: bool) -> ProgressBar {
    let bar = ProgressBar::new(1000);
    if hidden {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    } else {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise}]")
                .expect("a valid template"),
        );
    }
    bar
}

fn duration(s: f64) -> String {
    if !s.is_finite() {
        "?".into()
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The bar at one output time: simulated time, stress at y = 0, steps, step rate, simulated
/// time per wall second and the time left at that rate; a warning when the rate collapses.
fn show(bar: &ProgressBar, monitor: &mut RateMonitor, p: &Progress) {
    let r = monitor.update(p.wall_s, p.t_us, p.steps, p.t_end_us);
    bar.set_position((1000.0 * p.t_us / p.t_end_us) as u64);
    bar.set_message(format!(
        "t = {:8.3} of {} us  s(0) = {:.4}  steps {} ({:.0}/s, {:.2e} us/s)  left ~{}",
        p.t_us,
        p.t_end_us,
        p.s0,
        p.steps,
        r.steps_per_s,
        r.us_per_s,
        r.eta_s.map_or("?".into(), duration)
    ));
    if let Some(factor) = r.collapsed_by {
        // Printed also without a terminal (a batch log), where the bar is hidden.
        bar.suspend(|| {
            eprintln!(
                "warning: at {:.3} us simulated time advances {factor:.0} times slower than before ({:.2e} us per step): {} more at this rate to reach {} us; Ctrl-C or SIGTERM stops with a checkpoint",
                p.t_us,
                r.us_per_step,
                r.eta_s.map_or("?".into(), duration),
                p.t_end_us
            )
        });
    }
}

/// The command line that continues this run: the same arguments, `--resume` added once,
/// `--replace` dropped.
fn resume_command() -> String {
    let mut args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--replace" && a != "--force")
        .collect();
    if !args.iter().any(|a| a == "--resume") {
        args.push("--resume".into());
    }
    format!(
        "cargo run --release --example adiabatic_shear -- {}",
        args.join(" ")
    )
}

fn exit(summary: &RunSummary) {
    if summary.failure.is_some() {
        std::process::exit(1);
    }
    if summary.stopped {
        std::process::exit(130);
    }
}
