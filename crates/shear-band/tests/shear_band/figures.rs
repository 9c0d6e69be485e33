//! The demo's figures (its `figure` module, mounted here) on a run through the collapse of the
//! band and after it (198 particles to 61.5 us, with the odd-even oscillation behind the band
//! that once drew spikes through the titles): every value drawn lies inside its axes, nothing
//! inside a panel's `x` window is cut off by its `y` range, the zoomed panels of Fig. 6 show
//! the band over many particles, and the 11 snapshot times get distinct colours.

#[path = "../../examples/adiabatic_shear/figure.rs"]
#[allow(dead_code)]
mod figure;

use figure::{clip, figures};
use shear_band::run::{run, RunConfig};

#[test]
fn every_plotted_value_lies_inside_its_axes() {
    let c = RunConfig::paper(198).unwrap();
    let s = run(&c, &mut |_| {}).unwrap();
    assert!(s.t_asb_us.is_some() && s.failure.is_none());
    let figs = figures(&s);
    assert_eq!(figs.len(), 5);
    let everything = (f64::NEG_INFINITY, f64::INFINITY);
    for f in &figs {
        assert_eq!(f.panels.len(), f.grid.0 * f.grid.1, "{}", f.file);
        for p in &f.panels {
            let (x, y) = (p.x, p.y);
            assert!(
                x.0 < x.1 && y.0 < y.1,
                "{} {}: {x:?} {y:?}",
                f.file,
                p.title
            );
            assert!(
                p.x_label.contains('(') || p.x_label.contains('/'),
                "{}: no unit",
                p.x_label
            );
            for c in &p.curves {
                let drawn = clip(&c.points, x, y);
                for q in drawn.iter().flatten() {
                    assert!(
                        q.0 >= x.0 && q.0 <= x.1 && q.1 >= y.0 && q.1 <= y.1,
                        "{} {} {}: {q:?} outside {x:?} x {y:?}",
                        f.file,
                        p.title,
                        c.label
                    );
                }
                // The y range fits what the x window shows: clipping in y changes nothing.
                assert_eq!(
                    drawn,
                    clip(&c.points, x, everything),
                    "{} {} {}: cut by the y range",
                    f.file,
                    p.title,
                    c.label
                );
            }
        }
    }
    let fig6 = figs.iter().find(|f| f.file == "fig6_band.png").unwrap();
    assert_eq!(fig6.legend.len(), 11);
    for k in 1..fig6.legend.len() {
        assert!(fig6.legend[k].1 > fig6.legend[k - 1].1);
    }
    // Panels (b)-(d): the window holds at least 10 particles of the band, where the field
    // falls from its peak (the old full-width axis showed it in one pixel column of 400).
    for p in &fig6.panels[1..4] {
        let last = p.curves.last().unwrap();
        let inside = last.points.iter().filter(|q| q.0 <= p.x.1).count();
        assert!(inside >= 10, "{}: {inside} points", p.title);
        let peak = last.points[0].1;
        let at_edge = last.points.iter().rev().find(|q| q.0 <= p.x.1).unwrap().1;
        assert!(at_edge < 0.1 * peak, "{}: {at_edge} of {peak}", p.title);
    }
}
