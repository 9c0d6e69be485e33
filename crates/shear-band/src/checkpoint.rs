//! Checkpoints of a run: the integrator's whole state ([`BdfSnapshot`]) and the run's own
//! (the last output time processed, the onsets located, the time history, the states at the
//! snapshot times, the energy balance), so that [`super::run::run_controlled`] can continue a
//! stopped or killed run.
//!
//! ## Format (version 2)
//! A text file, one item a line: `key count v1 v2 ...`. The first line is
//! `msph-shear-band-checkpoint 1`. Every `f64` is written as the 16 hexadecimal digits of its
//! IEEE 754 bits, so the restored state is bit-identical to the saved one (a decimal format
//! would need 17 significant digits and a correctly rounding parser for the same guarantee);
//! integers in decimal. The file is written to `checkpoint.txt.tmp`, flushed and synced, then
//! renamed onto `checkpoint.txt`: a reader sees either the old checkpoint or the new one, never
//! a partial file (rename is atomic on POSIX file systems).
//!
//! The run's configuration is identified by a 64-bit FNV-1a hash of its `Debug` text with the
//! final time and the output directory left out (a run may be resumed to a later end time);
//! [`load`] refuses a checkpoint written by a different configuration.

use super::energy::{Energy, EnergyLedger};
use super::measure::{FrontArrivals, Onset};
use super::run::RunConfig;
use super::ShearBandError;
use msph::ode::BdfSnapshot;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The format version written and read.
pub const VERSION: usize = 2;
/// The checkpoint's file name in the output directory.
pub const FILE_NAME: &str = "checkpoint.txt";
const MAGIC: &str = "msph-shear-band-checkpoint";

/// Everything a run needs to continue.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// [`config_fingerprint`] of the configuration that wrote it.
    pub fingerprint: u64,
    /// The last output time processed, us (later output times are still to do).
    pub last_output_us: f64,
    /// The onsets located so far.
    pub onsets: Vec<Onset>,
    /// The time history rows written so far.
    pub history: Vec<[f64; 7]>,
    /// The times (nondimensional) and interleaved states of the snapshots taken so far.
    pub snapshot_states: Vec<(f64, Vec<f64>)>,
    /// The time and state of the last output (for the final measurements).
    pub last_state: Option<(f64, Vec<f64>)>,
    /// The energy balance.
    pub energy: EnergyLedger,
    /// The energy rows written so far.
    pub energy_rows: Vec<[f64; 8]>,
    /// The front's arrivals recorded so far.
    pub arrivals: FrontArrivals,
    /// The integrator.
    pub bdf: BdfSnapshot,
}

/// The hash identifying a configuration up to its final time and output directory.
pub fn config_fingerprint(config: &RunConfig) -> u64 {
    let mut c = config.clone();
    c.t_end_us = 0.0;
    c.out_dir = None;
    let text = format!("{c:?}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The checkpoint path in `dir`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

struct Writer(String);

impl Writer {
    fn f64s(&mut self, key: &str, v: &[f64]) {
        self.0.push_str(&format!("{key} {}", v.len()));
        for x in v {
            self.0.push_str(&format!(" {:016x}", x.to_bits()));
        }
        self.0.push('\n');
    }
    fn usizes(&mut self, key: &str, v: &[usize]) {
        self.0.push_str(&format!("{key} {}", v.len()));
        for x in v {
            self.0.push_str(&format!(" {x}"));
        }
        self.0.push('\n');
    }
    fn f64(&mut self, key: &str, x: f64) {
        self.f64s(key, &[x]);
    }
    fn usize(&mut self, key: &str, x: usize) {
        self.usizes(key, &[x]);
    }
    fn bool(&mut self, key: &str, x: bool) {
        self.usize(key, usize::from(x));
    }
}

/// Writes `state` to `dir/`[`FILE_NAME`] atomically (module docs).
///
/// # Errors
/// [`ShearBandError::Io`].
pub fn save(dir: &Path, state: &RunState) -> Result<PathBuf, ShearBandError> {
    let mut w = Writer(format!("{MAGIC} {VERSION}\n"));
    w.0.push_str(&format!("fingerprint 1 {:016x}\n", state.fingerprint));
    w.f64("last_output_us", state.last_output_us);
    let none = f64::NAN;
    w.f64s(
        "onset_beta",
        &state.onsets.iter().map(|o| o.beta).collect::<Vec<_>>(),
    );
    w.f64s(
        "onset_t_us",
        &state
            .onsets
            .iter()
            .map(|o| o.t_us.unwrap_or(none))
            .collect::<Vec<_>>(),
    );
    w.usizes(
        "onset_steps",
        &state
            .onsets
            .iter()
            .map(|o| o.steps.map_or(0, |s| s + 1))
            .collect::<Vec<_>>(),
    );
    w.f64s("history", &state.history.concat());
    w.f64s("energy_rows", &state.energy_rows.concat());
    w.usize("snapshots", state.snapshot_states.len());
    for (k, (t, u)) in state.snapshot_states.iter().enumerate() {
        w.f64(&format!("snapshot_t_{k}"), *t);
        w.f64s(&format!("snapshot_u_{k}"), u);
    }
    w.bool("has_last", state.last_state.is_some());
    if let Some((t, u)) = &state.last_state {
        w.f64("last_t", *t);
        w.f64s("last_u", u);
    }
    let a = &state.arrivals;
    w.f64s("front_betas", &a.betas);
    w.f64s("front_arrivals", &a.arrivals.concat());
    w.f64("front_last_t", a.last_t);
    w.f64s("front_last_rates", &a.last_rates);
    let e = &state.energy;
    w.f64s("energy_weights", &e.weights);
    w.f64s("energy_dissipation", &[e.dissipation_power, e.dissipated]);
    w.f64s(
        "energy_scalars",
        &[
            e.e0,
            e.t,
            e.power,
            e.work,
            e.exchanged,
            e.last.kinetic,
            e.last.elastic,
            e.last.thermal,
        ],
    );
    let b = &state.bdf;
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
    w.f64s("bdf_zn", &b.zn);
    w.f64s("bdf_tau", &b.tau);
    w.f64s("bdf_tq", &b.tq);
    w.f64s("bdf_l", &b.l);
    w.f64s("bdf_jac", &b.jac);
    w.f64s("bdf_ewt", &b.ewt);
    w.f64s("bdf_acor", &b.acor);
    w.f64s("bdf_stald", &b.stald);
    w.f64s("bdf_g_prev", &b.g_prev);
    w.usizes("bdf_stats", &b.stats);
    w.0.push_str("end 0\n");
    let final_path = path(dir);
    let tmp = dir.join(format!("{FILE_NAME}.tmp"));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(w.0.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, &final_path)?;
    Ok(final_path)
}

fn bad(why: impl Into<String>) -> ShearBandError {
    ShearBandError::Io(format!("checkpoint: {}", why.into()))
}

struct Reader {
    items: HashMap<String, Vec<String>>,
}

impl Reader {
    fn tokens(&self, key: &str) -> Result<&[String], ShearBandError> {
        self.items
            .get(key)
            .map(Vec::as_slice)
            .ok_or_else(|| bad(format!("missing item {key:?}")))
    }
    fn f64s(&self, key: &str) -> Result<Vec<f64>, ShearBandError> {
        self.tokens(key)?
            .iter()
            .map(|t| {
                u64::from_str_radix(t, 16)
                    .map(f64::from_bits)
                    .map_err(|e| bad(format!("{key}: {t:?}: {e}")))
            })
            .collect()
    }
    fn usizes(&self, key: &str) -> Result<Vec<usize>, ShearBandError> {
        self.tokens(key)?
            .iter()
            .map(|t| t.parse().map_err(|e| bad(format!("{key}: {t:?}: {e}"))))
            .collect()
    }
    fn fixed<T, const K: usize>(v: Vec<T>, key: &str) -> Result<[T; K], ShearBandError> {
        let n = v.len();
        v.try_into()
            .map_err(|_| bad(format!("{key}: {n} values, expected {K}")))
    }
    fn f64(&self, key: &str) -> Result<f64, ShearBandError> {
        let [x] = Self::fixed(self.f64s(key)?, key)?;
        Ok(x)
    }
    fn usize(&self, key: &str) -> Result<usize, ShearBandError> {
        let [x] = Self::fixed(self.usizes(key)?, key)?;
        Ok(x)
    }
    fn rows<const K: usize>(&self, key: &str) -> Result<Vec<[f64; K]>, ShearBandError> {
        let v = self.f64s(key)?;
        if v.len() % K != 0 {
            return Err(bad(format!("{key}: {} values, not rows of {K}", v.len())));
        }
        Ok(v.chunks(K)
            .map(|c| c.try_into().expect("chunks of K"))
            .collect())
    }
}

fn parse(text: &str) -> Result<Reader, ShearBandError> {
    let mut lines = text.lines();
    let head = lines.next().ok_or_else(|| bad("empty file"))?;
    let mut h = head.split_whitespace();
    if h.next() != Some(MAGIC) {
        return Err(bad("not a shear band checkpoint"));
    }
    let version: usize = h
        .next()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| bad("no version"))?;
    if version != VERSION {
        return Err(bad(format!(
            "format version {version}, this build reads {VERSION}"
        )));
    }
    let mut items = HashMap::new();
    let mut ended = false;
    for line in lines {
        let mut t = line.split_whitespace();
        let key = t.next().ok_or_else(|| bad("empty line"))?.to_string();
        let count: usize = t
            .next()
            .and_then(|c| c.parse().ok())
            .ok_or_else(|| bad(format!("{key}: no count")))?;
        let values: Vec<String> = t.map(str::to_string).collect();
        if key == "end" {
            ended = true;
            break;
        }
        if values.len() != count {
            return Err(bad(format!(
                "{key}: {} values, the line says {count}",
                values.len()
            )));
        }
        items.insert(key, values);
    }
    if !ended {
        return Err(bad("truncated (no end line)"));
    }
    Ok(Reader { items })
}

/// Reads the checkpoint in `dir` and checks that `config` wrote it.
///
/// # Errors
/// [`ShearBandError::Io`]: no checkpoint, a corrupt or truncated one, another format version,
/// or one written by a different configuration.
pub fn load(dir: &Path, config: &RunConfig) -> Result<RunState, ShearBandError> {
    let p = path(dir);
    let text = std::fs::read_to_string(&p).map_err(|e| bad(format!("{}: {e}", p.display())))?;
    let r = parse(&text)?;
    let fp = r.tokens("fingerprint")?;
    let fingerprint = u64::from_str_radix(&fp[0], 16).map_err(|e| bad(e.to_string()))?;
    if fingerprint != config_fingerprint(config) {
        return Err(bad(format!(
            "{} was written by a different configuration (particles, material, tolerances, outputs ...); resume with the same options, or remove it",
            p.display()
        )));
    }
    let betas = r.f64s("onset_beta")?;
    let ts = r.f64s("onset_t_us")?;
    let steps = r.usizes("onset_steps")?;
    if ts.len() != betas.len() || steps.len() != betas.len() {
        return Err(bad("onsets of different lengths"));
    }
    let onsets = betas
        .iter()
        .zip(&ts)
        .zip(&steps)
        .map(|((&beta, &t), &s)| Onset {
            beta,
            t_us: (!t.is_nan()).then_some(t),
            steps: s.checked_sub(1),
        })
        .collect();
    let mut snapshot_states = Vec::new();
    for k in 0..r.usize("snapshots")? {
        snapshot_states.push((
            r.f64(&format!("snapshot_t_{k}"))?,
            r.f64s(&format!("snapshot_u_{k}"))?,
        ));
    }
    let last_state = if r.usize("has_last")? == 1 {
        Some((r.f64("last_t")?, r.f64s("last_u")?))
    } else {
        None
    };
    let [e0, t, power, work, exchanged, kinetic, elastic, thermal] =
        Reader::fixed(r.f64s("energy_scalars")?, "energy_scalars")?;
    let [dissipation_power, dissipated] =
        Reader::fixed(r.f64s("energy_dissipation")?, "energy_dissipation")?;
    let energy = EnergyLedger {
        weights: r.f64s("energy_weights")?,
        dissipation_power,
        dissipated,
        e0,
        t,
        power,
        work,
        exchanged,
        last: Energy {
            kinetic,
            elastic,
            thermal,
        },
    };
    let [n, qmax, q, qprime, qwait, nst, nscon, nstlp, nstlj] =
        Reader::fixed(r.usizes("bdf_ints")?, "bdf_ints")?;
    let [bt, h, hprime, hu, eta, etamax, saved_tq5, gamma, gammap, gamrat, rl1, crate_, acnrm, t_g] =
        Reader::fixed(r.f64s("bdf_scalars")?, "bdf_scalars")?;
    let [jac_valid, factored, started, events_initialized] =
        Reader::fixed(r.usizes("bdf_flags")?, "bdf_flags")?;
    let bdf = BdfSnapshot {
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
        zn: r.f64s("bdf_zn")?,
        tau: r.f64s("bdf_tau")?,
        tq: r.f64s("bdf_tq")?,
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
        stats: r.usizes("bdf_stats")?,
    };
    let front_betas = r.f64s("front_betas")?;
    let flat = r.f64s("front_arrivals")?;
    let per = if front_betas.is_empty() {
        0
    } else {
        flat.len() / front_betas.len()
    };
    if per * front_betas.len() != flat.len() {
        return Err(bad("front_arrivals: not one row per threshold"));
    }
    let arrivals = FrontArrivals {
        arrivals: flat.chunks(per.max(1)).map(<[f64]>::to_vec).collect(),
        betas: front_betas,
        last_t: r.f64("front_last_t")?,
        last_rates: r.f64s("front_last_rates")?,
    };
    Ok(RunState {
        fingerprint,
        last_output_us: r.f64("last_output_us")?,
        onsets,
        history: r.rows::<7>("history")?,
        snapshot_states,
        last_state,
        energy,
        energy_rows: r.rows::<8>("energy_rows")?,
        arrivals,
        bdf,
    })
}
