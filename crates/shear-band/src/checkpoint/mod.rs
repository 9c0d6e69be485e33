//! Checkpoints of a run: the integrator's whole state ([`IntegratorSnapshot`]: BDF's or
//! Radau's) and the run's own
//! (the last output time processed, the onsets located, the time history kept in memory, the
//! states at the snapshot times, the energy balance, the front's arrivals, how far the CSV
//! files had been written), so that [`crate::run::run_controlled`] can continue a stopped or
//! killed run.
//!
//! ## Format (version 5)
//! A text file, one item a line: `key count v1 v2 ...`. The first line is
//! `msph-shear-band-checkpoint 5`. The run's state is held in items of numbers; the
//! integrator's in the `integrator_state` item, msph's opaque state serialised through its
//! `serde` feature (module `integrator`). Version 5 replaced the field-by-field `bdf_*` and
//! `radau_*` items of versions 3 and 4 by that item: an older checkpoint is refused with
//! [`CheckpointError::UnsupportedVersion`] naming its version. A new part of the run's state
//! is a new item (a key of its own, read by its name). Every `f64` of the run's items is
//! written as the 16 hexadecimal digits of its IEEE 754 bits, so the restored state is
//! bit-identical to the saved one (a decimal format would need 17 significant digits and a
//! correctly rounding parser for the same guarantee);
//! integers in decimal; the configuration items as text with `%`, space and line breaks
//! percent-encoded. The last line, `crc32 1 xxxxxxxx`, is the CRC-32 (IEEE) of every byte
//! before it: a checkpoint whose bytes changed (one hex digit of a state is enough to change
//! the run's result) is refused with [`CheckpointError::Corrupt`], never resumed. The file is
//! written to `checkpoint.txt.tmp`, flushed and synced, then renamed onto `checkpoint.txt`: a
//! reader sees either the old checkpoint or the new one, never a partial file (rename is
//! atomic on POSIX file systems).
//!
//! The run's configuration is stored item by item ([`config_items`]) with the final time and
//! the output directory left out (a run may be resumed to a later end time); [`load`] refuses
//! a checkpoint written by a different configuration and names the items that differ.
//!
//! The CSV files are not copied into the checkpoint: it records their length in bytes, and a
//! resumed run cuts them back to that length and continues them.

use crate::config::{Method, RunConfig};
use crate::energy::{Energy, EnergyLedger};
use crate::measure::{FrontArrivals, Onset};
use crate::state::History;
pub use crate::state::RunState;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

mod integrator;

/// The format version written (and the newest read).
pub const VERSION: usize = 5;
/// The oldest format version read.
pub const OLDEST_VERSION: usize = 5;
/// The checkpoint's file name in the output directory.
pub const FILE_NAME: &str = "checkpoint.txt";
const MAGIC: &str = "msph-shear-band-checkpoint";

/// Why a checkpoint cannot be resumed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// No checkpoint file, or it cannot be read.
    #[error("{path}: no checkpoint to resume ({why}); run without --resume to start afresh")]
    Missing {
        /// The checkpoint's path.
        path: PathBuf,
        /// The system's error.
        why: String,
    },
    /// The checksum does not match the contents: the file was changed or damaged.
    #[error("{path}: corrupted checkpoint (CRC-32 {found:08x}, the file says {stored:08x}); it cannot be resumed: start afresh with --replace")]
    Corrupt {
        /// The checkpoint's path.
        path: PathBuf,
        /// The checksum of the contents.
        found: u32,
        /// The checksum the file records.
        stored: u32,
    },
    /// Not a checkpoint of this format, truncated, or an item that does not parse.
    #[error("{path}: not a readable checkpoint: {why}")]
    Malformed {
        /// The checkpoint's path.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Written in a format version this build does not read.
    #[error("{path}: checkpoint format version {found}, this build reads versions {oldest} to {newest}; start afresh with --replace")]
    UnsupportedVersion {
        /// The checkpoint's path.
        path: PathBuf,
        /// The version the file states.
        found: usize,
        /// The oldest version read.
        oldest: usize,
        /// The version written.
        newest: usize,
    },
    /// Written by another configuration.
    #[error("{path} was written with other options: {}; resume with the same options, or start afresh with --replace", differences.join("; "))]
    OtherConfiguration {
        /// The checkpoint's path.
        path: PathBuf,
        /// One entry per item that differs: `name: checkpoint ..., this run ...`.
        differences: Vec<String>,
    },
    /// The final time asked for is before the checkpoint's time.
    #[error("t_end = {t_end_us} us is before the checkpoint's time {checkpoint_us:.4} us ({path}): give a later --t-end-us to continue the run")]
    EndBeforeCheckpoint {
        /// The checkpoint's path.
        path: PathBuf,
        /// The final time asked for, us.
        t_end_us: f64,
        /// The last output time in the checkpoint, us.
        checkpoint_us: f64,
    },
}

/// A configuration item by item, as `(name, value)`: the names are the command line's
/// options where there is one (`particles`/`layout`, `kernel`, `h-factor`, `pair`,
/// `boundary-volume`, `elastic-pair`, `scheme`, `material` for the softening law and `a`, `rtol`, `atol`,
/// `integrator`, `max-order`, `beta`), otherwise [`RunConfig`]'s fields. The final time and the output
/// directory are left out.
pub fn config_items(config: &RunConfig) -> Vec<(String, String)> {
    let mut items: Vec<(String, String)> = Vec::new();
    let mut put = |k: &str, v: String| items.push((k.to_string(), v));
    put(
        "layout",
        format!(
            "{} points, hash {:016x}",
            config.layout.len(),
            fnv1a(
                &config
                    .layout
                    .iter()
                    .flat_map(|y| y.to_bits().to_le_bytes())
                    .collect::<Vec<u8>>()
            )
        ),
    );
    put("material", format!("{:?}", config.material));
    put("physics", format!("{:?}", config.physics));
    put("scales", format!("{:?}", config.scales));
    put("method", config.method.name().to_string());
    if let Method::Msph(d) = &config.method {
        put("kernel", d.kernel.clone());
        put("h-factor", format!("{:?}", d.h_factor));
        put("pair", format!("{:?}", d.pair));
        put("boundary-volume", format!("{:?}", d.boundary_volume));
        put("elastic-pair", format!("{:?}", d.elastic_pair));
        put("scheme", d.scheme.name().to_string());
        // Whatever else the discretisation holds.
        put("discretisation", format!("{d:?}"));
    }
    put("initial", format!("{:?}", config.initial));
    put("rtol", format!("{:?}", config.rtol));
    put("atol", format!("{:?}", config.atol));
    put(
        "history_interval_us",
        format!("{:?}", config.history_interval_us),
    );
    put(
        "fine_history_from_us",
        format!("{:?}", config.fine_history_from_us),
    );
    put(
        "fine_history_interval_us",
        format!("{:?}", config.fine_history_interval_us),
    );
    put(
        "snapshot_times_us",
        format!("{:?}", config.snapshot_times_us),
    );
    put("betas", format!("{:?}", config.betas));
    put("beta", format!("{:?}", config.primary_beta));
    put(
        "onset_armed_from_us",
        format!("{:?}", config.onset_armed_from_us),
    );
    put("max_steps", format!("{}", config.max_steps));
    put("integrator", config.integrator.name().to_string());
    put("max-order", format!("{}", config.max_order));
    put(
        "stop_after_asb_us",
        format!("{:?}", config.stop_after_asb_us),
    );
    items
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// A 64-bit hash (FNV-1a) of [`config_items`]: the configuration up to its final time and
/// output directory.
pub fn config_fingerprint(config: &RunConfig) -> u64 {
    fnv1a(format!("{:?}", config_items(config)).as_bytes())
}

/// The items of `now` that differ from `then`, each as `name: checkpoint ..., this run ...`.
pub fn differences(then: &[(String, String)], now: &[(String, String)]) -> Vec<String> {
    let find = |items: &[(String, String)], k: &str| {
        items.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone())
    };
    let mut names: Vec<&str> = then.iter().map(|(k, _)| k.as_str()).collect();
    for (k, _) in now {
        if !names.contains(&k.as_str()) {
            names.push(k);
        }
    }
    names
        .into_iter()
        // The catch-all item differs whenever one of its parts does: name it only alone.
        .filter(|&k| {
            k != "discretisation"
                || [
                    "kernel",
                    "h-factor",
                    "pair",
                    "boundary-volume",
                    "elastic-pair",
                    "scheme",
                ]
                .iter()
                .all(|p| find(then, p) == find(now, p))
        })
        .filter_map(|k| {
            let (a, b) = (find(then, k), find(now, k));
            (a != b).then(|| {
                format!(
                    "{k}: checkpoint {}, this run {}",
                    a.as_deref().unwrap_or("(none)"),
                    b.as_deref().unwrap_or("(none)")
                )
            })
        })
        .collect()
}

/// The checkpoint path in `dir`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

fn encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '%' => out.push_str("%25"),
            ' ' => out.push_str("%20"),
            '\n' => out.push_str("%0A"),
            '\r' => out.push_str("%0D"),
            '\t' => out.push_str("%09"),
            c => out.push(c),
        }
    }
    out
}

fn decode(s: &str) -> String {
    s.replace("%20", " ")
        .replace("%0A", "\n")
        .replace("%0D", "\r")
        .replace("%09", "\t")
        .replace("%25", "%")
}

struct Writer(String);

impl Writer {
    /// `key n` and the bits of each value as 16 hex digits: what `format!(" {:016x}")` writes,
    /// without its allocation and formatting machinery (a checkpoint of the 442 run holds
    /// about 60 000 values, written every 5 us of the run).
    fn f64s(&mut self, key: &str, v: &[f64]) {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        self.0.push_str(&format!("{key} {}", v.len()));
        self.0.reserve(17 * v.len() + 1);
        let mut digits = [b' '; 17];
        for x in v {
            let bits = x.to_bits();
            for (k, d) in digits[1..].iter_mut().enumerate() {
                *d = HEX[((bits >> (60 - 4 * k)) & 0xf) as usize];
            }
            self.0
                .push_str(std::str::from_utf8(&digits).expect("ASCII hex digits"));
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
    fn text(&mut self, key: &str, x: &str) {
        self.0.push_str(&format!("{key} 1 {}\n", encode(x)));
    }
}

/// The checkpoint's text, checksum line included.
fn render(state: &RunState) -> String {
    let mut w = Writer(format!("{MAGIC} {VERSION}\n"));
    w.usize("configuration", state.configuration.len());
    for (k, (name, value)) in state.configuration.iter().enumerate() {
        w.text(&format!("config_name_{k}"), name);
        w.text(&format!("config_value_{k}"), value);
    }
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
    w.f64s("history", &state.history.rows.concat());
    w.usizes(
        "history_counts",
        &[state.history.stride, state.history.seen],
    );
    w.usizes(
        "csv_bytes",
        &[
            state.history_csv_bytes as usize,
            state.energy_csv_bytes as usize,
        ],
    );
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
    w.f64s("energy_face", &[e.face_power, e.face_heat]);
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
    integrator::write_integrator(&mut w, &state.integrator);
    w.0.push_str("end 0\n");
    let crc = crc32fast::hash(w.0.as_bytes());
    w.0.push_str(&format!("crc32 1 {crc:08x}\n"));
    w.0
}

/// Writes `state` to `dir/`[`FILE_NAME`] atomically (module docs).
///
/// # Errors
/// [`crate::ShearBandError::Io`] naming the path.
pub fn save(dir: &Path, state: &RunState) -> Result<PathBuf, crate::ShearBandError> {
    let text = render(state);
    let final_path = path(dir);
    let tmp = dir.join(format!("{FILE_NAME}.tmp"));
    let io = |p: &Path, e: std::io::Error| {
        crate::ShearBandError::Io(format!("checkpoint {}: {e}", p.display()))
    };
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(&tmp, e))?;
        f.write_all(text.as_bytes()).map_err(|e| io(&tmp, e))?;
        f.sync_all().map_err(|e| io(&tmp, e))?;
    }
    std::fs::rename(&tmp, &final_path).map_err(|e| io(&final_path, e))?;
    Ok(final_path)
}

struct Reader<'a> {
    items: HashMap<String, Vec<String>>,
    path: &'a Path,
}

impl Reader<'_> {
    fn bad(&self, why: impl Into<String>) -> CheckpointError {
        CheckpointError::Malformed {
            path: self.path.to_path_buf(),
            why: why.into(),
        }
    }
    fn tokens(&self, key: &str) -> Result<&[String], CheckpointError> {
        self.items
            .get(key)
            .map(Vec::as_slice)
            .ok_or_else(|| self.bad(format!("missing item {key:?}")))
    }
    fn f64s(&self, key: &str) -> Result<Vec<f64>, CheckpointError> {
        self.tokens(key)?
            .iter()
            .map(|t| {
                u64::from_str_radix(t, 16)
                    .map(f64::from_bits)
                    .map_err(|e| self.bad(format!("{key}: {t:?}: {e}")))
            })
            .collect()
    }
    fn usizes(&self, key: &str) -> Result<Vec<usize>, CheckpointError> {
        self.tokens(key)?
            .iter()
            .map(|t| {
                t.parse()
                    .map_err(|e| self.bad(format!("{key}: {t:?}: {e}")))
            })
            .collect()
    }
    fn fixed<T, const K: usize>(&self, v: Vec<T>, key: &str) -> Result<[T; K], CheckpointError> {
        let n = v.len();
        v.try_into()
            .map_err(|_| self.bad(format!("{key}: {n} values, expected {K}")))
    }
    fn f64(&self, key: &str) -> Result<f64, CheckpointError> {
        let [x] = self.fixed(self.f64s(key)?, key)?;
        Ok(x)
    }
    fn usize(&self, key: &str) -> Result<usize, CheckpointError> {
        let [x] = self.fixed(self.usizes(key)?, key)?;
        Ok(x)
    }
    fn text(&self, key: &str) -> Result<String, CheckpointError> {
        let [x] = self.fixed(self.tokens(key)?.to_vec(), key)?;
        Ok(decode(&x))
    }
    fn rows<const K: usize>(&self, key: &str) -> Result<Vec<[f64; K]>, CheckpointError> {
        let v = self.f64s(key)?;
        if v.len() % K != 0 {
            return Err(self.bad(format!("{key}: {} values, not rows of {K}", v.len())));
        }
        Ok(v.chunks(K)
            .map(|c| c.try_into().expect("chunks of K"))
            .collect())
    }
}

/// Checks the checksum line and splits the items.
fn parse<'a>(text: &str, path: &'a Path) -> Result<Reader<'a>, CheckpointError> {
    let bad = |why: &str| CheckpointError::Malformed {
        path: path.to_path_buf(),
        why: why.to_string(),
    };
    let body_end = text
        .trim_end_matches('\n')
        .rfind('\n')
        .map(|k| k + 1)
        .ok_or_else(|| bad("truncated (no checksum line)"))?;
    let (body, last) = text.split_at(body_end);
    let stored = last
        .trim_end()
        .strip_prefix("crc32 1 ")
        .and_then(|h| u32::from_str_radix(h, 16).ok())
        .ok_or_else(|| bad("truncated (no checksum line)"))?;
    let found = crc32fast::hash(body.as_bytes());
    if found != stored {
        return Err(CheckpointError::Corrupt {
            path: path.to_path_buf(),
            found,
            stored,
        });
    }
    let mut lines = body.lines();
    let head = lines.next().ok_or_else(|| bad("empty file"))?;
    let mut h = head.split_whitespace();
    if h.next() != Some(MAGIC) {
        return Err(bad("not a shear band checkpoint"));
    }
    let version: usize = h
        .next()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| bad("no version"))?;
    if !(OLDEST_VERSION..=VERSION).contains(&version) {
        return Err(CheckpointError::UnsupportedVersion {
            path: path.to_path_buf(),
            found: version,
            oldest: OLDEST_VERSION,
            newest: VERSION,
        });
    }
    let mut items = HashMap::new();
    let mut ended = false;
    for line in lines {
        let mut t = line.split_whitespace();
        let key = t.next().ok_or_else(|| bad("empty line"))?.to_string();
        let count: usize = t
            .next()
            .and_then(|c| c.parse().ok())
            .ok_or_else(|| bad(&format!("{key}: no count")))?;
        let values: Vec<String> = t.map(str::to_string).collect();
        if key == "end" {
            ended = true;
            break;
        }
        if values.len() != count {
            return Err(bad(&format!(
                "{key}: {} values, the line says {count}",
                values.len()
            )));
        }
        items.insert(key, values);
    }
    if !ended {
        return Err(bad("truncated (no end line)"));
    }
    Ok(Reader { items, path })
}

/// Reads the checkpoint in `dir` and checks that `config` wrote it (its final time may differ).
///
/// # Errors
/// [`CheckpointError`]: no checkpoint, a corrupted one (checksum), a truncated or unreadable
/// one, another format version, or one written by a different configuration (naming the
/// items that differ).
pub fn load(dir: &Path, config: &RunConfig) -> Result<RunState, CheckpointError> {
    let p = path(dir);
    let text = std::fs::read_to_string(&p).map_err(|e| CheckpointError::Missing {
        path: p.clone(),
        why: e.to_string(),
    })?;
    let r = parse(&text, &p)?;
    let configuration = read_configuration(&r, config)?;
    let onsets = read_onsets(&r)?;
    let history = read_history(&r)?;
    let [history_csv_bytes, energy_csv_bytes] = r.fixed(r.usizes("csv_bytes")?, "csv_bytes")?;
    let (snapshot_states, last_state) = read_states(&r)?;
    let energy = read_energy(&r)?;
    let integrator = integrator::read_integrator(&r)?;
    let arrivals = read_arrivals(&r)?;
    let last_output_us = r.f64("last_output_us")?;
    if config.t_end_us < last_output_us - 1e-9 {
        return Err(CheckpointError::EndBeforeCheckpoint {
            path: p,
            t_end_us: config.t_end_us,
            checkpoint_us: last_output_us,
        });
    }
    Ok(RunState {
        configuration,
        last_output_us,
        onsets,
        history,
        history_csv_bytes: history_csv_bytes as u64,
        energy_csv_bytes: energy_csv_bytes as u64,
        snapshot_states,
        last_state,
        energy,
        arrivals,
        integrator,
    })
}

/// The configuration items the checkpoint records ([`config_items`]), checked against
/// `config`'s.
///
/// # Errors
/// [`CheckpointError::Malformed`] for a missing or unreadable item,
/// [`CheckpointError::OtherConfiguration`] naming the items that differ.
fn read_configuration(
    r: &Reader<'_>,
    config: &RunConfig,
) -> Result<Vec<(String, String)>, CheckpointError> {
    let mut configuration = Vec::new();
    for k in 0..r.usize("configuration")? {
        configuration.push((
            r.text(&format!("config_name_{k}"))?,
            r.text(&format!("config_value_{k}"))?,
        ));
    }
    let now = config_items(config);
    if !configuration.iter().any(|(k, _)| k == "scheme") {
        // Written before the item existed: the scheme is part of the `discretisation` item,
        // which is still compared.
        if let Some(item) = now.iter().find(|(k, _)| k == "scheme") {
            configuration.push(item.clone());
        }
    }
    let diff = differences(&configuration, &now);
    if !diff.is_empty() {
        return Err(CheckpointError::OtherConfiguration {
            path: r.path.to_path_buf(),
            differences: diff,
        });
    }
    Ok(configuration)
}

/// The onsets located so far (a NaN time is an onset not yet found; a step count is stored
/// plus one, 0 for none).
///
/// # Errors
/// [`CheckpointError::Malformed`]: a missing item, or items of different lengths.
fn read_onsets(r: &Reader<'_>) -> Result<Vec<Onset>, CheckpointError> {
    let betas = r.f64s("onset_beta")?;
    let ts = r.f64s("onset_t_us")?;
    let steps = r.usizes("onset_steps")?;
    if ts.len() != betas.len() || steps.len() != betas.len() {
        return Err(r.bad("onsets of different lengths"));
    }
    Ok(betas
        .iter()
        .zip(&ts)
        .zip(&steps)
        .map(|((&beta, &t), &s)| Onset {
            beta,
            t_us: (!t.is_nan()).then_some(t),
            steps: s.checked_sub(1),
        })
        .collect())
}

/// The time history kept in memory: its rows of 7 and its counters.
///
/// # Errors
/// [`CheckpointError::Malformed`]: a missing item, or not rows of 7.
fn read_history(r: &Reader<'_>) -> Result<History, CheckpointError> {
    let [stride, seen] = r.fixed(r.usizes("history_counts")?, "history_counts")?;
    Ok(History {
        rows: r.rows::<7>("history")?,
        stride,
        seen,
    })
}

/// A time and an interleaved state.
type TimedState = (f64, Vec<f64>);

/// The snapshot states taken so far and the state of the last output, if any.
///
/// # Errors
/// [`CheckpointError::Malformed`] for a missing or unreadable item.
fn read_states(r: &Reader<'_>) -> Result<(Vec<TimedState>, Option<TimedState>), CheckpointError> {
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
    Ok((snapshot_states, last_state))
}

/// The energy balance. A checkpoint without the held face's item (written before it was
/// saved) had no held face: its power and heat are zero.
///
/// # Errors
/// [`CheckpointError::Malformed`]: a missing item, or one with another number of values.
fn read_energy(r: &Reader<'_>) -> Result<EnergyLedger, CheckpointError> {
    let [e0, t, power, work, exchanged, kinetic, elastic, thermal] =
        r.fixed(r.f64s("energy_scalars")?, "energy_scalars")?;
    let [dissipation_power, dissipated] =
        r.fixed(r.f64s("energy_dissipation")?, "energy_dissipation")?;
    let [face_power, face_heat] = match r.items.contains_key("energy_face") {
        true => r.fixed(r.f64s("energy_face")?, "energy_face")?,
        false => [0.0, 0.0],
    };
    Ok(EnergyLedger {
        face_power,
        face_heat,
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
    })
}

/// The front's arrivals: one row of arrival times per threshold.
///
/// # Errors
/// [`CheckpointError::Malformed`]: a missing item, or arrivals that are not one row per
/// threshold.
fn read_arrivals(r: &Reader<'_>) -> Result<FrontArrivals, CheckpointError> {
    let front_betas = r.f64s("front_betas")?;
    let flat = r.f64s("front_arrivals")?;
    let per = if front_betas.is_empty() {
        0
    } else {
        flat.len() / front_betas.len()
    };
    if per * front_betas.len() != flat.len() {
        return Err(r.bad("front_arrivals: not one row per threshold"));
    }
    Ok(FrontArrivals {
        arrivals: flat.chunks(per.max(1)).map(<[f64]>::to_vec).collect(),
        betas: front_betas,
        last_t: r.f64("front_last_t")?,
        last_rates: r.f64s("front_last_rates")?,
    })
}
