//! What the demo's figures show, without drawing them: for each figure its panels, each with
//! its curves in physical units and its axis ranges, and the shared legend of the snapshot
//! times. Kept free of the drawing library so that the shear band tests can mount it
//! (`#[path]`) and check that every value drawn lies inside its axes.
//!
//! The ranges fit the data: `x` spans the data (or a zoom window, see [`band_extent`]), `y`
//! spans every value inside the `x` window with a margin of [`PAD`]; [`clip`] then cuts each
//! curve to the window, so that nothing is drawn outside the axes.

use shear_band::measure::Snapshot;
use shear_band::run::RunSummary;
use shear_band::units::Scales;

/// The margin added on each side of a fitted value range, as a fraction of the range.
pub const PAD: f64 = 0.04;

/// One curve: its label, its place on the colour map (0 to 1) and its points.
#[derive(Clone, Debug)]
pub struct Curve {
    /// The legend entry.
    pub label: String,
    /// Position on the colour map, 0 (first time) to 1 (last).
    pub shade: f64,
    /// The points `(x, y)`, in the axes' units.
    pub points: Vec<(f64, f64)>,
}

/// One panel: its title, axis labels with units, ranges and curves.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title.
    pub title: String,
    /// The `x` axis label, with its unit.
    pub x_label: String,
    /// The `y` axis label, with its unit.
    pub y_label: String,
    /// The `x` range.
    pub x: (f64, f64),
    /// The `y` range.
    pub y: (f64, f64),
    /// The curves.
    pub curves: Vec<Curve>,
    /// Whether each point inside the axes is also marked (a curve's samples: the particles).
    pub markers: bool,
}

/// One PNG: its file name, size, layout of panels and the legend shared by its panels.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The file name.
    pub file: &'static str,
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// Rows and columns of panels.
    pub grid: (usize, usize),
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// The legend beside the panels (empty: none), `(label, shade)`.
    pub legend: Vec<(String, f64)>,
}

/// The smallest and largest of the finite values `values`; a flat set gets a unit range
/// around its value, an empty one `(0, 1)`.
pub fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi <= lo {
        (lo - 0.5, lo + 0.5)
    } else {
        (lo, hi)
    }
}

/// [`span`] with [`PAD`] of the range added on each side.
pub fn fit(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = span(values);
    let pad = PAD * (hi - lo);
    (lo - pad, hi + pad)
}

impl Panel {
    /// A panel whose `x` range spans the data (or `x_window` if given) and whose `y` range
    /// fits every value drawn inside it (where a curve leaves the window, its value on the
    /// border).
    pub fn new(
        title: &str,
        x_label: &str,
        y_label: &str,
        curves: Vec<Curve>,
        x_window: Option<(f64, f64)>,
    ) -> Self {
        let all = || curves.iter().flat_map(|c| c.points.iter());
        let x = x_window.unwrap_or_else(|| span(all().map(|p| p.0)));
        // Every value drawn inside the x window, the crossings of its borders included.
        let everything = (f64::NEG_INFINITY, f64::INFINITY);
        let visible: Vec<(f64, f64)> = curves
            .iter()
            .flat_map(|c| clip(&c.points, x, everything))
            .flatten()
            .collect();
        let y = fit(visible.iter().map(|p| p.1));
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            y,
            curves,
            markers: false,
        }
    }

    /// The same with every sample inside the axes marked.
    pub fn with_markers(self) -> Self {
        Self {
            markers: true,
            ..self
        }
    }
}

/// The polyline `points` cut to the rectangle `x` by `y`: the pieces inside it, each segment
/// that crosses the border ending on it (Liang-Barsky).
pub fn clip(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    if points.len() == 1 && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x.0),
            (dx, x.1 - a.0),
            (-dy, a.1 - y.0),
            (dy, y.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        // The ends, held inside the rectangle against round-off.
        let at = |t: f64| {
            (
                (a.0 + t * dx).clamp(x.0, x.1),
                (a.1 + t * dy).clamp(y.0, y.1),
            )
        };
        let (p0, p1) = (at(t0), at(t1));
        if current.last() != Some(&p0) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            current.push(p0);
        }
        current.push(p1);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

/// The zoom window of a localised field: the largest `x` at which some curve still rises
/// above its value at the far end of the data by more than `fraction` of the largest such rise
/// of all curves, times `factor`, and at least `min_x`. The band's profiles of `psi`, the
/// plastic strain and its rate are a few micrometres wide or less against a slab of 2580:
/// plotted over the slab they occupy one pixel column.
pub fn band_extent(curves: &[Curve], fraction: f64, factor: f64, min_x: f64) -> f64 {
    fn rise(c: &Curve) -> impl Iterator<Item = (f64, f64)> + '_ {
        let far = c.points.last().map_or(0.0, |p| p.1);
        c.points.iter().map(move |p| (p.0, p.1 - far))
    }
    let peak = curves
        .iter()
        .flat_map(rise)
        .map(|p| p.1)
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    let extent = curves
        .iter()
        .flat_map(rise)
        .filter(|p| p.1 > fraction * peak)
        .map(|p| p.0)
        .fold(0.0, f64::max);
    (factor * extent).max(min_x)
}

/// The shade of the `k`-th of `n` times: evenly spread over the colour map.
fn shade(k: usize, n: usize) -> f64 {
    if n <= 1 {
        0.0
    } else {
        k as f64 / (n - 1) as f64
    }
}

/// Where a field of a snapshot sits: the particles, or the velocity's own positions (the
/// staggered scheme's velocity points).
#[derive(Clone, Copy)]
enum At {
    Particles,
    Velocity,
}

fn profiles(
    snaps: &[&Snapshot],
    scales: &Scales,
    y_max: f64,
    at: At,
    field: impl Fn(&Snapshot, usize) -> f64,
) -> Vec<Curve> {
    snaps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let y = match at {
                At::Particles => &s.y,
                At::Velocity => &s.y_v,
            };
            Curve {
                label: format!("{:.1} us", s.t_us()),
                shade: shade(k, snaps.len()),
                points: (0..y.len())
                    .filter(|&i| y[i] <= y_max)
                    .map(|i| (y[i] * scales.um_per_y(), field(s, i)))
                    .collect(),
            }
        })
        .collect()
}

/// The history of column `col` times `scale` over `from <= t <= to` (us; the ends with a
/// relative slack of 1e-12: the history's times and the window's ends are sums of intervals,
/// equal only to round-off).
fn history(s: &RunSummary, col: usize, scale: f64, from: f64, to: f64) -> Vec<Curve> {
    let slack = 1e-12 * to.abs().max(from.abs());
    vec![Curve {
        label: String::new(),
        shade: 0.0,
        points: s
            .history
            .iter()
            .filter(|r| r[0] >= from - slack && r[0] <= to + slack)
            .map(|r| (r[0], scale * r[col]))
            .collect(),
    }]
}

fn legend(curves: &[Curve]) -> Vec<(String, f64)> {
    curves.iter().map(|c| (c.label.clone(), c.shade)).collect()
}

/// Micrometres over which Fig. 6's velocity, stress and temperature are drawn (a little more
/// than the band's thermal width, about 13 um at 442 particles).
pub const BAND_WINDOW_UM: f64 = 30.0;

/// The snapshots the late figures show: the last 11 (the paper's every 0.1 us from 60.5 to
/// 61.5 us).
const LATE: usize = 11;

/// The figures of a run: Figs. 2(b), 2(c-d), 3(a), 3(b) and 6 of the paper, in the run's
/// physical units ([`RunSummary::scales`]). The late figures show the last [`LATE`]
/// snapshots; the early ones the snapshots before those, and the first and fourth late ones
/// (for the paper's run: 0, 20, 40, 60.5 and 60.8 us); the zoomed histories run from 0.1 us
/// before the first late snapshot to 0.6 us after it.
pub fn figures(s: &RunSummary) -> Vec<Figure> {
    let sc = s.scales;
    let first_late = s.snapshots.len().saturating_sub(LATE);
    let late: Vec<&Snapshot> = s.snapshots[first_late..].iter().collect();
    let early: Vec<&Snapshot> = s
        .snapshots
        .iter()
        .enumerate()
        .filter(|&(k, _)| k <= first_late || k == first_late + 3)
        .map(|(_, x)| x)
        .collect();
    let t0 = late.first().map_or(0.0, |x| x.t_us());
    let zoom = (t0 - 0.1, t0 + 0.6);
    let t_end = s.history.last().map_or(0.0, |r| r[0]);
    let y_um = "y (um)";
    let s_k0 = "s / k0 (shear stress over the yield stress)";
    let theta_c = "temperature rise (C)";
    let v_ms = "v (m/s)";
    let two = |file, left: Panel, right: Panel, legend| Figure {
        file,
        size: (1500, 560),
        grid: (1, 2),
        panels: vec![left, right],
        legend,
    };
    let stress_c = profiles(&late, &sc, 1.0, At::Particles, |x, i| x.s[i]);
    let velocity_d = profiles(&late, &sc, 1.0, At::Velocity, |x, i| {
        x.v[i] * sc.velocity_m_s()
    });
    let late_legend = legend(&stress_c);
    let theta_early = profiles(&early, &sc, 1.0, At::Particles, |x, i| {
        x.theta[i] * sc.k_per_theta()
    });
    let theta_near = profiles(&early, &sc, 0.01, At::Particles, |x, i| {
        x.theta[i] * sc.k_per_theta()
    });
    let zoom_title = format!("{:.1} to {:.1} us", zoom.0, zoom.1);
    let near_title = format!("near y = 0 (y < {:.1} um)", 0.01 * sc.um_per_y());
    let early_legend = legend(&theta_early);
    let mut out = vec![
        two(
            "fig2b_stress_history.png",
            Panel::new(
                "Fig. 2(b): shear stress at y = 0",
                "t (us)",
                s_k0,
                history(s, 1, 1.0, 0.0, t_end),
                None,
            ),
            Panel::new(
                &zoom_title,
                "t (us)",
                s_k0,
                history(s, 1, 1.0, zoom.0, zoom.1),
                Some(zoom),
            ),
            Vec::new(),
        ),
        two(
            "fig2cd_stress_velocity_profiles.png",
            Panel::new(
                "Fig. 2(c): shear stress, every 0.1 us from 60.5 us",
                y_um,
                s_k0,
                stress_c,
                None,
            ),
            Panel::new("Fig. 2(d): particle velocity", y_um, v_ms, velocity_d, None),
            late_legend.clone(),
        ),
        two(
            "fig3a_temperature_profiles.png",
            Panel::new(
                "Fig. 3(a): temperature rise",
                y_um,
                theta_c,
                theta_early,
                None,
            ),
            Panel::new(&near_title, y_um, theta_c, theta_near, None),
            early_legend,
        ),
        two(
            "fig3b_temperature_history.png",
            Panel::new(
                "Fig. 3(b): temperature rise at y = 0",
                "t (us)",
                theta_c,
                history(s, 2, sc.k_per_theta(), 0.0, t_end),
                None,
            ),
            Panel::new(
                &zoom_title,
                "t (us)",
                theta_c,
                history(s, 2, sc.k_per_theta(), zoom.0, zoom.1),
                Some(zoom),
            ),
            Vec::new(),
        ),
    ];
    out.push(fig6(&late, &sc, late_legend));
    out
}

/// How far a panel of Fig. 6 reaches from the band centre.
#[derive(Clone, Copy)]
enum Zoom {
    /// [`band_extent`] of its own curves.
    Own,
    /// The plastic strain's [`band_extent`]: the velocity's jump lies inside the plastic zone,
    /// and over [`BAND_WINDOW_UM`] it is one pixel column.
    Plastic,
    /// [`BAND_WINDOW_UM`].
    Window,
}

/// The zoom window of a localised field's `curves` ([`band_extent`]: 2 % of the peak rise,
/// times 1.5, at least 20 spacings of the first two points), at most [`BAND_WINDOW_UM`].
fn own_extent(curves: &[Curve]) -> f64 {
    let spacing = curves
        .first()
        .and_then(|c| Some(c.points.get(1)?.0 - c.points.first()?.0))
        .unwrap_or(0.0);
    band_extent(curves, 0.02, 1.5, 20.0 * spacing).min(BAND_WINDOW_UM)
}

/// Fig. 6: the fields near the band at the 11 times from 60.5 us: stress and temperature over
/// [`BAND_WINDOW_UM`], `psi`, the plastic strain rate and the plastic strain zoomed to their
/// own width ([`own_extent`]) with a dot at every particle (so that the figure shows how many
/// of them resolve the band's centre), the velocity to the plastic strain's.
fn fig6(late: &[&Snapshot], sc: &Scales, legend: Vec<(String, f64)>) -> Figure {
    let window = BAND_WINDOW_UM / sc.um_per_y();
    type Field = fn(&Snapshot, usize, &Scales) -> f64;
    let plastic = own_extent(&profiles(late, sc, window, At::Particles, |x, i| {
        x.gamma_p[i]
    }));
    // (title, axis, field, how far it is drawn, where it sits)
    let fields: [(&str, &str, Field, Zoom, At); 6] = [
        (
            "(a) particle velocity",
            "v (m/s)",
            |x, i, sc| x.v[i] * sc.velocity_m_s(),
            Zoom::Plastic,
            At::Velocity,
        ),
        (
            "(b) work-hardening parameter",
            "psi",
            |x, i, _| x.psi[i],
            Zoom::Own,
            At::Particles,
        ),
        (
            "(c) plastic strain rate",
            "plastic strain rate (1/s)",
            |x, i, sc| sc.per_s(x.plastic_rate[i]),
            Zoom::Own,
            At::Particles,
        ),
        (
            "(d) plastic strain",
            "gamma_p",
            |x, i, _| x.gamma_p[i],
            Zoom::Own,
            At::Particles,
        ),
        (
            "(e) shear stress",
            "s / k0",
            |x, i, _| x.s[i],
            Zoom::Window,
            At::Particles,
        ),
        (
            "(f) temperature rise",
            "theta (C)",
            |x, i, sc| x.theta[i] * sc.k_per_theta(),
            Zoom::Window,
            At::Particles,
        ),
    ];
    let panels = fields
        .into_iter()
        .map(|(title, y_label, f, zoom, at)| {
            let curves = profiles(late, sc, window, at, |x, i| f(x, i, sc));
            let x_max = match zoom {
                Zoom::Own => own_extent(&curves),
                Zoom::Plastic => plastic,
                Zoom::Window => BAND_WINDOW_UM,
            };
            let title = format!("{title}, y < {x_max:.2} um");
            let panel = Panel::new(&title, "y (um)", y_label, curves, Some((0.0, x_max)));
            // A field zoomed to its own width shows its particles: how many resolve the band.
            match zoom {
                Zoom::Own => panel.with_markers(),
                _ => panel,
            }
        })
        .collect();
    Figure {
        file: "fig6_band.png",
        size: (1600, 1000),
        grid: (2, 3),
        panels,
        legend,
    }
}
