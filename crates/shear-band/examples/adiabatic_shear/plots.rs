//! PNG figures like the paper's Figs. 2(b-d), 3(a-b) and 6, drawn with plotters' bitmap
//! backend and the DejaVu Sans font of the `figures` crate (no system font libraries).

use plotters::coord::Shift;
use plotters::prelude::*;
use shear_band::measure::Snapshot;
use shear_band::run::RunSummary;
use shear_band::units;
use std::path::Path;

type Error = Box<dyn std::error::Error>;

fn register_font() {
    // A failure only costs the labels.
    let _ = figures::register_font();
}

struct Series {
    label: String,
    points: Vec<(f64, f64)>,
}

fn range(series: &[Series], x: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in &s.points {
            let v = if x { p.0 } else { p.1 };
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        // No points (a run that ends before the panel's window): an empty unit frame, since
        // plotters cannot lay out ticks on an infinite range.
        (0.0, 1.0)
    } else if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        (lo - 0.5, lo + 0.5)
    } else {
        let pad = 0.04 * (hi - lo);
        if x {
            (lo, hi)
        } else {
            (lo - pad, hi + pad)
        }
    }
}

fn panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<(), Error> {
    let (x0, x1) = range(series, true);
    let (y0, y1) = range(series, false);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .label_style(("sans-serif", 12))
        .draw()?;
    let labelled = series.len() > 1 && series.len() <= 12;
    for (k, s) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let line = chart.draw_series(LineSeries::new(
            s.points.iter().copied(),
            color.stroke_width(2),
        ))?;
        if labelled {
            line.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 15, y)], color.stroke_width(2))
            });
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    Ok(())
}

fn profiles(
    snaps: &[&Snapshot],
    y_max: f64,
    field: impl Fn(&Snapshot, usize) -> f64,
) -> Vec<Series> {
    snaps
        .iter()
        .map(|s| Series {
            label: format!("{:.1} us", s.t_us()),
            points: (0..s.y.len())
                .filter(|&i| s.y[i] <= y_max)
                .map(|i| (s.y[i], field(s, i)))
                .collect(),
        })
        .collect()
}

fn history(s: &RunSummary, col: usize, from: f64, to: f64) -> Vec<Series> {
    vec![Series {
        label: String::new(),
        points: s
            .history
            .iter()
            .filter(|r| r[0] >= from && r[0] <= to)
            .map(|r| (r[0], r[col]))
            .collect(),
    }]
}

/// Writes every figure into `dir`.
pub fn all(dir: &Path, s: &RunSummary) -> Result<(), Error> {
    register_font();
    let late: Vec<&Snapshot> = s.snapshots.iter().filter(|x| x.t_us() >= 60.45).collect();
    let early: Vec<&Snapshot> = s
        .snapshots
        .iter()
        .filter(|x| {
            let t = x.t_us();
            [0.0, 20.0, 40.0, 60.5, 60.8]
                .iter()
                .any(|&w| (t - w).abs() < 1e-6)
        })
        .collect();
    let t_end = s.history.last().map_or(0.0, |r| r[0]);

    let two = |name: &str,
               left: (&str, &str, &str, Vec<Series>),
               right: (&str, &str, &str, Vec<Series>)|
     -> Result<(), Error> {
        let path = dir.join(name);
        let root = BitMapBackend::new(&path, (1400, 550)).into_drawing_area();
        root.fill(&WHITE)?;
        let halves = root.split_evenly((1, 2));
        panel(&halves[0], left.0, left.1, left.2, &left.3)?;
        panel(&halves[1], right.0, right.1, right.2, &right.3)?;
        root.present()?;
        Ok(())
    };
    two(
        "fig2b_stress_history.png",
        (
            "Fig. 2(b): shear stress at y = 0",
            "t (us)",
            "s",
            history(s, 1, 0.0, t_end),
        ),
        ("60.4 to 61.1 us", "t (us)", "s", history(s, 1, 60.4, 61.1)),
    )?;
    two(
        "fig2cd_stress_velocity_profiles.png",
        (
            "Fig. 2(c): shear stress, every 0.1 us from 60.5 us",
            "y",
            "s",
            profiles(&late, 1.0, |x, i| x.s[i]),
        ),
        (
            "Fig. 2(d): particle velocity",
            "y",
            "v",
            profiles(&late, 1.0, |x, i| x.v[i]),
        ),
    )?;
    two(
        "fig3a_temperature_profiles.png",
        (
            "Fig. 3(a): temperature rise",
            "y",
            "theta",
            profiles(&early, 1.0, |x, i| x.theta[i]),
        ),
        (
            "near y = 0 (y < 0.01)",
            "y",
            "theta",
            profiles(&early, 0.01, |x, i| x.theta[i]),
        ),
    )?;
    two(
        "fig3b_temperature_history.png",
        (
            "Fig. 3(b): temperature rise at y = 0",
            "t (us)",
            "theta",
            history(s, 2, 0.0, t_end),
        ),
        (
            "60.4 to 61.1 us",
            "t (us)",
            "theta",
            history(s, 2, 60.4, 61.1),
        ),
    )?;

    let path = dir.join("fig6_band.png");
    let root = BitMapBackend::new(&path, (1500, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let cells = root.split_evenly((2, 3));
    let ymax = 0.01;
    type Field = fn(&Snapshot, usize) -> f64;
    let fields: [(&str, &str, Field); 6] = [
        ("(a) particle velocity", "v", |x, i| x.v[i]),
        ("(b) work-hardening parameter", "psi", |x, i| x.psi[i]),
        ("(c) plastic strain rate", "rate", |x, i| x.plastic_rate[i]),
        ("(d) plastic strain", "gamma_p", |x, i| x.gamma_p[i]),
        ("(e) shear stress", "s", |x, i| x.s[i]),
        ("(f) temperature rise (C)", "theta C", |x, i| {
            x.theta[i] * units::C_PER_THETA
        }),
    ];
    for (cell, (title, yl, f)) in cells.iter().zip(fields) {
        panel(cell, title, "y", yl, &profiles(&late, ymax, f))?;
    }
    root.present()?;
    Ok(())
}
