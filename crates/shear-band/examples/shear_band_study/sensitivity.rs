//! The sensitivity of `t_ASB` to the rounding of the printed material parameters.

use super::*;

/// The FE p = 5 run at `rtol` for t_ASB only: no snapshots, stopped 0.1 us after t_ASB.
/// A run for `t_ASB` alone: FE `p = 5`, or with `msph` the paper's 442 particles.
pub(crate) fn t_asb_config(
    rtol: f64,
    max_order: Option<usize>,
    t_end_us: f64,
    msph: bool,
) -> RunConfig {
    let mut c = if msph {
        RunConfig::paper(442)
    } else {
        RunConfig::fe(5.0)
    }
    .unwrap_or_else(|e| fail(e));
    c.rtol = rtol;
    c.atol = rtol;
    c.max_order = max_order.unwrap_or(c.max_order);
    c.t_end_us = t_end_us;
    c.snapshot_times_us = vec![];
    c.history_interval_us = 0.5;
    c.fine_history_from_us = t_end_us;
    c.fine_history_interval_us = 0.5;
    c.stop_after_asb_us = Some(0.1);
    c
}

/// `t_ASB` of `c`, or why it could not run.
pub(crate) fn t_asb(c: &RunConfig) -> Result<Option<f64>, String> {
    run(c, &mut |_| {})
        .map(|s| s.t_asb_us)
        .map_err(|e| e.to_string())
}

/// The sensitivities' runs: the base (job 0), then each parameter at `-delta` and `+delta`.
pub(crate) fn sensitivities(cli: &Cli, ranks: &Ranks) {
    let base_cfg = t_asb_config(1e-7, cli.max_order, 100.0, false);
    let t = ranks.map(1 + 2 * Parameter::ALL.len(), |k| {
        let mut c = base_cfg.clone();
        if k > 0 {
            let p = Parameter::ALL[(k - 1) / 2];
            let delta = if k % 2 == 1 { -1.0 } else { 1.0 } * p.half_unit();
            c.material = p.perturbed(&c.material, delta);
        }
        t_asb(&c)
    });
    let t: Vec<Option<f64>> = t
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| fail(e)))
        .collect();
    if !ranks.is_root() {
        return;
    }
    let base = t[0];
    if !cli.json {
        println!("\n## Sensitivity of t_ASB to the printed digits (FE p = 5, rtol 1e-7)\n");
        println!("base t_ASB = {} us\n", opt(base, 4));
        println!("| parameter | printed | +-delta | t_ASB(-delta) | t_ASB(+delta) | half spread (us) | dt_ASB/dparam (us) |");
        println!("|---|---|---|---|---|---|---|");
    }
    for (i, p) in Parameter::ALL.into_iter().enumerate() {
        let d = p.half_unit();
        let value = p.value(&base_cfg.material);
        let (lo, hi) = (t[1 + 2 * i], t[2 + 2 * i]);
        let slope = lo.zip(hi).map(|(l, h)| (h - l) / (2.0 * d));
        let spread = lo.zip(hi).map(|(l, h)| 0.5 * (h - l).abs());
        if cli.json {
            println!(
                "{}",
                serde_json::json!({"kind": "sensitivity", "method": "fe", "p": 5.0, "parameter": p.name(),
                    "value": value, "delta": d, "t_asb_base_us": base, "t_asb_minus_us": lo,
                    "t_asb_plus_us": hi, "dt_dparam_us": slope})
            );
        } else {
            println!(
                "| {} | {} | {} | {} | {} | {} | {} |",
                p.name(),
                value,
                d,
                opt(lo, 4),
                opt(hi, 4),
                opt(spread, 4),
                opt(slope, 1)
            );
        }
    }
}
