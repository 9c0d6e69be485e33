//! The grid of runs: what each entry runs, its row of measurements, the markdown table.

use super::*;

/// One row of the grid.
#[derive(Serialize, Deserialize, Debug, Clone)]
pub(crate) struct Row {
    pub(crate) kind: String,
    pub(crate) method: String,
    pub(crate) particles: Option<usize>,
    pub(crate) p: Option<f64>,
    pub(crate) kernel: Option<String>,
    pub(crate) h_factor: Option<f64>,
    /// The MSPH elastic pair (`ElasticPair` in lower case; `None` for FE).
    pub(crate) elastic_pair: Option<String>,
    pub(crate) rtol: f64,
    pub(crate) t_asb_us: Option<f64>,
    pub(crate) eta0: Option<f64>,
    pub(crate) eta0_t_us: Option<f64>,
    pub(crate) eta0_y: Option<f64>,
    pub(crate) eta0_60: Option<f64>,
    pub(crate) wall_s: f64,
    pub(crate) wave_speed: Option<f64>,
    pub(crate) steps: usize,
    pub(crate) rhs_calls: usize,
    pub(crate) failure: Option<String>,
}

/// What a grid entry runs.
pub(crate) enum Spec {
    Fe {
        p: f64,
        rtol: f64,
    },
    /// The finite elements with their nodes at an MSPH layout.
    FeOn {
        layout: Layout,
        rtol: f64,
    },
    Msph {
        layout: Layout,
        kernel: &'static str,
        h: f64,
        rtol: f64,
        pair: ElasticPair,
    },
}

#[derive(Clone, Copy)]
pub(crate) enum Layout {
    Paper(usize),
    Refined442(usize),
}

impl Layout {
    fn points(self) -> Vec<f64> {
        let r = match self {
            Self::Paper(n) => paper_layout(n),
            Self::Refined442(n) => paper_layout(442).and_then(|y| refined(&y, n)),
        };
        r.unwrap_or_else(|e| fail(e))
    }
}

pub(crate) fn sampled(mut c: RunConfig, rtol: f64, max_order: Option<usize>) -> RunConfig {
    c.rtol = rtol;
    c.atol = rtol;
    c.t_end_us = ETA_T_END_US;
    c.snapshot_times_us = eta_times_us();
    c.max_order = max_order.unwrap_or(c.max_order);
    c
}

pub(crate) fn config(spec: &Spec, max_order: Option<usize>) -> RunConfig {
    match *spec {
        Spec::Fe { p, rtol } => sampled(
            RunConfig::fe(p).unwrap_or_else(|e| fail(e)),
            rtol,
            max_order,
        ),
        Spec::FeOn { layout, rtol } => {
            let mut c = RunConfig::fe(5.0).unwrap_or_else(|e| fail(e));
            c.layout = layout.points();
            sampled(c, rtol, max_order)
        }
        Spec::Msph {
            layout,
            kernel,
            h,
            rtol,
            pair,
        } => {
            let mut c = RunConfig::paper(442).unwrap_or_else(|e| fail(e));
            c.layout = layout.points();
            let d = c.discretisation_mut().expect("RunConfig::paper is MSPH");
            d.elastic_pair = pair;
            d.kernel = kernel.into();
            d.h_factor = h;
            sampled(c, rtol, max_order)
        }
    }
}

pub(crate) fn run_quiet(c: &RunConfig) -> RunSummary {
    run(c, &mut |_| {}).unwrap_or_else(|e| fail(e))
}

pub(crate) fn row(spec: &Spec, c: &RunConfig, s: &RunSummary, reference: &[Snapshot]) -> Row {
    let upto = |t_max: f64| {
        let t_max = t_max.min(s.t_reached_us);
        eta0(&s.snapshots, reference, t_max).ok()
    };
    let e = upto(ETA_T_END_US);
    let (p, particles, kernel, h_factor, elastic_pair) = match spec {
        Spec::Fe { p, .. } => (Some(*p), None, None, None, None),
        Spec::FeOn { .. } => (None, Some(c.layout.len()), None, None, None),
        Spec::Msph {
            kernel, h, pair, ..
        } => (
            None,
            Some(c.layout.len()),
            Some(kernel.to_string()),
            Some(*h),
            Some(pair_name(*pair).to_string()),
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

pub(crate) fn grid(cli: &Cli) -> Vec<Spec> {
    let mut g = Vec::new();
    let rtols = [1e-4, 1e-5, 1e-6, 1e-8, 1e-9];
    if cli.only != Some(Only::Msph) {
        for p in [3.0, 4.0, 5.0] {
            g.push(Spec::Fe { p, rtol: 1e-7 });
        }
        if !cli.quick {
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
    if cli.only != Some(Only::Fe) {
        let msph = |layout, kernel, h, rtol| Spec::Msph {
            layout,
            kernel,
            h,
            rtol,
            pair: ElasticPair::AdjointConsistent,
        };
        if cli.quick {
            g.push(msph(Layout::Paper(198), "gaussian", 1.5, 1e-7));
        } else {
            for n in [198, 267, 354, 442] {
                g.push(msph(Layout::Paper(n), "gaussian", 1.5, 1e-7));
            }
            for kernel in ["exponential", "quartic"] {
                g.push(msph(Layout::Paper(442), kernel, 1.5, 1e-7));
            }
            for h in [1.0, 2.0] {
                g.push(msph(Layout::Paper(442), "gaussian", h, 1e-7));
            }
            for rtol in rtols {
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
                });
            }
            for n in [1000, 2000] {
                g.push(msph(Layout::Refined442(n), "gaussian", 1.5, 1e-7));
            }
        }
    }
    g
}

pub(crate) fn pair_name(p: ElasticPair) -> &'static str {
    match p {
        ElasticPair::Msph => "msph",
        ElasticPair::Adjoint => "adjoint",
        ElasticPair::AdjointConsistent => "adjoint-consistent",
    }
}

pub(crate) fn opt(x: Option<f64>, p: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.p$}"))
}

pub(crate) fn sci(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3e}"))
}

pub(crate) fn print_grid(rows: &[Row]) {
    println!("| method | particles / p | kernel | h/Delta | elastic pair | rtol | t_ASB (us) | eta_0 (0-61 us) | at t (us), y | eta_0 (0-60 us) | wave speed | wall (s) | steps | rhs calls | failure |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let size = match (r.particles, r.p) {
            (Some(n), _) if r.method == "fe" => format!("{n} nodes"),
            (Some(n), _) => n.to_string(),
            (_, Some(p)) => format!("p = {p}"),
            _ => "-".into(),
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.0e} | {} | {} | {}, {} | {} | {} | {:.2} | {} | {} | {} |",
            r.method,
            size,
            r.kernel.as_deref().unwrap_or("-"),
            opt(r.h_factor, 1),
            r.elastic_pair.as_deref().unwrap_or("-"),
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
        );
    }
}
