//! `t_ASB` against the nominal strain rate (a sweep the paper does not have) and against the
//! amplitude of the initial temperature perturbation, from a scene (default the paper's
//! 442-particle run, `scenes/paper-442.toml`). Each point is that scene with one key changed,
//! run until 0.1 us after the onset (`output.stop_at_onset`), without snapshots; the table is
//! printed as markdown and written with a PNG plot into `--out`.
//!
//! ```text
//! cargo run --release -p shear-band --example shear_band_sweeps -- --sweep strain-rate
//! cargo run --release -p shear-band --example shear_band_sweeps -- --sweep amplitude
//! ```
//!
//! At another strain rate the run's time marks (history intervals, the arming of the onset
//! events) are kept at the same nominal strain (scene module docs); the table gives `t_ASB`
//! in microseconds and as the nominal strain `g0 t_ASB`.

use clap::{Parser, ValueEnum};
use plotters::prelude::*;
use shear_band::run::run;
use shear_band::scene::Scene;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Sweep {
    /// `loading.strain_rate_per_s`.
    StrainRate,
    /// `initial.perturbation_amplitude_k`.
    Amplitude,
}

#[derive(Parser, Debug)]
#[command(about = "t_ASB against the strain rate or the perturbation amplitude")]
struct Args {
    /// Which key to sweep.
    #[arg(long, value_enum)]
    sweep: Sweep,
    /// The values (default: 250 to 4000 1/s by factors of sqrt 2; 0.56 to 35.84 K by factors
    /// of 2 around the paper's 8.96 K).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    values: Option<Vec<f64>>,
    /// The base scene.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/paper-442.toml"))]
    scene: PathBuf,
    /// Where the CSV table and the plot go.
    #[arg(long, default_value = "out/shear_band_sweeps")]
    out: PathBuf,
}

struct Point {
    value: f64,
    t_asb_us: Option<f64>,
    strain: Option<f64>,
    steps: usize,
    wall_s: f64,
    failure: Option<String>,
}

fn point(base: &Scene, sweep: Sweep, value: f64) -> Result<Point, Box<dyn std::error::Error>> {
    let mut scene = base.clone();
    let rate = base.loading.strain_rate_per_s.unwrap_or(500.0);
    let rate = match sweep {
        Sweep::StrainRate => {
            scene.loading.strain_rate_per_s = Some(value);
            value
        }
        Sweep::Amplitude => {
            scene.initial.perturbation_amplitude_k = Some(value);
            rate
        }
    };
    // Long enough for the weakest perturbation: 1.5 nominal strain... capped by the onset stop.
    scene.loading.t_end_us = Some(0.3 / rate * 1e6);
    scene.output.stop_at_onset = Some(true);
    scene.output.snapshot_times_us = Some(Vec::new());
    scene.output.out = None;
    scene.output.plots = Some(false);
    let (resolved, problem) = scene.resolve()?;
    let mut config = resolved.run_config(&problem)?;
    config.out_dir = None;
    let s = run(&config, &mut |_| {})?;
    Ok(Point {
        value,
        t_asb_us: s.t_asb_us,
        strain: s.t_asb_us.map(|t| t * 1e-6 * rate),
        steps: s.work.steps,
        wall_s: s.wall_s,
        failure: s.failure,
    })
}

fn plot(
    path: &Path,
    sweep: Sweep,
    points: &[Point],
    paper: f64,
    label: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let _ = figures::register_font();
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|p| Some((p.value, p.t_asb_us?)))
        .collect();
    let (x0, x1) = xy.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (y0, y1) = xy.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let root = BitMapBackend::new(path, (900, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, x_label) = match sweep {
        Sweep::StrainRate => (
            "t_ASB against the nominal strain rate (442 particles)",
            "nominal strain rate (1/s)",
        ),
        Sweep::Amplitude => (
            "t_ASB against the amplitude of the temperature perturbation (442 particles)",
            "perturbation amplitude (K)",
        ),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0 / 1.2..x1 * 1.2).log_scale(),
            (y0 / 1.2..y1 * 1.2).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("t_ASB (us)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let blue = RGBColor(44, 114, 142);
    chart.draw_series(LineSeries::new(xy.iter().copied(), blue.stroke_width(2)))?;
    chart
        .draw_series(xy.iter().map(|&p| Circle::new(p, 5, blue.filled())))?
        .label(label)
        .legend(move |(x, y)| Circle::new((x + 10, y), 5, blue.filled()));
    // The base scene's point (the sweep's value nearest the paper's).
    let at_paper = xy
        .iter()
        .copied()
        .min_by(|a, b| (a.0 - paper).abs().total_cmp(&(b.0 - paper).abs()))
        .filter(|p| (p.0 / paper - 1.0).abs() < 1e-3);
    if let Some(p) = at_paper {
        chart
            .draw_series(std::iter::once(Cross::new(p, 9, BLACK.stroke_width(2))))?
            .label("the paper's scene (500 1/s, 8.96 K)")
            .legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let text = std::fs::read_to_string(&args.scene)?;
    let base = Scene::from_toml(&text, &args.scene.display().to_string())?;
    let values = args.values.clone().unwrap_or_else(|| match args.sweep {
        Sweep::StrainRate => (0..9).map(|k| 250.0 * 2f64.powf(0.5 * k as f64)).collect(),
        Sweep::Amplitude => (0..7).map(|k| 0.56 * 2f64.powi(k)).collect(),
    });
    std::fs::create_dir_all(&args.out)?;
    let (name, key) = match args.sweep {
        Sweep::StrainRate => ("strain_rate", "strain rate (1/s)"),
        Sweep::Amplitude => ("amplitude", "amplitude (K)"),
    };
    println!("| {key} | t_ASB (us) | g0 t_ASB | steps | wall (s) |");
    println!("|---|---|---|---|---|");
    let mut csv = format!("{name},t_asb_us,nominal_strain,steps,wall_s,failure\n");
    let mut points = Vec::new();
    for v in values {
        let p = point(&base, args.sweep, v)?;
        let f = |x: Option<f64>, d: usize| x.map_or("-".into(), |x| format!("{x:.d$}"));
        println!(
            "| {:.4} | {} | {} | {} | {:.2} |{}",
            p.value,
            f(p.t_asb_us, 4),
            f(p.strain, 5),
            p.steps,
            p.wall_s,
            p.failure
                .as_ref()
                .map_or(String::new(), |e| format!(" failed: {e}"))
        );
        csv.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p.value,
            p.t_asb_us.map_or(String::new(), |t| format!("{t:.10e}")),
            p.strain.map_or(String::new(), |t| format!("{t:.10e}")),
            p.steps,
            p.wall_s,
            p.failure.as_deref().unwrap_or("").replace(',', ";")
        ));
        points.push(p);
    }
    std::fs::write(args.out.join(format!("t_asb_vs_{name}.csv")), csv)?;
    let paper = match args.sweep {
        Sweep::StrainRate => 500.0,
        Sweep::Amplitude => 8.96,
    };
    let label = format!(
        "MSPH, {} particles, {} scheme",
        base.numerics
            .particles
            .map_or("-".into(), |n| n.to_string()),
        base.numerics
            .scheme
            .map_or("default".into(), |s| format!("{s:?}").to_lowercase())
    );
    plot(
        &args.out.join(format!("t_asb_vs_{name}.png")),
        args.sweep,
        &points,
        paper,
        &label,
    )?;
    println!("written to {}", args.out.display());
    Ok(())
}
