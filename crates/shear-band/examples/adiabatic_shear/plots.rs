//! PNG figures like the paper's Figs. 2(b-d), 3(a-b) and 6 ([`super::figure`] says what each
//! shows), drawn with plotters' bitmap backend and the DejaVu Sans font of the `figures` crate
//! (no system font libraries).
//!
//! Each curve is drawn clipped to its axes ([`clip`]) and segment by segment: a polyline drawn
//! in one piece with a stroke wider than a pixel gets mitred joins, which on the odd-even
//! oscillation behind the band (a zigzag at every particle) become spikes far outside the
//! axes. The times are told apart by the viridis colour map (perceptually uniform, readable in
//! grey), in a legend beside the panels rather than over the data.

use super::figure::{self, clip, Figure, Panel};
use plotters::coord::Shift;
use plotters::prelude::*;
use shear_band::run::RunSummary;
use std::path::Path;

type Error = Box<dyn std::error::Error>;

/// Viridis (matplotlib's default colour map, perceptually uniform) at 0, 1/8, ..., 1.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 45, 123),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (40, 174, 128),
    (94, 201, 98),
    (173, 220, 48),
    (253, 231, 37),
];

/// The colour of a shade (0 to 1) on viridis, interpolated linearly between its anchors and
/// kept off the pale yellow end, which is faint on white.
fn colour(shade: f64) -> RGBColor {
    let x = 0.88 * shade.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A tick label: plain for moderate values, scientific beyond 1e5 or below 1e-3.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0');
        s.strip_suffix('.').unwrap_or(s).to_string()
    }
}

fn panel(area: &DrawingArea<BitMapBackend, Shift>, p: &Panel) -> Result<(), Error> {
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(8)
        .y_labels(8)
        .y_label_formatter(&tick)
        .x_label_formatter(&tick)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    for c in &p.curves {
        let style = colour(c.shade).stroke_width(2);
        for piece in clip(&c.points, p.x, p.y) {
            chart.draw_series(
                piece
                    .windows(2)
                    .map(|w| PathElement::new(vec![w[0], w[1]], style)),
            )?;
        }
        if p.markers {
            let inside = |&&(x, y): &&(f64, f64)| {
                (p.x.0..=p.x.1).contains(&x) && (p.y.0..=p.y.1).contains(&y)
            };
            let dot = colour(c.shade).filled();
            chart.draw_series(
                c.points
                    .iter()
                    .filter(inside)
                    .map(|&pt| Circle::new(pt, 3, dot)),
            )?;
        }
    }
    Ok(())
}

fn legend(
    area: &DrawingArea<BitMapBackend, Shift>,
    entries: &[(String, f64)],
) -> Result<(), Error> {
    let font = ("sans-serif", 14).into_font();
    area.draw(&Text::new("t", (12, 40), font.clone()))?;
    for (k, (label, shade)) in entries.iter().enumerate() {
        let y = 70 + 24 * k as i32;
        let style = colour(*shade).stroke_width(4);
        area.draw(&PathElement::new(vec![(12, y), (42, y)], style))?;
        area.draw(&Text::new(label.as_str(), (50, y - 7), font.clone()))?;
    }
    Ok(())
}

fn draw(dir: &Path, f: &Figure) -> Result<(), Error> {
    let path = dir.join(f.file);
    let root = BitMapBackend::new(&path, f.size).into_drawing_area();
    root.fill(&WHITE)?;
    let legend_width = if f.legend.is_empty() { 0 } else { 110 };
    let (main, side) = root.split_horizontally(f.size.0 - legend_width);
    let cells = main.split_evenly(f.grid);
    for (cell, p) in cells.iter().zip(&f.panels) {
        panel(cell, p)?;
    }
    if !f.legend.is_empty() {
        legend(&side, &f.legend)?;
    }
    root.present()?;
    Ok(())
}

/// Writes every figure into `dir`.
pub fn all(dir: &Path, s: &RunSummary) -> Result<(), Error> {
    // A failure only costs the labels.
    let _ = figures::register_font();
    for f in figure::figures(s) {
        draw(dir, &f)?;
    }
    Ok(())
}
