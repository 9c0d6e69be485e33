//! A whole run: the model integrated by BDF or Radau IIA ([`TimeIntegrator`]) to a final time, each output time handed to
//! the [`Observer`]s (time history at `y = 0`, energy balance, front arrivals,
//! snapshots; each writes its CSV file as the run goes), the onset events located, checkpoints
//! written on a clock and on request, and the [`RunSummary`] computed at the end from
//! what the observers collected.
//!
//! The spatial discretisation is [`RunConfig::method`]: MSPH ([`RunConfig::paper`]) or the
//! finite element reference ([`RunConfig::fe`]), both the same [`ShearBand`](crate::model::ShearBand) model.
//!
//! The integrator is never stopped at the final time: output times are interpolated inside
//! its steps, so that the sequence of steps does not depend on the final time, and a run
//! continued from its final checkpoint to a later final time gives, bit for bit, the run made
//! to that time in one go.
//!
//! With [`RunConfig::refine`] the layout is refined around the band as it narrows (the
//! criterion, the new layout and the remap: [`TRIGGER`], [`OVERSHOOT`], [`ZONE`], [`GRADING`]
//! and `run/refine.rs`): after the outputs of the output time where it is due, every unknown is
//! remapped, the model rebuilt and the integrator restarted there (Radau from its first step,
//! BDF from order 1), so that the next output time is the next of the list, none lost or
//! repeated; the energy the remap changes is booked in [`RunSummary::remap_energy`]. Such a
//! run writes no checkpoint and refuses `resume` (a checkpoint does not carry the layout).

mod integrator;
mod observers;
mod outdir;
mod preflight;
mod progress;
mod refine;
mod summary;

pub use crate::config::{
    paper_snapshot_times_us, Method, OutputTimes, RunConfig, TimeIntegrator, DEFAULT_PRIMARY_BETA,
    FE_NODES,
};
pub use integrator::{
    bdf_options, radau_options, RunIntegrator, RADAU_CONDENSE_MAX_ENTRIES, RADAU_JACOBIAN_RATE,
    RADAU_REFACTOR_RATIO,
};
pub use observers::{
    ArrivalLog, EnergyLog, HistoryLog, Observer, OnsetLog, Output, SnapshotLog, ARRIVALS_FILE,
    ENERGY_FILE, HISTORY_FILE,
};
pub use outdir::{is_run_file, prepare_out_dir, MANIFEST_FILE};
pub use preflight::{
    elastic_spectrum_of, fast_elastic_spectrum, preflight, sparse_elastic_spectrum, support_check,
    Warning, DENSE_CHECK_PARTICLES, SUPPORT_LIMIT,
};
pub use progress::{Progress, Rate, RateMonitor};
pub use refine::{GRADING, OVERSHOOT, TRIGGER, ZONE};
pub use summary::{
    RunSummary, Work, BAND_WIDTH_AT_US, CORE_Y, JUMPS_AFTER_US, JUMPS_BEFORE_US, JUMP_GAUGES_Y,
    RESOLVED_PEAK_INTERVALS, WAVE_WINDOW_US,
};

pub use crate::state::{History, IntegratorSnapshot};

use crate::checkpoint;
use crate::energy::EnergyLedger;
use crate::measure::{t_asb, FrontArrivals, Snapshot};
use crate::state::{LayoutState, RunState};
use crate::ShearBandError;
use msph::ode::{Advance, Integrator, OdeError, Stats};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use summary::{summarize, Collected, Ending};

/// The solution at `t`, advancing `integ` (BDF or Radau) as needed; every event located on the
/// way is passed to `on_event(index, t, rising, steps so far)`.
///
/// An output time inside the last step is interpolated: [`Integrator::advance_to`] refuses times
/// behind the point up to which it has searched for events (an event in the rest of that step
/// is still located by the next call). At `t = t0` before the first step the initial state is
/// returned.
///
/// # Errors
/// The integrator's.
pub fn solution_at<I: Integrator + ?Sized>(
    bdf: &mut I,
    t: f64,
    on_event: &mut dyn FnMut(usize, f64, bool, usize),
) -> Result<Vec<f64>, OdeError> {
    if bdf.stats().steps == 0 && t <= bdf.t() {
        return Ok(bdf.y().to_vec());
    }
    if t <= bdf.t() {
        let mut u = vec![0.0; bdf.y().len()];
        if bdf.interpolate(t, &mut u).is_ok() {
            return Ok(u);
        }
    }
    loop {
        match bdf.advance_to(t)? {
            Advance::Reached { y, .. } => return Ok(y),
            Advance::Event {
                index, t, rising, ..
            } => on_event(index, t, rising, bdf.stats().steps),
        }
    }
}

/// How a run is checkpointed, resumed and stopped ([`run_controlled`]).
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct RunControl {
    /// Write a checkpoint at the first output time at least this much simulated time (us)
    /// after the last one.
    pub checkpoint_every_us: Option<f64>,
    /// Write a checkpoint at the first output time at least this many wall-clock seconds after
    /// the last one (after localisation simulated time crawls: this is the useful cadence).
    pub checkpoint_every_s: Option<f64>,
    /// Continue from the checkpoint in the output directory instead of starting at `t = 0`.
    pub resume: bool,
    /// Remove another run's files from the output directory instead of refusing it
    /// ([`prepare_out_dir`]).
    pub replace: bool,
    /// Checked at every output time: when set, the run writes a checkpoint and returns its
    /// summary so far with [`RunSummary::stopped`] set (for Ctrl-C and SIGTERM).
    pub stop: Option<Arc<AtomicBool>>,
    /// The resolved scene of the run, written into the output directory as [`SCENE_FILE`] once
    /// it is prepared, so that the folder says how to rerun it.
    pub scene: Option<String>,
}

/// The file that holds the resolved scene of the run that wrote a folder.
pub const SCENE_FILE: &str = "scene.toml";

impl RunControl {
    /// Checkpoints every `every_us` simulated microseconds and `every_s` wall seconds (either
    /// may be `None`), resuming or not, stopped by `stop`.
    pub fn new(
        every_us: Option<f64>,
        every_s: Option<f64>,
        resume: bool,
        stop: Option<Arc<AtomicBool>>,
    ) -> Self {
        Self {
            checkpoint_every_us: every_us,
            checkpoint_every_s: every_s,
            resume,
            replace: false,
            stop,
            scene: None,
        }
    }

    /// The same, writing `scene` (a resolved scene as TOML) into the output directory.
    pub fn with_scene(self, scene: String) -> Self {
        Self {
            scene: Some(scene),
            ..self
        }
    }

    /// The same, replacing another run's files in the output directory.
    pub fn replacing(self, replace: bool) -> Self {
        Self { replace, ..self }
    }

    fn checkpoints(&self) -> bool {
        self.checkpoint_every_us.is_some()
            || self.checkpoint_every_s.is_some()
            || self.stop.is_some()
    }

    fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
    }
}

/// Runs `config`, calling `progress` at every output time: [`run_controlled`] without
/// checkpoints.
///
/// # Errors
/// See [`run_controlled`].
pub fn run(
    config: &RunConfig,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunSummary, ShearBandError> {
    run_controlled(config, &RunControl::default(), progress)
}

/// A run in progress: the integrator, the observers, the checkpoint clock.
struct Session {
    integ: RunIntegrator,
    /// The work of the integrators the refinements replaced.
    prior: Stats,
    /// Wall seconds spent in the measurements and outputs of the output times.
    output_s: f64,
    collected: Collected,
    last_output_us: f64,
    checkpoint_dir: Option<PathBuf>,
    checkpoints_written: usize,
    last_checkpoint: (f64, Instant),
}

impl Session {
    /// A fresh run, or the one continued from the checkpoint in the output directory.
    fn open(config: &RunConfig, control: &RunControl) -> Result<Self, ShearBandError> {
        let checkpoint_dir = match (&config.out_dir, control.checkpoints() || control.resume) {
            (Some(dir), true) => Some(dir.clone()),
            (None, true) => {
                return Err(ShearBandError::OutputFolder {
                    path: PathBuf::new(),
                    why: "checkpoints and --resume need an output folder (--out)".into(),
                })
            }
            (_, false) => None,
        };
        if control.resume && config.refine.is_some() {
            return Err(ShearBandError::NotServed {
                what: "--resume of a run that refines its layout",
                fix: "the checkpoint does not carry the refined layout yet: rerun from the start, \
                      or resume with --refine false a run made without it",
            });
        }
        if config.refine.is_some() && config.method.discretisation().is_none() {
            return Err(refine::not_served());
        }
        let resumed = match (&checkpoint_dir, control.resume) {
            (Some(dir), true) => Some(checkpoint::load(dir, config)?),
            _ => None,
        };
        prepare_out_dir(config, control.resume, control.replace)?;
        if let (Some(dir), Some(scene), false) = (&config.out_dir, &control.scene, control.resume) {
            let path = dir.join(SCENE_FILE);
            std::fs::write(&path, scene).map_err(|e| ShearBandError::OutputFolder {
                path: dir.clone(),
                why: format!("cannot write {}: {e}", path.display()),
            })?;
        }
        let model = config.model()?;
        let integration = |e: OdeError| ShearBandError::Integration(e.to_string());
        let dir = config.out_dir.as_deref();
        let snapshots = |states, last| SnapshotLog {
            states,
            taken: Vec::new(),
            last,
            dir: config.out_dir.clone(),
        };
        let arrivals = |arrivals| ArrivalLog {
            arrivals,
            armed_from_us: config.onset_armed_from_us,
        };
        let (integ, collected, last_output_us) = match resumed {
            Some(st) => {
                let integ = RunIntegrator::from_snapshot(config, model, st.integrator)?;
                let collected = Collected {
                    onsets: OnsetLog {
                        onsets: st.onsets,
                        armed_from_us: config.onset_armed_from_us,
                    },
                    history: HistoryLog::open(st.history, dir, Some(st.history_csv_bytes))?,
                    energy: EnergyLog::open(st.energy, dir, Some(st.energy_csv_bytes))?,
                    arrivals: arrivals(st.arrivals),
                    snapshots: snapshots(st.snapshot_states, st.last_state),
                    layout: LayoutState {
                        positions: config.layout.clone(),
                        refinements: Vec::new(),
                    },
                };
                (integ, collected, st.last_output_us)
            }
            None => {
                let u0 = model.initial_state(&config.initial);
                let ledger = EnergyLedger::new(&model, 0.0, &u0)?;
                let collected = Collected {
                    onsets: OnsetLog::new(&config.betas, config.onset_armed_from_us),
                    history: HistoryLog::open(History::new(), dir, None)?,
                    energy: EnergyLog::open(ledger, dir, None)?,
                    arrivals: arrivals(FrontArrivals::new(&config.betas, config.layout.len())),
                    snapshots: snapshots(Vec::new(), None),
                    layout: LayoutState {
                        positions: config.layout.clone(),
                        refinements: Vec::new(),
                    },
                };
                let integ = RunIntegrator::new(config, model, &u0).map_err(integration)?;
                (integ, collected, f64::NEG_INFINITY)
            }
        };
        Ok(Self {
            integ,
            prior: Stats::default(),
            output_s: 0.0,
            collected,
            last_output_us,
            checkpoint_dir,
            checkpoints_written: 0,
            last_checkpoint: (last_output_us, Instant::now()),
        })
    }

    /// Advances to the output time `t_us` and hands the output to every observer; an
    /// integrator failure is returned as `Ok(Err(message))`.
    fn output(
        &mut self,
        t_us: f64,
        is_snapshot: bool,
    ) -> Result<Result<Snapshot, String>, ShearBandError> {
        let scales = *self.integ.get().system().scales();
        let t = scales.t_from_us(t_us);
        let onsets = &mut self.collected.onsets;
        let prior = self.prior.steps;
        let u = match solution_at(self.integ.get_mut(), t, &mut |i, te, rising, steps| {
            onsets.event(i, scales.t_us(te), rising, prior + steps)
        }) {
            Ok(u) => u,
            Err(e) => {
                let detail = self
                    .integ
                    .get()
                    .system()
                    .last_error()
                    .map(|e| format!("; last refusal: {e}"))
                    .unwrap_or_default();
                return Ok(Err(format!("{e}{detail}")));
            }
        };
        let clock = Instant::now();
        let model = self.integ.get().system();
        let snapshot = Snapshot::new(model, t, &u)?;
        let out = Output {
            model,
            t,
            t_us,
            u: &u,
            snapshot: &snapshot,
            is_snapshot,
        };
        let c = &mut self.collected;
        let observers: [&mut dyn Observer; 4] = [
            &mut c.history,
            &mut c.energy,
            &mut c.arrivals,
            &mut c.snapshots,
        ];
        for o in observers {
            o.observe(&out)?;
        }
        self.output_s += clock.elapsed().as_secs_f64();
        self.last_output_us = t_us;
        Ok(Ok(snapshot))
    }

    /// Writes a checkpoint (without a checkpoint folder, nothing; nor for a run that refines
    /// its layout, whose checkpoint would not carry it).
    fn save(&mut self, config: &RunConfig) -> Result<(), ShearBandError> {
        let Some(dir) = &self.checkpoint_dir else {
            return Ok(());
        };
        if config.refine.is_some() {
            return Ok(());
        }
        let c = &self.collected;
        let st = RunState {
            configuration: checkpoint::config_items(config),
            last_output_us: self.last_output_us,
            onsets: c.onsets.onsets.clone(),
            history: c.history.history.clone(),
            history_csv_bytes: c.history.csv_bytes(),
            energy_csv_bytes: c.energy.csv_bytes(),
            snapshot_states: c.snapshots.states.clone(),
            last_state: c.snapshots.last.clone(),
            energy: c.energy.ledger.clone(),
            arrivals: c.arrivals.arrivals.clone(),
            integrator: self.integ.snapshot(),
        };
        checkpoint::save(dir, &st)?;
        self.checkpoints_written += 1;
        self.last_checkpoint = (self.last_output_us, Instant::now());
        Ok(())
    }

    /// The integrator's work so far, the replaced integrators' included.
    fn stats(&self) -> Stats {
        let (mut s, c) = (self.prior.clone(), self.integ.get().stats());
        s.steps += c.steps;
        s.rejected_steps += c.rejected_steps;
        s.rhs_calls += c.rhs_calls;
        s.jac_evals += c.jac_evals;
        s.factorizations += c.factorizations;
        s.newton_iters += c.newton_iters;
        s
    }

    /// Refines the layout if [`RunConfig::refine`] asks at the output `snapshot` (module
    /// [`refine`]): every unknown remapped, the model rebuilt, the integrator restarted at the
    /// output time (the next output is the next in the list: none lost or repeated), the
    /// energy balance, the front's arrivals and the last state moved to the new layout.
    fn refine_if_due(
        &mut self,
        config: &RunConfig,
        t_us: f64,
        snapshot: &Snapshot,
    ) -> Result<(), ShearBandError> {
        let Some(crit) = config.refine.filter(|_| t_us >= config.onset_armed_from_us) else {
            return Ok(());
        };
        let Some(target) = refine::request(&crit, snapshot) else {
            return Ok(());
        };
        let Some((t, u)) = self.collected.snapshots.last.clone() else {
            return Ok(());
        };
        let model = self.integ.get().system();
        let Some(r) = refine::refine(config, model, &u, &target, &crit)? else {
            return Ok(());
        };
        self.prior = self.stats();
        let c = &mut self.collected;
        // The balance continues on the new layout; the remap's change is booked apart.
        let ledger = &mut c.energy.ledger;
        ledger.weights = crate::energy::quadrature_weights(&r.model)?;
        ledger.record(&r.model, t, &r.u);
        let arrivals = &mut c.arrivals.arrivals;
        for a in arrivals.arrivals.iter_mut() {
            *a = r
                .origin
                .iter()
                .map(|o| o.map_or(f64::NAN, |i| a[i]))
                .collect();
        }
        if !arrivals.last_rates.is_empty() {
            arrivals.last_rates = r.model.stress_rates_over_mu(&r.u)?;
        }
        c.snapshots.last = Some((t, r.u.clone()));
        c.layout.positions = r.model.positions().to_vec();
        c.layout.refinements.push(crate::state::Refinement {
            t_us,
            added: r.added,
            particles: r.model.particles(),
            energy: r.energy,
        });
        self.integ = RunIntegrator::restart(config, r.model, t, &r.u)
            .map_err(|e| ShearBandError::Integration(e.to_string()))?;
        Ok(())
    }

    /// Whether the checkpoint clock of `control` is due at the last output.
    fn checkpoint_due(&self, control: &RunControl) -> bool {
        let (t_us, wall) = self.last_checkpoint;
        control
            .checkpoint_every_us
            .is_some_and(|dt| self.last_output_us >= t_us + dt)
            || control
                .checkpoint_every_s
                .is_some_and(|dt| wall.elapsed().as_secs_f64() >= dt)
    }
}

/// Runs `config`, calling `progress` at every output time, with the checkpoints, resumption
/// and stop flag of `control` ([`crate::checkpoint`]).
///
/// The output folder is prepared by [`prepare_out_dir`] (a folder holding another run's files
/// is refused unless [`RunControl::replace`]). An integrator failure after the start (e.g. the
/// flow stress vanishing everywhere the integrator tries) ends the run early: the summary is
/// returned with `failure` set and the measurements that the snapshots reached allow. The CSV
/// files hold every output time processed, each row flushed as written. With checkpoints, one
/// is written periodically, when the stop flag is seen, and at the end of a run that completes
/// (so that it can be continued to a later end time); a failure leaves the last periodic one.
/// Memory does not grow with the final time: the output times are generated as the run goes
/// ([`OutputTimes`]) and the history kept in memory is bounded ([`History`]).
///
/// A resumed run restores the integrator bit for bit ([`RunIntegrator::from_snapshot`]) and the run's
/// state exactly (see [`crate::checkpoint`]), so it gives the same results, to the last bit,
/// as the uninterrupted run with the same configuration, also when resumed to a later end
/// time than the first run's (module docs). Its [`RunSummary::wall_s`] and the progress calls
/// cover this session only.
///
/// # Errors
/// Bad configuration (layout, kernel, parameters), an integrator that cannot start, output
/// that cannot be written, an output folder holding another run, checkpoints asked for
/// without an output directory, a missing, corrupted or mismatched checkpoint on resume, or a
/// final time before the checkpoint's.
pub fn run_controlled(
    config: &RunConfig,
    control: &RunControl,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunSummary, ShearBandError> {
    let start = Instant::now();
    config.validate()?;
    let mut session = Session::open(config, control)?;
    let resumed_from_us = control.resume.then_some(session.last_output_us);
    let (mut failure, mut stopped) = (None, false);
    for (t_us, is_snapshot) in config.output_times(session.last_output_us) {
        let snapshot = match session.output(t_us, is_snapshot)? {
            Ok(s) => s,
            Err(message) => {
                failure = Some(message);
                break;
            }
        };
        progress(&Progress {
            t_us,
            t_end_us: config.t_end_us,
            s0: snapshot.s[0],
            steps: session.stats().steps,
            wall_s: start.elapsed().as_secs_f64(),
        });
        if control.stop_requested() {
            session.save(config)?;
            stopped = true;
            break;
        }
        if session.checkpoint_due(control) {
            session.save(config)?;
        }
        session.refine_if_due(config, t_us, &snapshot)?;
        let asb = t_asb(&session.collected.onsets.onsets, config.primary_beta);
        if let (Some(margin), Some(t_asb)) = (config.stop_after_asb_us, asb)
            && t_us >= t_asb + margin
        {
            break;
        }
    }
    if failure.is_none() && !stopped && control.checkpoints() {
        session.save(config)?;
    }
    let ending = Ending {
        failure,
        stopped,
        resumed_from_us,
        checkpoints_written: session.checkpoints_written,
        wall_s: start.elapsed().as_secs_f64(),
        output_s: session.output_s,
    };
    let stats = session.stats();
    summarize(
        config,
        session.integ.get().system(),
        &stats,
        session.collected,
        ending,
    )
}
