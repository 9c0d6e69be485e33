//! The grid of the speed/accuracy study (the `shear_band_study` example): what each entry runs
//! ([`Spec`]), its row of measurements ([`Row`]), and the one function that turns an entry into
//! its row ([`grid_row`]), used alike by the single-process and the distributed study
//! ([`super::ranks::Ranks`]) so that the two cannot drift.
//!
//! Every run is deterministic (the integrator and the operators do not depend on the thread
//! count), so a row depends only on its entry: the same table whatever the ranks, except the
//! wall time, which is measured.

use super::{eta0, eta_times_us, ETA_FINE_FROM_US, ETA_T_END_US};
use crate::layout::{paper_layout, refined};
use crate::measure::Snapshot;
use crate::model::{ElasticPair, Scheme};
use crate::run::{run, RunConfig, RunSummary};
use crate::ShearBandError;
use serde::{Deserialize, Serialize};

/// One row of the grid: the entry, and what its run measured.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Row {
    /// `"grid"`.
    pub kind: String,
    /// `msph` or `fe`.
    pub method: String,
    /// MSPH particles or FE nodes at an MSPH layout (`None` for the Eq. 3.23 meshes).
    pub particles: Option<usize>,
    /// The Eq. 3.23 mesh parameter (FE only).
    pub p: Option<f64>,
    /// The MSPH kernel.
    pub kernel: Option<String>,
    /// The MSPH smoothing length over the spacing (of the scheme's operators: with the
    /// staggered scheme its own `c`).
    pub h_factor: Option<f64>,
    /// The MSPH elastic pair (`ElasticPair` in lower case; `None` for FE).
    pub elastic_pair: Option<String>,
    /// The MSPH scheme after the collapse ([`Scheme::name`]; `None` for FE and for rows
    /// written before the grid had the column).
    #[serde(default)]
    pub scheme: Option<String>,
    /// `rtol = atol` of the integrator.
    pub rtol: f64,
    /// The band's onset, us.
    pub t_asb_us: Option<f64>,
    /// `eta_0` of Eq. 3.24 over 0-61 us against the reference.
    pub eta0: Option<f64>,
    /// Where that supremum is reached: time (us) ...
    pub eta0_t_us: Option<f64>,
    /// ... and point.
    pub eta0_y: Option<f64>,
    /// `eta_0` over 0-60 us (before the band).
    pub eta0_60: Option<f64>,
    /// The run's wall time, s (measured: the one column that differs between two studies).
    pub wall_s: f64,
    /// The unloading wave's speed.
    pub wave_speed: Option<f64>,
    /// Integrator steps.
    pub steps: usize,
    /// Right-hand side evaluations.
    pub rhs_calls: usize,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
}

/// Where an MSPH layout comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// The paper's Eq. 3.25 layout of this many particles.
    Paper(usize),
    /// The 442-particle layout refined to this many ([`refined`]).
    Refined442(usize),
}

impl Layout {
    /// Its particle positions.
    ///
    /// # Errors
    /// A particle count the layouts refuse.
    pub fn points(self) -> Result<Vec<f64>, ShearBandError> {
        match self {
            Self::Paper(n) => paper_layout(n),
            Self::Refined442(n) => paper_layout(442).and_then(|y| refined(&y, n)),
        }
    }
}

/// What a grid entry runs.
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// The finite elements on the Eq. 3.23 mesh `p`.
    Fe {
        /// The mesh parameter.
        p: f64,
        /// `rtol = atol`.
        rtol: f64,
    },
    /// The finite elements with their nodes at an MSPH layout.
    FeOn {
        /// The nodes.
        layout: Layout,
        /// `rtol = atol`.
        rtol: f64,
    },
    /// MSPH.
    Msph {
        /// The particles.
        layout: Layout,
        /// The kernel's name.
        kernel: &'static str,
        /// The smoothing length over the spacing: `h_factor` of the collocated and
        /// dissipative schemes, the staggered scheme's own `c` (its `h_factor` in `scheme` is
        /// replaced by it).
        h: f64,
        /// `rtol = atol`.
        rtol: f64,
        /// The elastic pair.
        pair: ElasticPair,
        /// The scheme after the collapse.
        scheme: Scheme,
    },
}

impl Spec {
    /// The reference of `eta_0`: FE `p = 5` at `rtol = atol = 1e-9`.
    pub const REFERENCE: Spec = Spec::Fe { p: 5.0, rtol: 1e-9 };
}

/// Which methods a grid holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Only {
    /// The finite element rows only.
    Fe,
    /// The MSPH rows only.
    Msph,
}

/// `c` at `rtol = atol = rtol`, to `T = 61 us`, sampled at [`eta_times_us`], with the largest
/// BDF order `max_order` (or its method's).
pub fn sampled(mut c: RunConfig, rtol: f64, max_order: Option<usize>) -> RunConfig {
    c.rtol = rtol;
    c.atol = rtol;
    c.t_end_us = ETA_T_END_US;
    c.snapshot_times_us = eta_times_us();
    c.max_order = max_order.unwrap_or(c.max_order);
    c
}

/// The run of a grid entry.
///
/// # Errors
/// A layout or mesh the model refuses.
pub fn config(spec: &Spec, max_order: Option<usize>) -> Result<RunConfig, ShearBandError> {
    Ok(match *spec {
        Spec::Fe { p, rtol } => sampled(RunConfig::fe(p)?, rtol, max_order),
        Spec::FeOn { layout, rtol } => {
            let mut c = RunConfig::fe(5.0)?;
            c.layout = layout.points()?;
            sampled(c, rtol, max_order)
        }
        Spec::Msph {
            layout,
            kernel,
            h,
            rtol,
            pair,
            scheme,
        } => {
            let mut c = RunConfig::paper(442)?;
            c.layout = layout.points()?;
            let d = c.discretisation_mut().expect("RunConfig::paper is MSPH");
            d.elastic_pair = pair;
            d.kernel = kernel.into();
            match scheme {
                Scheme::Staggered { strength, .. } => {
                    d.scheme = Scheme::Staggered {
                        h_factor: h,
                        strength,
                    }
                }
                other => (d.scheme, d.h_factor) = (other, h),
            }
            sampled(c, rtol, max_order)
        }
    })
}

/// The row of the run `s` of the entry `spec` (run as `c`), `eta_0` against the `reference`
/// snapshots (taken at [`eta_times_us`]).
pub fn row(spec: &Spec, c: &RunConfig, s: &RunSummary, reference: &[Snapshot]) -> Row {
    let upto = |t_max: f64| {
        let t_max = t_max.min(s.t_reached_us);
        eta0(&s.snapshots, reference, t_max).ok()
    };
    let e = upto(ETA_T_END_US);
    let (p, particles, kernel, h_factor, elastic_pair, scheme) = match spec {
        Spec::Fe { p, .. } => (Some(*p), None, None, None, None, None),
        Spec::FeOn { .. } => (None, Some(c.layout.len()), None, None, None, None),
        Spec::Msph {
            kernel,
            h,
            pair,
            scheme,
            ..
        } => (
            None,
            Some(c.layout.len()),
            Some(kernel.to_string()),
            Some(*h),
            Some(pair_name(*pair).to_string()),
            Some(scheme.name().to_string()),
        ),
    };
    Row {
        kind: "grid".into(),
        method: c.method.name().into(),
        particles,
        p,
        kernel,
        h_factor,
        elastic_pair,
        scheme,
        rtol: c.rtol,
        t_asb_us: s.t_asb_us,
        eta0: e.map(|e| e.eta0),
        eta0_t_us: e.map(|e| e.t_us),
        eta0_y: e.map(|e| e.y),
        eta0_60: upto(ETA_FINE_FROM_US).map(|e| e.eta0),
        wall_s: s.wall_s,
        wave_speed: s.wave_speed.as_ref().map(|w| w.speed),
        steps: s.work.steps,
        rhs_calls: s.work.rhs_calls,
        failure: s.failure.clone(),
    }
}

/// Runs the entry `spec` and measures its row against the `reference` snapshots: the job of one
/// rank in the distributed study, and of the single-process loop.
///
/// # Errors
/// The entry's configuration or run refused (not a failure of the integrator during the run,
/// which the row records).
pub fn grid_row(
    spec: &Spec,
    max_order: Option<usize>,
    reference: &[Snapshot],
) -> Result<Row, ShearBandError> {
    let c = config(spec, max_order)?;
    let s = run(&c, &mut |_| {})?;
    Ok(row(spec, &c, &s, reference))
}

/// The reference run ([`Spec::REFERENCE`]) and its row (against itself). A failure of the
/// integrator during the run is in the summary's `failure`: check it, there is nothing to
/// measure the grid against then.
///
/// # Errors
/// As [`grid_row`].
pub fn reference_run(max_order: Option<usize>) -> Result<(Row, RunSummary), ShearBandError> {
    let c = config(&Spec::REFERENCE, max_order)?;
    let s = run(&c, &mut |_| {})?;
    Ok((row(&Spec::REFERENCE, &c, &s, &s.snapshots), s))
}

/// The entries of the study's grid (one factor at a time around the paper's 442-particle run;
/// the example's module docs): `quick` gives FE `p = 3, 4, 5` and MSPH 198 only.
pub fn grid(only: Option<Only>, quick: bool) -> Vec<Spec> {
    let mut g = Vec::new();
    let rtols = [1e-4, 1e-5, 1e-6, 1e-8, 1e-9];
    if only != Some(Only::Msph) {
        for p in [3.0, 4.0, 5.0] {
            g.push(Spec::Fe { p, rtol: 1e-7 });
        }
        if !quick {
            for rtol in rtols {
                g.push(Spec::Fe { p: 5.0, rtol });
            }
            // The meshes compared at the reference's tolerance: eta_0 of p = 3, 4 at 1e-7 is
            // mostly the tolerance's (p = 5 at 1e-8 is as far from the reference).
            for p in [3.0, 4.0] {
                g.push(Spec::Fe { p, rtol: 1e-9 });
            }
            // Nodes at the 442 layout and its refinements: where FE and MSPH converge to
            // together, and how far the p = 5 mesh is from it.
            for n in [442, 1000, 2000] {
                let layout = if n == 442 {
                    Layout::Paper(442)
                } else {
                    Layout::Refined442(n)
                };
                g.push(Spec::FeOn { layout, rtol: 1e-7 });
            }
        }
    }
    if only != Some(Only::Fe) {
        msph_entries(&mut g, quick, &rtols);
    }
    g
}

/// The MSPH rows: one factor at a time around the 442 run (layouts, kernels, `h`, rtol, pair)
/// with the dissipative scheme, the default before the staggered one, whose `h_factor` these
/// rows vary; then the staggered scheme (the default) on every layout of the first rows.
fn msph_entries(g: &mut Vec<Spec>, quick: bool, rtols: &[f64]) {
    let msph = |layout, kernel, h, rtol| Spec::Msph {
        layout,
        kernel,
        h,
        rtol,
        pair: ElasticPair::AdjointConsistent,
        scheme: Scheme::dissipative(),
    };
    let staggered = |layout| Spec::Msph {
        layout,
        kernel: "gaussian",
        h: crate::scheme::STAGGERED_H_FACTOR,
        rtol: 1e-7,
        pair: ElasticPair::AdjointConsistent,
        scheme: Scheme::staggered(),
    };
    if quick {
        g.push(msph(Layout::Paper(198), "gaussian", 1.5, 1e-7));
        g.push(staggered(Layout::Paper(198)));
        return;
    }
    for n in [198, 267, 354, 442] {
        g.push(msph(Layout::Paper(n), "gaussian", 1.5, 1e-7));
    }
    for n in [198, 267, 354, 442] {
        g.push(staggered(Layout::Paper(n)));
    }
    for kernel in ["exponential", "quartic"] {
        g.push(msph(Layout::Paper(442), kernel, 1.5, 1e-7));
    }
    for h in [1.0, 2.0] {
        g.push(msph(Layout::Paper(442), "gaussian", h, 1e-7));
    }
    for &rtol in rtols {
        g.push(msph(Layout::Paper(442), "gaussian", 1.5, rtol));
    }
    // The costliest last.
    // The exactly skew-adjoint pair, stable with every kernel (the default pair is not
    // with the exponential kernel: tests/shear_band/spectrum.rs).
    for kernel in ["gaussian", "exponential", "quartic"] {
        g.push(Spec::Msph {
            layout: Layout::Paper(442),
            kernel,
            h: 1.5,
            rtol: 1e-7,
            pair: ElasticPair::Adjoint,
            scheme: Scheme::dissipative(),
        });
    }
    for n in [1000, 2000] {
        g.push(msph(Layout::Refined442(n), "gaussian", 1.5, 1e-7));
        g.push(staggered(Layout::Refined442(n)));
    }
}

/// The elastic pair's name in the table.
pub fn pair_name(p: ElasticPair) -> &'static str {
    match p {
        ElasticPair::Msph => "msph",
        ElasticPair::Adjoint => "adjoint",
        ElasticPair::AdjointConsistent => "adjoint-consistent",
    }
}

/// `x` to `p` decimals, `-` for `None`.
pub fn opt(x: Option<f64>, p: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.p$}"))
}

/// `x` in scientific notation to 3 decimals, `-` for `None`.
pub fn sci(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3e}"))
}

/// The grid as a markdown table, one line per row, the header first.
pub fn grid_table(rows: &[Row]) -> Vec<String> {
    let mut out = vec![
        "| method | particles / p | kernel | h/Delta | elastic pair | scheme | rtol | t_ASB (us) | eta_0 (0-61 us) | at t (us), y | eta_0 (0-60 us) | wave speed | wall (s) | steps | rhs calls | failure |".to_string(),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|".to_string(),
    ];
    for r in rows {
        let size = match (r.particles, r.p) {
            (Some(n), _) if r.method == "fe" => format!("{n} nodes"),
            (Some(n), _) => n.to_string(),
            (_, Some(p)) => format!("p = {p}"),
            _ => "-".into(),
        };
        out.push(format!(
            "| {} | {} | {} | {} | {} | {} | {:.0e} | {} | {} | {}, {} | {} | {} | {:.2} | {} | {} | {} |",
            r.method,
            size,
            r.kernel.as_deref().unwrap_or("-"),
            opt(r.h_factor, 1),
            r.elastic_pair.as_deref().unwrap_or("-"),
            r.scheme.as_deref().unwrap_or("-"),
            r.rtol,
            opt(r.t_asb_us, 4),
            sci(r.eta0),
            opt(r.eta0_t_us, 2),
            opt(r.eta0_y, 5),
            sci(r.eta0_60),
            opt(r.wave_speed, 0),
            r.wall_s,
            r.steps,
            r.rhs_calls,
            r.failure.as_deref().unwrap_or("")
        ));
    }
    out
}
