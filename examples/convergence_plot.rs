//! A PNG of the convergence of the order-2 MSPH operators: interior L2 error of the value,
//! gradient and Laplacian against the particle spacing, in 2D (left) and 3D (right), on uniform
//! (solid), jittered (dashed markers) and graded (crosses) clouds, with reference slopes. The
//! text is drawn with the font of the workspace crate `figures`, so no system font library is
//! needed.
//!
//! ```text
//! cargo run --release --example convergence_plot                     # writes convergence.png
//! cargo run --release --example convergence_plot -- --output out.png --max-2d 161 --max-3d 41
//! ```

mod common;

use clap::Parser;
use common::{kinds, measure, Row, OUTPUTS};
use plotters::prelude::*;

#[derive(Parser)]
#[command(about = "Convergence plot (PNG) of the MSPH operators in 2D and 3D")]
struct Args {
    /// Print one JSON object (file written, sizes, wall time) instead of a line of text.
    #[arg(long)]
    json: bool,
    /// The PNG to write.
    #[arg(long, default_value = "convergence.png")]
    output: std::path::PathBuf,
    /// Largest number of particles per axis in 2D.
    #[arg(long, default_value_t = 81)]
    max_2d: usize,
    /// Largest number of particles per axis in 3D.
    #[arg(long, default_value_t = 33)]
    max_3d: usize,
}

const COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    tables: &[(&'static str, Vec<Row>)],
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let mut hmin = f64::INFINITY;
    let mut hmax: f64 = 0.0;
    let mut emin = f64::INFINITY;
    let mut emax: f64 = 0.0;
    for (_, rows) in tables {
        for r in rows {
            hmin = hmin.min(r.spacing);
            hmax = hmax.max(r.spacing);
            for k in 0..3 {
                let e = r.output(k).interior.l2;
                if e > 0.0 {
                    emin = emin.min(e);
                    emax = emax.max(e);
                }
            }
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (hmin * 0.8..hmax * 1.25).log_scale(),
            (emin * 0.3..emax * 3.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("spacing")
        .y_desc("interior L2 error")
        .x_labels(8)
        .y_labels(10)
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (ci, (_, rows)) in tables.iter().enumerate() {
        for (k, output) in OUTPUTS.iter().enumerate() {
            let colour = COLOURS[k];
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| (r.spacing, r.output(k).interior.l2))
                .filter(|p| p.1 > 0.0)
                .collect();
            let style = colour.stroke_width(if ci == 0 { 2 } else { 1 });
            let s = chart.draw_series(LineSeries::new(pts.clone(), style))?;
            if ci == 0 {
                s.label(output.to_string()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            match ci {
                0 => {
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
                }
                1 => {
                    chart.draw_series(
                        pts.iter()
                            .map(|&p| TriangleMarker::new(p, 4, colour.filled())),
                    )?;
                }
                _ => {
                    chart.draw_series(
                        pts.iter()
                            .map(|&p| Cross::new(p, 4, colour.stroke_width(2))),
                    )?;
                }
            }
        }
    }
    // Reference slopes 1, 2, 4 through the top right of the data.
    for (p, dash, what) in [
        (1.0, 8, "long dashes"),
        (2.0, 4, "dashes"),
        (4.0, 1, "dots"),
    ] {
        let h0 = hmax;
        let e0 = emax;
        let h1 = hmin.max(hmax * (emin / emax).powf(1.0 / p));
        let line = vec![(h0, e0), (h1, e0 * (h1 / h0).powf(p))];
        chart
            .draw_series(DashedLineSeries::new(line, dash, 4, BLACK.stroke_width(1)))?
            .label(format!("slope {p} ({what})"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run_main(Args::parse()))
}

fn run_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let t0 = std::time::Instant::now();
    figures::register_font()?;
    let s2: Vec<usize> = [11, 21, 41, 81, 161, 321]
        .into_iter()
        .filter(|&n| n <= args.max_2d)
        .collect();
    let s3: Vec<usize> = [9, 13, 17, 25, 33, 41, 49]
        .into_iter()
        .filter(|&n| n <= args.max_3d)
        .collect();
    let mut t2 = Vec::new();
    let mut t3 = Vec::new();
    for kind in kinds() {
        t2.push((
            kind.name(),
            s2.iter()
                .map(|&n| measure::<2>(n, kind))
                .collect::<msph::Result<Vec<_>>>()?,
        ));
        t3.push((
            kind.name(),
            s3.iter()
                .map(|&n| measure::<3>(n, kind))
                .collect::<msph::Result<Vec<_>>>()?,
        ));
    }
    let root = BitMapBackend::new(&args.output, (1400, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(700);
    panel(
        &left,
        "2D: circles uniform, triangles jittered, crosses graded",
        &t2,
    )?;
    panel(
        &right,
        "3D: circles uniform, triangles jittered, crosses graded",
        &t3,
    )?;
    root.present()?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"output": args.output.display().to_string(), "sizes_2d": s2,
                "sizes_3d": s3, "wall_seconds": t0.elapsed().as_secs_f64()})
        );
    } else {
        println!("wrote {}", args.output.display());
    }
    Ok(())
}
