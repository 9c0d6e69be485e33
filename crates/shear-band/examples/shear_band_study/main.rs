//! The speed/accuracy study of the adiabatic shear band (Batra and Zhang 2004, Sec. 3): a grid
//! of MSPH and finite element (FE) runs of the one model of `shear_band`, each measured
//! by `t_ASB`, the error `eta_0` of Eq. 3.24 against the FE solution on the `p = 5` mesh, the
//! unloading wave speed, the wall time and the integrator's work; the sensitivity of `t_ASB` to
//! the rounding of the printed material parameters; and, with `--sweep-a`, the fit of Eq. 3.28.
//!
//! ```text
//! cargo run --release --example shear_band_study              # the whole grid, markdown
//! cargo run --release --example shear_band_study -- --json    # one JSON object per row
//! cargo run --release --example shear_band_study -- --only fe --sweep-a
//! cargo run --release --example shear_band_study -- --quick   # a small grid for CI
//! ```
//!
//! ## The grid (one factor at a time around the paper's 442-particle run)
//! - FE, Eq. 3.23 meshes `p = 3, 4, 5` at `rtol = atol = 1e-7`, and `p = 5` at `1e-4 ... 1e-9`;
//!   the reference is FE `p = 5` at `rtol = atol = 1e-9`; `p = 3, 4` at `1e-9`; FE with its
//!   nodes at the 442-particle layout and its refinements to 1000 and 2000 (where FE and MSPH
//!   converge together);
//! - MSPH with the dissipative scheme (the grid's rows from before the staggered scheme became
//!   the default), gaussian kernel, `h = 1.5 Delta`, `rtol = atol = 1e-7`: the layouts of
//!   Eq. 3.25 (198, 267, 354, 442 particles) and the 442 layout refined to 1000 and 2000
//!   particles with its grading kept smooth ([`shear_band::layout::refined`]);
//! - MSPH 442, dissipative: the kernels exponential and quartic; `h = 1.0` and `2.0 Delta`;
//!   `rtol = atol = 1e-4 ... 1e-9`; the three kernels with the exactly skew-adjoint elastic
//!   pair (`ElasticPair::Adjoint`), since the default pair is not stable with the exponential
//!   kernel (`tests/shear_band/spectrum.rs`);
//! - MSPH with the staggered scheme (the default; `h = 1.0 Delta`, its own), gaussian kernel,
//!   `rtol = atol = 1e-7`, on the same layouts: 198, 267, 354, 442, 1000 and 2000 particles.
//!
//! Every run goes to `T = 61 us` with the largest BDF order of its method (MSPH 2, FE 3;
//! `--max-order` overrides both: MSPH at order 5 is not robust, the 354-particle run at order 5
//! crawls from the start and crosses an onset threshold spuriously at 10 us) and is
//! sampled at the times of [`shear_band::study::eta_times_us`]; `eta0` is over
//! `0 <= t <= 61 us`, `eta0_60` over `0 <= t <= 60 us` (before the band). The wave speed is the
//! speed of the front's leading edge (`RunSummary::wave_speed`: the arrival of the stress rate
//! `-10 mu` at the particles it reaches by 61 us, from `y = 0.1`). The PNGs
//! `eta0_vs_wall.png` and `eta0_60_vs_wall.png` in `--out` show `eta0` and `eta0_60` against
//! the wall time with the Pareto front; with `--sweep-a`, `t_asb_vs_a.png` shows Fig. 7.
//!
//! `--quick` runs FE `p = 3, 4, 5` and MSPH 198 only (dissipative and staggered) (reference FE `p = 5` at `1e-9`), no
//! sensitivities.
//!
//! ## Over MPI ranks
//! With the `mpi` feature, `--distributed` under `mpirun` spreads the runs of the grid, the
//! sensitivities and the a-sweep over the ranks (one run per rank at a time, run `k` on rank
//! `k mod p`; every rank also runs the FE reference, which every row is measured against) and
//! rank 0 prints and writes the same tables as a single-process run: the same rows in the same
//! order with the same numbers bit for bit, the wall times aside (each row is made by the one
//! function `shear_band::study::grid::grid_row`; `tests/mpi_study` checks the tables agree).
//!
//! ```text
//! cargo build --release -p shear-band --features mpi --example shear_band_study
//! RAYON_NUM_THREADS=1 mpirun -np 4 target/release/examples/shear_band_study --distributed
//! ```

use clap::Parser;
use plotters::prelude::*;
use shear_band::run::{run, RunConfig};
use shear_band::study::grid::{grid, grid_row, grid_table, opt, reference_run, sci, Only, Row};
use shear_band::study::ranks::Ranks;
use shear_band::study::{fit_alpha, Parameter};
use std::io::Write;
use std::path::{Path, PathBuf};

mod plots;
mod sensitivity;
mod sweep;

use plots::*;
use sensitivity::*;
use sweep::*;

#[derive(Parser, Debug)]
#[command(about = "Speed/accuracy study of the adiabatic shear band (MSPH against FE)")]
pub(crate) struct Cli {
    /// Print one JSON object per row instead of markdown tables.
    #[arg(long)]
    pub(crate) json: bool,
    /// Run only the FE or only the MSPH rows (the FE reference is always run).
    #[arg(long, value_enum)]
    pub(crate) only: Option<Only>,
    /// A small grid for CI.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Sweep the thermal softening a (FE p = 5) and fit Eq. 3.28.
    #[arg(long)]
    pub(crate) sweep_a: bool,
    /// Skip the parameter sensitivities of t_ASB.
    #[arg(long)]
    pub(crate) no_sensitivities: bool,
    /// Largest BDF order of every run [default: each method's, MSPH 2 (`RunConfig::paper`),
    /// FE 3 (`RunConfig::fe`)].
    #[arg(long)]
    pub(crate) max_order: Option<usize>,
    /// Output directory (the PNG plot, and `rows.jsonl`, the grid rows as JSON lines).
    #[arg(long, default_value = "out/shear_band_study")]
    pub(crate) out: PathBuf,
    /// Run nothing: draw the plot in `--out` from the `rows.jsonl` files of earlier runs
    /// (e.g. of `--only fe` and `--only msph`).
    #[arg(long, num_args = 1..)]
    pub(crate) plot_from: Vec<PathBuf>,
    /// Spread the runs over the MPI ranks (under `mpirun`; needs the `mpi` feature); rank 0
    /// prints and writes the tables.
    #[arg(long)]
    pub(crate) distributed: bool,
}

pub(crate) fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn main() {
    let cli = Cli::parse();
    if !cli.plot_from.is_empty() {
        plot_from(&cli);
    } else if cli.distributed {
        distributed(&cli);
    } else {
        study(&cli, Ranks::Serial);
    }
}

#[cfg(feature = "mpi")]
fn distributed(cli: &Cli) {
    let universe = mpi::initialize().unwrap_or_else(|| fail("MPI was already initialised"));
    study(cli, Ranks::Mpi(&universe.world()));
}

#[cfg(not(feature = "mpi"))]
fn distributed(_: &Cli) {
    fail(
        "--distributed needs the mpi feature: cargo build --release -p shear-band --features mpi \
         --example shear_band_study, then mpirun -np <ranks> target/release/examples/shear_band_study --distributed",
    )
}

/// The progress line of a finished row (stderr).
fn progress(ranks: &Ranks, r: &Row) {
    let on = if ranks.size() > 1 {
        format!("[rank {}] ", ranks.rank())
    } else {
        String::new()
    };
    eprintln!(
        "{on}{} {} {}: t_ASB {} eta0 {} wall {:.1} s",
        r.method,
        r.particles
            .map_or(format!("p={}", r.p.unwrap_or(0.0)), |n| n.to_string()),
        r.kernel.as_deref().unwrap_or(""),
        opt(r.t_asb_us, 4),
        sci(r.eta0),
        r.wall_s
    );
}

/// The whole study on `ranks`: the grid, the sensitivities, the a-sweep; rank 0 writes.
fn study(cli: &Cli, ranks: Ranks) {
    let root = ranks.is_root();
    let start = std::time::Instant::now();
    let rows = grid_rows(cli, &ranks);
    if root && !cli.json {
        println!(
            "# Shear band study: eta_0 against FE p = 5 at rtol = atol = 1e-9 (first row), max BDF order {}\n",
            cli.max_order
                .map_or("MSPH 2, FE 3".to_string(), |k| k.to_string())
        );
        for line in grid_table(&rows) {
            println!("{line}");
        }
    }
    if !cli.quick && !cli.no_sensitivities {
        sensitivities(cli, &ranks);
    }
    if cli.sweep_a {
        sweep_a(cli, &ranks);
    }
    if !root {
        return;
    }
    if let Err(e) = plots(&cli.out, &rows) {
        eprintln!("warning: plot not written: {e}");
    }
    let total = start.elapsed().as_secs_f64();
    if cli.json {
        println!("{}", serde_json::json!({"kind": "total", "wall_s": total}));
    } else {
        println!("\nwhole study: {total:.1} s wall");
    }
}

/// The grid's rows, the reference first, on every rank; rank 0 writes `rows.jsonl` (as the
/// rows come in a single process, after the gather over ranks) and, with `--json`, prints them.
fn grid_rows(cli: &Cli, ranks: &Ranks) -> Vec<Row> {
    let root = ranks.is_root();
    let rows_path = cli.out.join("rows.jsonl");
    let mut rows_file = root.then(|| {
        std::fs::create_dir_all(&cli.out).unwrap_or_else(|e| fail(e));
        std::fs::File::create(&rows_path)
            .unwrap_or_else(|e| fail(format!("{}: {e}", rows_path.display())))
    });
    let mut record = |r: &Row| {
        let line = serde_json::to_string(r).expect("a row serialises");
        if let Some(f) = rows_file.as_mut()
            && let Err(e) = writeln!(f, "{line}")
        {
            eprintln!("warning: {}: {e}", rows_path.display());
        }
        if root && cli.json {
            println!("{line}");
        }
    };
    // Every rank runs the reference: each row is measured against its snapshots.
    let (reference_row, reference) = reference_run(cli.max_order).unwrap_or_else(|e| fail(e));
    if let Some(f) = &reference.failure {
        fail(format!("the FE reference failed: {f}"));
    }
    if root && !cli.json {
        progress(ranks, &reference_row);
    }
    record(&reference_row);
    let specs = grid(cli.only, cli.quick);
    let serial = ranks.size() == 1;
    let results = ranks.map(specs.len(), |k| {
        let r = grid_row(&specs[k], cli.max_order, &reference.snapshots).map_err(|e| e.to_string());
        if let Ok(r) = &r {
            if !cli.json {
                progress(ranks, r);
            }
            if serial {
                record(r);
            }
        }
        r
    });
    let mut rows = vec![reference_row];
    for (k, r) in results.into_iter().enumerate() {
        let r = r.unwrap_or_else(|e| fail(format!("grid entry {k} ({:?}): {e}", specs[k])));
        if !serial {
            record(&r);
        }
        rows.push(r);
    }
    rows
}
