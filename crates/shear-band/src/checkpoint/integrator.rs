//! The integrator's part of a checkpoint: the whole state of BDF ([`BdfSnapshot`], items
//! `bdf_*`) or of Radau IIA ([`RadauSnapshot`], items `radau_*`), and the `integrator` item
//! naming which (format version 4; a version-3 checkpoint has no such item and holds BDF).

use super::{CheckpointError, Reader, Writer};
use crate::state::IntegratorSnapshot;
use msph::ode::{BdfSnapshot, RadauSnapshot, Stats};

/// Writes the `integrator` item and the method's state.
pub(super) fn write_integrator(w: &mut Writer, s: &IntegratorSnapshot) {
    w.text("integrator", s.method().name());
    match s {
        IntegratorSnapshot::Bdf(b) => write_bdf(w, b),
        IntegratorSnapshot::Radau(r) => write_radau(w, r),
    }
}

/// Reads the state [`write_integrator`] wrote (a version-3 checkpoint: BDF's).
pub(super) fn read_integrator(
    r: &Reader<'_>,
    version: usize,
) -> Result<IntegratorSnapshot, CheckpointError> {
    let method = if version < 4 {
        "bdf".to_string()
    } else {
        r.text("integrator")?
    };
    match method.as_str() {
        "bdf" => Ok(IntegratorSnapshot::Bdf(Box::new(read_bdf(r)?))),
        "radau" => Ok(IntegratorSnapshot::Radau(Box::new(read_radau(r)?))),
        other => Err(r.bad(format!("integrator {other:?}: expected bdf or radau"))),
    }
}

fn write_radau(w: &mut Writer, s: &RadauSnapshot) {
    w.usize("radau_n", s.n);
    w.f64s(
        "radau_scalars",
        &[
            s.t,
            s.h,
            s.h_old,
            s.h_factored,
            s.theta,
            s.faccon,
            s.h_acc,
            s.err_acc,
            s.t_g,
        ],
    );
    w.usizes(
        "radau_flags",
        &[
            usize::from(s.jac_valid),
            usize::from(s.jac_current),
            usize::from(s.first),
            usize::from(s.reject),
            usize::from(s.started),
            usize::from(s.events_initialized),
        ],
    );
    w.f64s("radau_y", &s.y);
    w.f64s("radau_f0", &s.f0);
    w.f64s("radau_cont", &s.cont);
    w.f64s("radau_jac", &s.jac);
    w.f64s("radau_g_prev", &s.g_prev);
    w.usizes("radau_stats", &stats_counts(&s.stats));
}

fn read_radau(r: &Reader<'_>) -> Result<RadauSnapshot, CheckpointError> {
    let [t, h, h_old, h_factored, theta, faccon, h_acc, err_acc, t_g] =
        r.fixed(r.f64s("radau_scalars")?, "radau_scalars")?;
    let [jac_valid, jac_current, first, reject, started, events_initialized] =
        r.fixed(r.usizes("radau_flags")?, "radau_flags")?;
    Ok(RadauSnapshot {
        n: r.usize("radau_n")?,
        t,
        y: r.f64s("radau_y")?,
        f0: r.f64s("radau_f0")?,
        h,
        h_old,
        cont: r.f64s("radau_cont")?,
        jac: r.f64s("radau_jac")?,
        jac_valid: jac_valid == 1,
        jac_current: jac_current == 1,
        h_factored,
        theta,
        faccon,
        first: first == 1,
        reject: reject == 1,
        h_acc,
        err_acc,
        started: started == 1,
        t_g,
        g_prev: r.f64s("radau_g_prev")?,
        events_initialized: events_initialized == 1,
        stats: stats_from_counts(r, r.usizes("radau_stats")?)?,
    })
}

fn write_bdf(w: &mut Writer, b: &BdfSnapshot) {
    w.usizes(
        "bdf_ints",
        &[
            b.n, b.qmax, b.q, b.qprime, b.qwait, b.nst, b.nscon, b.nstlp, b.nstlj,
        ],
    );
    w.f64s(
        "bdf_scalars",
        &[
            b.t,
            b.h,
            b.hprime,
            b.hu,
            b.eta,
            b.etamax,
            b.saved_tq5,
            b.gamma,
            b.gammap,
            b.gamrat,
            b.rl1,
            b.crate_,
            b.acnrm,
            b.t_g,
        ],
    );
    w.usizes(
        "bdf_flags",
        &[
            usize::from(b.jac_valid),
            usize::from(b.factored),
            usize::from(b.started),
            usize::from(b.events_initialized),
        ],
    );
    w.f64s("bdf_zn", &b.zn.concat());
    w.f64s("bdf_tau", &b.tau);
    w.f64s("bdf_tq", &b.tq);
    w.f64s("bdf_l", &b.l);
    w.f64s("bdf_jac", &b.jac);
    w.f64s("bdf_ewt", &b.ewt);
    w.f64s("bdf_acor", &b.acor);
    w.f64s("bdf_stald", &b.stald);
    w.f64s("bdf_g_prev", &b.g_prev);
    w.bool("bdf_jcur", b.jcur);
    w.usizes(
        "bdf_guard",
        &[usize::from(b.verify), usize::from(b.poor_jacobian)],
    );
    w.usizes("bdf_stats", &stats_counts(&b.stats));
}

fn read_bdf(r: &Reader<'_>) -> Result<BdfSnapshot, CheckpointError> {
    let [n, qmax, q, qprime, qwait, nst, nscon, nstlp, nstlj] =
        r.fixed(r.usizes("bdf_ints")?, "bdf_ints")?;
    let [bt, h, hprime, hu, eta, etamax, saved_tq5, gamma, gammap, gamrat, rl1, crate_, acnrm, t_g] =
        r.fixed(r.f64s("bdf_scalars")?, "bdf_scalars")?;
    let [jac_valid, factored, started, events_initialized] =
        r.fixed(r.usizes("bdf_flags")?, "bdf_flags")?;
    let guard: [usize; 2] = match r.items.contains_key("bdf_guard") {
        true => r.fixed(r.usizes("bdf_guard")?, "bdf_guard")?,
        false => [0, 0],
    };
    Ok(BdfSnapshot {
        n,
        qmax,
        t: bt,
        h,
        hprime,
        hu,
        eta,
        etamax,
        q,
        qprime,
        qwait,
        zn: nordsieck_rows(r, r.f64s("bdf_zn")?, n)?,
        tau: r.f64s("bdf_tau")?,
        tq: r.fixed(r.f64s("bdf_tq")?, "bdf_tq")?,
        l: r.f64s("bdf_l")?,
        saved_tq5,
        gamma,
        gammap,
        gamrat,
        rl1,
        crate_,
        acnrm,
        nst,
        nscon,
        nstlp,
        nstlj,
        jac: r.f64s("bdf_jac")?,
        jac_valid: jac_valid == 1,
        factored: factored == 1,
        ewt: r.f64s("bdf_ewt")?,
        acor: r.f64s("bdf_acor")?,
        started: started == 1,
        stald: r.f64s("bdf_stald")?,
        t_g,
        g_prev: r.f64s("bdf_g_prev")?,
        events_initialized: events_initialized == 1,
        // Checkpoints written before the item was saved continue with a stale Jacobian flag.
        jcur: r.items.contains_key("bdf_jcur") && r.usize("bdf_jcur")? == 1,
        verify: guard[0] == 1,
        poor_jacobian: guard[1] == 1,
        stats: stats_from_counts(r, r.usizes("bdf_stats")?)?,
    })
}

/// The integrator's counters in the order of the `bdf_stats` and `radau_stats` items.
fn stats_counts(s: &Stats) -> Vec<usize> {
    let mut v = vec![
        s.steps,
        s.rejected_steps,
        s.rhs_calls,
        s.rhs_calls_jacobian,
        s.jac_evals,
        s.factorizations,
        s.newton_iters,
        s.newton_conv_failures,
    ];
    v.extend_from_slice(&s.order_counts);
    v.extend([
        s.stability_order_reductions,
        s.event_evals,
        s.jacobian_colors,
    ]);
    v
}

/// The counters from a `bdf_stats` or `radau_stats` item ([`stats_counts`]'s order).
fn stats_from_counts(r: &Reader<'_>, v: Vec<usize>) -> Result<Stats, CheckpointError> {
    let [steps, rejected, rhs, rhs_jac, jac, fact, iters, conv, o0, o1, o2, o3, o4, o5, stald, events, colors] =
        r.fixed(v, "stats")?;
    let mut s = Stats::default();
    (s.steps, s.rejected_steps, s.rhs_calls, s.rhs_calls_jacobian) =
        (steps, rejected, rhs, rhs_jac);
    (s.jac_evals, s.factorizations, s.newton_iters) = (jac, fact, iters);
    s.newton_conv_failures = conv;
    s.order_counts = [o0, o1, o2, o3, o4, o5];
    (
        s.stability_order_reductions,
        s.event_evals,
        s.jacobian_colors,
    ) = (stald, events, colors);
    Ok(s)
}

/// The Nordsieck rows of `n` values each from the flat `bdf_zn` item.
fn nordsieck_rows(
    r: &Reader<'_>,
    flat: Vec<f64>,
    n: usize,
) -> Result<Vec<Vec<f64>>, CheckpointError> {
    if n == 0 || !flat.len().is_multiple_of(n) {
        return Err(r.bad(format!(
            "bdf_zn: {} values are not whole rows of {n}",
            flat.len()
        )));
    }
    Ok(flat.chunks(n).map(<[f64]>::to_vec).collect())
}
