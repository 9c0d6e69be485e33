//! The plots of `eta0` and `eta0_60` against the wall time with the Pareto front.

use super::*;

/// Registers the committed DejaVu Sans as "sans-serif" (no system fonts needed). A font that
/// parses cannot fail to register; a failure only costs the labels.
pub(crate) fn register_font() {
    let _ = figures::register_font();
}

/// The legend of the study's plots, at `position`.
pub(crate) fn legend<'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, CT>,
    position: SeriesLabelPosition,
) -> Result<(), Box<dyn std::error::Error>> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

/// A tick label on a log axis: three significant digits at most.
pub(crate) fn tick(v: f64) -> String {
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            if e == "0" {
                m.to_string()
            } else {
                format!("{m}e{e}")
            }
        }
        None => s,
    }
}

/// Both plots: `eta0_vs_wall.png` (0-61 us) and `eta0_60_vs_wall.png` (0-60 us).
pub(crate) fn plots(dir: &Path, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    plot(
        &dir.join("eta0_vs_wall.png"),
        rows,
        "eta_0 (Eq. 3.24, 0-61 us) against wall time",
        &|r| r.eta0,
    )?;
    plot(
        &dir.join("eta0_60_vs_wall.png"),
        rows,
        "eta_0 over 0-60 us (before the band) against wall time",
        &|r| r.eta0_60,
    )
}

pub(crate) fn plot(
    path: &Path,
    rows: &[Row],
    title: &str,
    value: &dyn Fn(&Row) -> Option<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let pts: Vec<(f64, f64, &Row)> = rows
        .iter()
        .filter_map(|r| value(r).filter(|&e| e > 0.0).map(|e| (r.wall_s, e, r)))
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, _) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 2.0..y1 * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("eta_0")
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    type Group<'a> = (&'a str, RGBColor, &'a dyn Fn(&Row) -> bool);
    let adjoint = |r: &Row| r.elastic_pair.as_deref() == Some("adjoint");
    let staggered = |r: &Row| r.scheme.as_deref() == Some("staggered");
    let groups: [Group; 7] = [
        ("FE", BLUE, &|r| r.method == "fe"),
        ("MSPH gaussian h=1.5", RED, &|r| {
            r.method == "msph"
                && !adjoint(r)
                && !staggered(r)
                && r.kernel.as_deref() == Some("gaussian")
                && r.h_factor == Some(1.5)
        }),
        ("MSPH exponential", GREEN, &|r| {
            !adjoint(r) && r.kernel.as_deref() == Some("exponential")
        }),
        ("MSPH quartic", MAGENTA, &|r| {
            !adjoint(r) && r.kernel.as_deref() == Some("quartic")
        }),
        ("MSPH h=1.0, 2.0", BLACK, &|r| {
            r.method == "msph" && !staggered(r) && r.h_factor != Some(1.5)
        }),
        ("MSPH adjoint pair (3 kernels)", CYAN, &adjoint),
        (
            "MSPH staggered (layouts)",
            RGBColor(230, 140, 0),
            &staggered,
        ),
    ];
    for (label, color, pick) in groups {
        let sel: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| pick(p.2))
            .map(|p| (p.0, p.1))
            .collect();
        if sel.is_empty() {
            continue;
        }
        chart
            .draw_series(sel.iter().map(|&p| Circle::new(p, 5, color.filled())))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
    }
    // The Pareto front: the rows no other row beats in both wall time and eta_0.
    let mut front: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    front.retain(|p| {
        let keep = p.1 < best;
        best = best.min(p.1);
        keep
    });
    chart
        .draw_series(LineSeries::new(front, BLACK.stroke_width(1)))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}

pub(crate) fn plot_from(cli: &Cli) {
    let mut rows = Vec::new();
    for path in &cli.plot_from {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let r: Row = serde_json::from_str(line)
                .unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
            rows.push(r);
        }
    }
    std::fs::create_dir_all(&cli.out).unwrap_or_else(|e| fail(e));
    plots(&cli.out, &rows).unwrap_or_else(|e| fail(e));
}
