//! A whole run: the model integrated by [`Bdf`] to a final time, with the time history at
//! `y = 0` and spatial snapshots written as the run goes, the onset events located, and the
//! measurements of [`super::measure`] taken at the end.
//!
//! The spatial discretisation is [`RunConfig::method`]: MSPH ([`RunConfig::paper`]) or the
//! finite element reference ([`RunConfig::fe`]), both the same [`ShearBand`] model.

use super::checkpoint::{self, RunState};
use super::energy::{EnergyLedger, ENERGY_HEADER};
use super::fe::fe_mesh;
use super::layout::paper_layout;
use super::measure::{
    gauge_jumps, wave_speed, FrontArrivals, GaugeJumps, Onset, Snapshot, WaveSpeed, FRONT_GAUGES_Y,
};
use super::model::{Discretisation, ShearBand, ShearOperators, DEFAULT_BETAS};
use super::output::{history_row, write_snapshot, CsvWriter, HISTORY_HEADER};
use super::{units, InitialConditions, Material, ShearBandError};
use msph::ode::{Advance, Bdf, BdfOptions, OdeError, OdeSystem, Tolerance};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The solution at `t`, advancing `bdf` as needed; every event located on the way is passed
/// to `on_event(index, t, rising, steps so far)`.
///
/// An output time inside the last step is interpolated: [`Bdf::advance_to`] refuses times
/// behind the point up to which it has searched for events (an event in the rest of that step
/// is still located by the next call). At `t = t0` before the first step the initial state is
/// returned.
///
/// # Errors
/// The integrator's.
pub fn solution_at<S: OdeSystem>(
    bdf: &mut Bdf<S>,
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

/// The spatial discretisation of a run: which operators `s -> s_y`, `v -> v_y` and
/// `theta -> theta_yy` the one model ([`ShearBand`]) uses on the points [`RunConfig::layout`].
/// Everything else (unknowns, material law, initial and boundary conditions, output,
/// measurements) is shared.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// MSPH on the particles ([`ShearOperators::new`]): kernel, `h` factor, pair rule,
    /// boundary volumes.
    Msph(Discretisation),
    /// The Galerkin linear finite elements of [`super::fe`] with nodes at the points
    /// ([`ShearOperators::finite_element`]), e.g. the graded meshes of Eq. 3.23 built by
    /// [`RunConfig::fe`].
    FiniteElement,
}

impl Method {
    /// The MSPH discretisation (`None` for the finite elements).
    pub fn discretisation(&self) -> Option<&Discretisation> {
        match self {
            Self::Msph(d) => Some(d),
            Self::FiniteElement => None,
        }
    }

    /// A short name: `msph` or `fe`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Msph(_) => "msph",
            Self::FiniteElement => "fe",
        }
    }
}

/// The number of nodes of the paper's FE meshes (Eq. 3.23).
pub const FE_NODES: usize = 201;

/// Everything a run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// The points (sorted, from 0 to 1): the MSPH particles or the FE nodes.
    pub layout: Vec<f64>,
    /// The material (Eq. 3.22 by default).
    pub material: Material,
    /// The spatial discretisation on [`Self::layout`].
    pub method: Method,
    /// The initial conditions (Eq. 3.19 by default).
    pub initial: InitialConditions,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Absolute tolerance of the integrator (every component).
    pub atol: f64,
    /// The final time, microseconds.
    pub t_end_us: f64,
    /// The interval of the time history at `y = 0`, microseconds.
    pub history_interval_us: f64,
    /// From this time on the history interval is [`Self::fine_history_interval_us`].
    pub fine_history_from_us: f64,
    /// The history interval around localisation, microseconds.
    pub fine_history_interval_us: f64,
    /// The times of the spatial snapshots, microseconds (sorted).
    pub snapshot_times_us: Vec<f64>,
    /// The onset thresholds `beta` (see [`super::model::DEFAULT_BETAS`]).
    pub betas: Vec<f64>,
    /// The threshold that defines `t_ASB` (one of [`Self::betas`]).
    pub primary_beta: f64,
    /// Onset crossings before this time (us) are ignored: the elastic transient of the initial
    /// state (NOTES) is not the band (default 10 us; no crossing was seen before 60 us with
    /// `max_order = 2`).
    pub onset_armed_from_us: f64,
    /// Where to write CSV files (`None`: nothing is written).
    pub out_dir: Option<PathBuf>,
    /// The integrator's step budget.
    pub max_steps: usize,
    /// The largest BDF order (default 2; see [`RunConfig::paper`]).
    pub max_order: usize,
    /// End the run at the first output time this long (us) after `t_ASB` (`None`, the
    /// default: run to [`Self::t_end_us`]). For studies of `t_ASB` alone, where the
    /// post-localisation phase is only cost.
    pub stop_after_asb_us: Option<f64>,
}

/// The snapshot times of the paper's figures: 0, 20, 40 us and every 0.1 us from 60.5 to
/// 61.5 us.
pub fn paper_snapshot_times_us() -> Vec<f64> {
    let mut t = vec![0.0, 20.0, 40.0];
    t.extend((0..=10).map(|k| 60.5 + 0.1 * k as f64));
    t
}

/// The window of snapshots over which the unloading front is tracked (Fig. 2(c)), us.
pub const WAVE_WINDOW_US: (f64, f64) = (60.6, 61.3);
/// The core where [`RunSummary::odd_even_v`] is measured: the uniformly spaced fine part of the
/// 442-particle layout (150 spacings of 2e-5).
pub const CORE_Y: f64 = 0.003;
/// The snapshot time at which the band width is measured (Fig. 3(a)), us.
pub const BAND_WIDTH_AT_US: f64 = 60.8;
/// The gauges at which the jumps across the front are measured ([`gauge_jumps`]): far enough
/// from the band for the front to have formed, near enough for the wave reflected at `y = 1` to
/// be still on its way back at [`JUMPS_AFTER_US`].
pub const JUMP_GAUGES_Y: (f64, f64) = (0.3, 0.5);
/// The snapshot before the front reaches the gauges (it is at `y ~ 0.14` then), us.
pub const JUMPS_BEFORE_US: f64 = 60.5;
/// The snapshot after it has passed them, before the reflected wave returns (at `y = 0.5`
/// about 61.6 us), us.
pub const JUMPS_AFTER_US: f64 = 61.3;
/// The default onset threshold: the stress at `y = 0` falling at 10 times the elastic loading
/// rate `mu`. Before the band the stress there softens at about `0.5 mu`; the steepest part of
/// the collapse reaches about `60 mu` (442 particles), so `beta = 10` marks the start of the
/// 0.1 us collapse the paper describes (Sec. 3.2); see `measure::t_asb` and the run's
/// sensitivity table.
pub const DEFAULT_PRIMARY_BETA: f64 = 10.0;

impl RunConfig {
    /// The paper's run with `particles` particles (Eq. 3.25), `rtol = atol = 1e-7` (Sec. 3.2),
    /// to 61.5 us.
    ///
    /// # Errors
    /// For a number of particles Eq. 3.25 does not give.
    pub fn paper(particles: usize) -> Result<Self, ShearBandError> {
        Ok(Self {
            layout: paper_layout(particles)?,
            material: Material::paper(),
            method: Method::Msph(Discretisation::default()),
            initial: InitialConditions::default(),
            rtol: 1e-7,
            atol: 1e-7,
            t_end_us: 61.5,
            history_interval_us: 0.1,
            fine_history_from_us: 60.0,
            fine_history_interval_us: 0.002,
            snapshot_times_us: paper_snapshot_times_us(),
            betas: DEFAULT_BETAS.to_vec(),
            primary_beta: DEFAULT_PRIMARY_BETA,
            onset_armed_from_us: 10.0,
            out_dir: None,
            max_steps: 2_000_000,
            max_order: 2,
            stop_after_asb_us: None,
        })
    }

    /// The paper's finite element reference (Sec. 3.2): Galerkin linear elements on the
    /// [`FE_NODES`]-node mesh `y_n = ((n - 1) / 200)^p` of Eq. 3.23, otherwise as
    /// [`Self::paper`] (tolerances, outputs, thresholds) except the largest BDF order, 3.
    ///
    /// Order 3, not 5: the FE system has nearly imaginary eigenvalues up to ~1e15 (elements of
    /// 3e-12 at the band centre), and over the long runs of weaker softening BDF4-5 let a
    /// spurious oscillation grow at the centre nodes that looks like a collapse: with a = 0.15
    /// order 5 crossed the onset thresholds beta = 3, 10 and 30 within 0.0003 us at 695.89 us
    /// (order 3: a gradual onset at 711.47 us, MSPH 711.35), with a = 0.25 at 290.28 us
    /// (order 3: 295.21 us) and then stalled at steps of 3e-15. At the paper's a = 0.4973 the
    /// two orders agree (60.4235 / 60.4239 us at rtol 1e-7) at the same cost.
    ///
    /// # Errors
    /// `p < 1` or not finite.
    pub fn fe(p: f64) -> Result<Self, ShearBandError> {
        Ok(Self {
            layout: fe_mesh(FE_NODES, p)?,
            method: Method::FiniteElement,
            max_order: 3,
            ..Self::paper(442)?
        })
    }

    /// The MSPH discretisation, to modify (`None` for the finite elements).
    pub fn discretisation_mut(&mut self) -> Option<&mut Discretisation> {
        match &mut self.method {
            Method::Msph(d) => Some(d),
            Method::FiniteElement => None,
        }
    }

    /// The model this configuration describes, with its onset thresholds.
    ///
    /// # Errors
    /// Bad material parameters, layout or kernel, or an operator build failure.
    pub fn model(&self) -> Result<ShearBand, ShearBandError> {
        let ops = match &self.method {
            Method::Msph(d) => ShearOperators::new(&self.layout, d)?,
            Method::FiniteElement => ShearOperators::finite_element(&self.layout)?,
        };
        Ok(ShearBand::from_operators(&self.layout, self.material, ops)?
            .with_event_thresholds(&self.betas))
    }

    fn output_times_us(&self) -> Vec<(f64, bool)> {
        let mut times: Vec<(f64, bool)> = Vec::new();
        let mut k = 0usize;
        loop {
            let t = k as f64 * self.history_interval_us;
            if t >= self.fine_history_from_us.min(self.t_end_us) {
                break;
            }
            times.push((t, false));
            k += 1;
        }
        let t0 = self.fine_history_from_us.min(self.t_end_us);
        let mut k = 0usize;
        loop {
            let t = t0 + k as f64 * self.fine_history_interval_us;
            if t > self.t_end_us + 1e-9 {
                break;
            }
            times.push((t, false));
            k += 1;
        }
        for &t in &self.snapshot_times_us {
            if t <= self.t_end_us + 1e-9 {
                times.push((t, true));
            }
        }
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Merge times closer than 1e-9 us, keeping the snapshot flag.
        let mut merged: Vec<(f64, bool)> = Vec::with_capacity(times.len());
        for (t, snap) in times {
            match merged.last_mut() {
                Some(last) if (t - last.0).abs() < 1e-9 => last.1 |= snap,
                _ => merged.push((t, snap)),
            }
        }
        merged
    }
}

/// What the progress callback is told at every output time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time, us.
    pub t_us: f64,
    /// The final time, us.
    pub t_end_us: f64,
    /// The stress at `y = 0`.
    pub s0: f64,
    /// Integrator steps so far.
    pub steps: usize,
}

/// The integrator's work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side calls (all).
    pub rhs_calls: usize,
    /// Jacobian evaluations.
    pub jac_evals: usize,
    /// LU factorisations.
    pub factorizations: usize,
    /// Newton iterations.
    pub newton_iters: usize,
    /// Steps taken before `t_ASB` (`None` if not located).
    pub steps_before_asb: Option<usize>,
}

/// The results of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Number of particles.
    pub particles: usize,
    /// `t_ASB` at the primary threshold, us ([`super::measure::t_asb`]).
    pub t_asb_us: Option<f64>,
    /// Every threshold's onset, for the sensitivity of `t_ASB`.
    pub onsets: Vec<Onset>,
    /// The speed of the leading edge of the unloading front: the arrivals at the primary
    /// threshold ([`FrontArrivals`]) at the particles in [`FRONT_GAUGES_Y`] (`None` without a
    /// band).
    pub wave_speed: Option<WaveSpeed>,
    /// The same for every threshold of [`RunConfig::betas`]: `(beta, speed)`.
    pub wave_speeds: Vec<(f64, Option<f64>)>,
    /// The mid-jump (50 %) crossing's speed over [`WAVE_WINDOW_US`] ([`wave_speed`]; reads low).
    pub wave_mid: Option<WaveSpeed>,
    /// The front's arrival at every particle.
    pub arrivals: FrontArrivals,
    /// The jumps across the front at the gauges [`JUMP_GAUGES_Y`] between [`JUMPS_BEFORE_US`]
    /// and [`JUMPS_AFTER_US`] ([`gauge_jumps`]).
    pub jumps: Option<GaugeJumps>,
    /// `Delta s / (rho C)` with `C = sqrt(mu / rho)`, to compare with the measured `Delta v`.
    pub delta_v_predicted: Option<f64>,
    /// Band width at [`BAND_WIDTH_AT_US`], 40 % of the peak temperature, um.
    pub band_width_peak_um: Option<f64>,
    /// Band width at [`BAND_WIDTH_AT_US`], 40 % of the rise above `theta(y = 1)`, um.
    pub band_width_rise_um: Option<f64>,
    /// The largest plastic strain at the final time.
    pub peak_plastic_strain: f64,
    /// The odd-even amplitude of `v` in the core `y <= CORE_Y` at the final time
    /// ([`Snapshot::odd_even_amplitude`]).
    pub odd_even_v: f64,
    /// The largest temperature rise at the final time, degrees C.
    pub peak_temperature_c: f64,
    /// The time reached, us (the final time unless the run failed).
    pub t_reached_us: f64,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
    /// Wall-clock time, s (model build and integration, outputs included).
    pub wall_s: f64,
    /// The integrator's work.
    pub work: Work,
    /// The snapshots taken.
    pub snapshots: Vec<Snapshot>,
    /// The time history at `y = 0` (rows of [`HISTORY_HEADER`]).
    pub history: Vec<[f64; 7]>,
    /// The energy balance at the last output time ([`super::energy`]).
    pub energy: EnergyLedger,
    /// Its residual relative to the energy exchanged at the boundary,
    /// [`EnergyLedger::relative_residual`].
    pub conservation_residual: f64,
    /// Whether the run was stopped by [`RunControl::stop`] (a checkpoint was written).
    pub stopped: bool,
    /// The output time the run was resumed after, us (`None`: started at 0).
    pub resumed_from_us: Option<f64>,
    /// Checkpoints written in this session.
    pub checkpoints_written: usize,
}

/// How a run is checkpointed, resumed and stopped ([`run_controlled`]).
#[derive(Clone, Debug, Default)]
pub struct RunControl {
    /// Write a checkpoint at the first output time at least this much simulated time (us)
    /// after the last one.
    pub checkpoint_every_us: Option<f64>,
    /// Write a checkpoint at the first output time at least this many wall-clock seconds after
    /// the last one (after localisation simulated time crawls: this is the useful cadence).
    pub checkpoint_every_s: Option<f64>,
    /// Continue from the checkpoint in the output directory instead of starting at `t = 0`.
    pub resume: bool,
    /// Checked at every output time: when set, the run writes a checkpoint and returns its
    /// summary so far with [`RunSummary::stopped`] set (for Ctrl-C).
    pub stop: Option<Arc<AtomicBool>>,
}

impl RunControl {
    fn checkpoints(&self) -> bool {
        self.checkpoint_every_us.is_some()
            || self.checkpoint_every_s.is_some()
            || self.stop.is_some()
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

/// Runs `config`, calling `progress` at every output time, with the checkpoints, resumption
/// and stop flag of `control` ([`super::checkpoint`]).
///
/// An integrator failure after the start (e.g. the flow stress vanishing everywhere the
/// integrator tries) ends the run early: the summary is returned with `failure` set and the
/// measurements that the snapshots reached allow. The CSV files hold every output time
/// processed, each row flushed as written. With checkpoints, one is written periodically, when
/// the stop flag is seen, and at the end of a run that completes (so that it can be continued
/// to a later end time); a failure leaves the last periodic one.
///
/// A resumed run restores the integrator bit for bit ([`Bdf::from_snapshot`]) and the run's
/// state exactly (see [`super::checkpoint`]), so it gives the same results, to the last bit, as
/// the uninterrupted run with the same configuration (resumed to a later end time than the
/// first run's, the steps near the first end time differ: the integrator stops at its end
/// time). Its [`RunSummary::wall_s`] and the progress calls cover this session only.
///
/// # Errors
/// Bad configuration (layout, kernel, parameters), an integrator that cannot start, output
/// that cannot be written, checkpoints asked for without an output directory, a missing or
/// mismatched checkpoint on resume.
pub fn run_controlled(
    config: &RunConfig,
    control: &RunControl,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunSummary, ShearBandError> {
    let start = Instant::now();
    if !config.betas.contains(&config.primary_beta) {
        return Err(ShearBandError::BadParameter {
            name: "primary beta",
            value: config.primary_beta,
            why: "must be one of the onset thresholds",
        });
    }
    for (name, value) in [
        ("rtol", config.rtol),
        ("atol", config.atol),
        ("t_end_us", config.t_end_us),
        ("history interval", config.history_interval_us),
        ("fine history interval", config.fine_history_interval_us),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ShearBandError::BadParameter {
                name,
                value,
                why: "must be positive and finite",
            });
        }
    }
    let checkpoint_dir = match (&config.out_dir, control.checkpoints() || control.resume) {
        (Some(dir), true) => Some(dir.clone()),
        (None, true) => {
            return Err(ShearBandError::Io(
                "checkpoints and --resume need an output directory".into(),
            ))
        }
        (_, false) => None,
    };
    let model = config.model()?;
    let options = BdfOptions {
        rtol: config.rtol,
        atol: Tolerance::Scalar(config.atol),
        max_steps: config.max_steps,
        max_order: config.max_order,
        t_stop: Some(units::t_from_us(config.t_end_us)),
        ..BdfOptions::default()
    };
    let integration = |e: OdeError| ShearBandError::Integration(e.to_string());
    let (mut bdf, mut st) = if control.resume {
        let dir = checkpoint_dir.as_ref().expect("checked above");
        let st = checkpoint::load(dir, config)?;
        let bdf = Bdf::from_snapshot(model, st.bdf.clone(), options).map_err(integration)?;
        (bdf, st)
    } else {
        let u0 = model.initial_state(&config.initial);
        let energy = EnergyLedger::new(&model, 0.0, &u0)?;
        let bdf = Bdf::new(model, 0.0, &u0, options).map_err(integration)?;
        let st = RunState {
            fingerprint: checkpoint::config_fingerprint(config),
            last_output_us: f64::NEG_INFINITY,
            onsets: config
                .betas
                .iter()
                .map(|&beta| Onset {
                    beta,
                    t_us: None,
                    steps: None,
                })
                .collect(),
            history: Vec::new(),
            snapshot_states: Vec::new(),
            last_state: None,
            energy,
            energy_rows: Vec::new(),
            arrivals: FrontArrivals::new(&config.betas, config.layout.len()),
            bdf: bdf.snapshot(),
        };
        (bdf, st)
    };
    let resumed_from_us = control.resume.then_some(st.last_output_us);
    let (mut history_csv, mut energy_csv) = match &config.out_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir)?;
            // On resume the files are rewritten from the checkpoint: rows written after it by
            // the interrupted run are dropped, and the run continues them.
            let mut h = CsvWriter::create(&dir.join("history_y0.csv"), &HISTORY_HEADER)?;
            for row in &st.history {
                h.row(row)?;
            }
            let mut e = CsvWriter::create(&dir.join("energy.csv"), &ENERGY_HEADER)?;
            for row in &st.energy_rows {
                e.row(row)?;
            }
            (Some(h), Some(e))
        }
        None => (None, None),
    };
    let mut failure = None;
    let mut stopped = false;
    let mut checkpoints_written = 0usize;
    let mut last_checkpoint = (st.last_output_us, Instant::now());
    let mut save = |bdf: &Bdf<ShearBand>, st: &mut RunState| -> Result<(), ShearBandError> {
        if let Some(dir) = &checkpoint_dir {
            st.bdf = bdf.snapshot();
            checkpoint::save(dir, st)?;
            checkpoints_written += 1;
        }
        Ok(())
    };
    let after = st.last_output_us;
    'outputs: for (t_us, is_snapshot) in config
        .output_times_us()
        .into_iter()
        .filter(|&(t, _)| t > after + 1e-9)
    {
        let t = units::t_from_us(t_us);
        let onsets = &mut st.onsets;
        let mut on_event = |index: usize, te: f64, rising: bool, steps: usize| {
            let o = &mut onsets[index];
            if !rising && o.t_us.is_none() && units::t_us(te) >= config.onset_armed_from_us {
                o.t_us = Some(units::t_us(te));
                o.steps = Some(steps);
            }
        };
        let u = match solution_at(&mut bdf, t, &mut on_event) {
            Ok(u) => u,
            Err(e) => {
                let detail = bdf
                    .system()
                    .last_error()
                    .map(|e| format!("; last refusal: {e}"))
                    .unwrap_or_default();
                failure = Some(format!("{e}{detail}"));
                break 'outputs;
            }
        };
        let snap = Snapshot::new(bdf.system(), t, &u)?;
        if t_us >= config.onset_armed_from_us {
            let rates = bdf.system().stress_rates_over_mu(&u)?;
            st.arrivals.record(t, &rates);
        }
        let row = history_row(&snap);
        if let Some(w) = history_csv.as_mut() {
            w.row(&row)?;
        }
        st.history.push(row);
        st.energy.record(bdf.system(), t, &u);
        let erow = st.energy.row();
        if let Some(w) = energy_csv.as_mut() {
            w.row(&erow)?;
        }
        st.energy_rows.push(erow);
        progress(&Progress {
            t_us,
            t_end_us: config.t_end_us,
            s0: snap.s[0],
            steps: bdf.stats().steps,
        });
        if is_snapshot {
            if let Some(dir) = &config.out_dir {
                write_snapshot(dir, &snap)?;
            }
            st.snapshot_states.push((t, u.clone()));
        }
        st.last_output_us = t_us;
        st.last_state = Some((t, u));
        if control
            .stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
        {
            save(&bdf, &mut st)?;
            stopped = true;
            break 'outputs;
        }
        let due_us = control
            .checkpoint_every_us
            .is_some_and(|dt| t_us >= last_checkpoint.0 + dt);
        let due_s = control
            .checkpoint_every_s
            .is_some_and(|dt| last_checkpoint.1.elapsed().as_secs_f64() >= dt);
        if due_us || due_s {
            save(&bdf, &mut st)?;
            last_checkpoint = (t_us, Instant::now());
        }
        if let (Some(margin), Some(t_asb)) = (
            config.stop_after_asb_us,
            super::measure::t_asb(&st.onsets, config.primary_beta),
        ) {
            if t_us >= t_asb + margin {
                break 'outputs;
            }
        }
    }
    if failure.is_none() && !stopped && control.checkpoints() {
        save(&bdf, &mut st)?;
    }
    let snapshots = st
        .snapshot_states
        .iter()
        .map(|(t, u)| Snapshot::new(bdf.system(), *t, u))
        .collect::<Result<Vec<_>, _>>()?;
    let last = match &st.last_state {
        Some((t, u)) => Some(Snapshot::new(bdf.system(), *t, u)?),
        None => None,
    };
    let onsets = st.onsets.clone();
    let history = std::mem::take(&mut st.history);
    let wall_s = start.elapsed().as_secs_f64();
    let stats = bdf.stats();
    let work = Work {
        steps: stats.steps,
        rejected_steps: stats.rejected_steps,
        rhs_calls: stats.rhs_calls,
        jac_evals: stats.jac_evals,
        factorizations: stats.factorizations,
        newton_iters: stats.newton_iters,
        steps_before_asb: onsets
            .iter()
            .find(|o| o.beta == config.primary_beta)
            .and_then(|o| o.steps),
    };
    let at = |t_us: f64| {
        snapshots
            .iter()
            .find(|s: &&Snapshot| (s.t_us() - t_us).abs() < 1e-6)
    };
    let material = bdf.system().material();
    // Without a band there is no unloading front: no wave speed, no jumps.
    let t_asb_us = super::measure::t_asb(&onsets, config.primary_beta);
    let banded = t_asb_us.is_some();
    let rho_c = material.rho * material.wave_speed();
    let arrivals = st.arrivals.clone();
    // `None` cannot happen (the primary threshold is one of the betas, checked above); no
    // arrivals then means no gauge.
    let primary_arrivals = arrivals.at(config.primary_beta).unwrap_or(&[]);
    let jumps = match (at(JUMPS_BEFORE_US), at(JUMPS_AFTER_US)) {
        (Some(b), Some(a)) if banded => {
            gauge_jumps(b, a, primary_arrivals, JUMP_GAUGES_Y, material)
        }
        _ => None,
    };
    let y = bdf.system().positions();
    let wave_speeds = config
        .betas
        .iter()
        .map(|&beta| {
            let w = arrivals.speed(y, beta, FRONT_GAUGES_Y).filter(|_| banded);
            (beta, w.map(|w| w.speed))
        })
        .collect();
    if let (Some(dir), true) = (&config.out_dir, banded) {
        write_arrivals(dir, y, &arrivals)?;
    }
    let width = |f: &dyn Fn(&Snapshot) -> Option<f64>| {
        at(BAND_WIDTH_AT_US)
            .and_then(f)
            .map(|y| 2.0 * y * units::UM_PER_Y)
    };
    let (peak_plastic_strain, peak_temperature_c, t_reached_us, odd_even_v) = match &last {
        Some(s) => (
            s.gamma_p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            s.theta.iter().copied().fold(f64::NEG_INFINITY, f64::max) * units::C_PER_THETA,
            s.t_us(),
            s.odd_even_amplitude(CORE_Y),
        ),
        None => (f64::NAN, f64::NAN, 0.0, f64::NAN),
    };
    Ok(RunSummary {
        particles: config.layout.len(),
        t_asb_us,
        onsets,
        wave_speed: arrivals
            .speed(y, config.primary_beta, FRONT_GAUGES_Y)
            .filter(|_| banded),
        wave_speeds,
        wave_mid: wave_speed(&snapshots, 0.5, WAVE_WINDOW_US.0, WAVE_WINDOW_US.1)
            .filter(|_| banded),
        delta_v_predicted: jumps.as_ref().map(|j| j.delta_s / rho_c),
        jumps,
        arrivals,
        band_width_peak_um: width(&|s| s.half_width_of_peak(0.4)),
        band_width_rise_um: width(&|s| s.half_width_of_rise(0.4)),
        peak_plastic_strain,
        odd_even_v,
        peak_temperature_c,
        t_reached_us,
        failure,
        wall_s,
        work,
        conservation_residual: st.energy.relative_residual(),
        energy: st.energy,
        stopped,
        resumed_from_us,
        checkpoints_written,
        snapshots,
        history,
    })
}

/// Writes `front_arrivals.csv`: per particle `y`, `y_um` and the front's arrival time in us for
/// each threshold (empty where it has not arrived or was already below the level when
/// recording began).
fn write_arrivals(
    dir: &std::path::Path,
    y: &[f64],
    arrivals: &FrontArrivals,
) -> Result<(), ShearBandError> {
    let names: Vec<String> = arrivals
        .betas
        .iter()
        .map(|b| format!("t_us_beta_{b}"))
        .collect();
    let mut header = vec!["y", "y_um"];
    header.extend(names.iter().map(String::as_str));
    let mut w = CsvWriter::create(&dir.join("front_arrivals.csv"), &header)?;
    for (i, &yi) in y.iter().enumerate() {
        let mut row = vec![yi, yi * units::UM_PER_Y];
        row.extend(arrivals.arrivals.iter().map(|a| {
            if a[i].is_finite() {
                units::t_us(a[i])
            } else {
                f64::NAN
            }
        }));
        w.row(&row)?;
    }
    Ok(())
}
