//! The sweep of the thermal softening `a` and the fit of Eq. 3.28 (`--sweep-a`), with its plot.

use super::*;

/// The sweep's thermal softening coefficients: the paper's a = 0.1 ... 0.25 (Sec. 3.6), its
/// 0.4973, and values between and beyond.
pub(crate) const SWEEP_A: [f64; 11] = [
    0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.4973, 0.55, 0.6,
];
/// How far the sweep looks for a band, us (Eq. 3.28 puts a = 0.1 at about 990 us).
pub(crate) const SWEEP_T_END_US: f64 = 3200.0;

pub(crate) fn sweep_a(cli: &Cli, ranks: &Ranks) {
    if ranks.is_root() && !cli.json {
        println!(
            "\n## Sweep of the thermal softening a (rtol 1e-7; FE p = 5 and MSPH 442 particles; searched to {SWEEP_T_END_US} us)\n"
        );
        println!(
            "| a | FE t_ASB (us) | MSPH t_ASB (us) | Eq. 3.28 (us) | FE wall (s) | MSPH wall (s) |"
        );
        println!("|---|---|---|---|---|---|");
    }
    let paper = |a: f64| 10f64.powf(3.4 * (-1.27 * a).exp());
    // Job 2 i + k: a = SWEEP_A[i], FE (k = 0) or MSPH (k = 1).
    let runs = ranks.map(2 * SWEEP_A.len(), |j| {
        let (a, msph) = (SWEEP_A[j / 2], j % 2 == 1);
        let mut c = t_asb_config(1e-7, cli.max_order, SWEEP_T_END_US, msph);
        c.material = Parameter::A.perturbed(&c.material, a - c.material.softening.a());
        run(&c, &mut |_| {})
            .map(|s| (s.t_asb_us, s.wall_s, (s.work.steps, s.failure)))
            .map_err(|e| e.to_string())
    });
    if !ranks.is_root() {
        return;
    }
    let mut points = [Vec::new(), Vec::new()];
    for (i, a) in SWEEP_A.into_iter().enumerate() {
        let mut t = [None, None];
        let mut wall = [0.0, 0.0];
        for (k, msph) in [false, true].into_iter().enumerate() {
            let (t_asb_us, wall_s, (steps, failure)) =
                runs[2 * i + k].clone().unwrap_or_else(|e| fail(e));
            t[k] = t_asb_us;
            wall[k] = wall_s;
            if let Some(ta) = t_asb_us {
                points[k].push((a, ta));
            }
            if cli.json {
                println!(
                    "{}",
                    serde_json::json!({"kind": "sweep_a", "method": if msph { "msph" } else { "fe" },
                        "p": (!msph).then_some(5.0), "particles": msph.then_some(442),
                        "a": a, "t_asb_us": t_asb_us, "searched_to_us": SWEEP_T_END_US,
                        "wall_s": wall_s, "steps": steps, "failure": failure})
                );
            }
        }
        if !cli.json {
            println!(
                "| {a} | {} | {} | {:.1} | {:.2} | {:.2} |",
                opt(t[0], 3),
                opt(t[1], 3),
                paper(a),
                wall[0],
                wall[1]
            );
        }
    }
    for (k, name) in ["fe", "msph"].into_iter().enumerate() {
        match fit_alpha(&points[k]) {
            Some(f) if cli.json => println!(
                "{}",
                serde_json::json!({"kind": "fit", "method": name, "c1": f.c1, "c2": f.c2,
                    "rms_log10": f.rms, "paper_c1": 3.4, "paper_c2": -1.27,
                    "points": points[k].len()})
            ),
            Some(f) => println!(
                "\n{name}: fit of Eq. 3.28 over {} points: alpha = {:.4} exp({:.4} a) (paper: 3.4 exp(-1.27 a)); rms residual in log10 t = {:.2e}",
                points[k].len(),
                f.c1,
                f.c2,
                f.rms
            ),
            None => println!("\n{name}: fit of Eq. 3.28: too few points with a band"),
        }
    }
    let path = cli.out.join("t_asb_vs_a.png");
    let written = std::fs::create_dir_all(&cli.out)
        .map_err(|e| e.into())
        .and_then(|()| plot_sweep(&path, &points));
    if let Err(e) = written {
        eprintln!("warning: {} not written: {e}", path.display());
    }
}

/// Fig. 7 of the paper: `t_ASB` against `a` on a log axis, FE and MSPH points, the fit of
/// Eq. 3.28 to each and the paper's.
pub(crate) fn plot_sweep(
    path: &Path,
    points: &[Vec<(f64, f64)>; 2],
) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let all: Vec<(f64, f64)> = points.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(());
    }
    let (a0, a1) = (0.05, 0.65);
    let t_min = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let t_max = all.iter().map(|p| p.1).fold(0.0, f64::max);
    let (t_lo, t_hi) = (t_min / 1.5, t_max * 1.5);
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "t_ASB against the thermal softening a (Fig. 7, Eq. 3.28)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(a0..a1, (t_lo..t_hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("a")
        .y_desc("t_ASB (us)")
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    let curve = move |c1: f64, c2: f64| {
        (0..=120)
            .map(move |k| {
                let a = a0 + (a1 - a0) * k as f64 / 120.0;
                (a, 10f64.powf(c1 * (c2 * a).exp()))
            })
            .filter(move |p| p.1 >= t_lo && p.1 <= t_hi)
    };
    chart
        .draw_series(LineSeries::new(curve(3.4, -1.27), BLACK.stroke_width(2)))?
        .label("paper: 10^(3.4 exp(-1.27 a))")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    // FE as open circles around the MSPH dots: the two agree to 0.12 us.
    for (k, (name, color, size, fill)) in [("FE p = 5", BLUE, 8, false), ("MSPH 442", RED, 4, true)]
        .into_iter()
        .enumerate()
    {
        let pts = &points[k];
        let style = if fill {
            color.filled()
        } else {
            color.stroke_width(2)
        };
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, size, style)))?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 8, y), size.min(5), style));
        if let Some(f) = fit_alpha(pts) {
            chart
                .draw_series(LineSeries::new(curve(f.c1, f.c2), color.stroke_width(1)))?
                .label(format!("{name} fit: 10^({:.3} exp({:.3} a))", f.c1, f.c2))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}
