//! The summary of a run ([`RunSummary`]), computed from what its observers collected
//! ([`super::observers`]): `t_ASB`, the unloading front's speed and jumps, the band width, the
//! peaks, the energy balance and the integrator's work.

use super::observers::{ArrivalLog, EnergyLog, HistoryLog, OnsetLog, SnapshotLog, ARRIVALS_FILE};
use super::RunConfig;
use crate::energy::EnergyLedger;
use crate::measure::{
    gauge_jumps, t_asb, wave_speed, FrontArrivals, GaugeJumps, Onset, RatePeak, Snapshot,
    WaveSpeed, FRONT_GAUGES_Y,
};
use crate::model::ShearBand;
use crate::output::CsvWriter;
use crate::state::{LayoutState, Refinement};
use crate::units::Scales;
use crate::ShearBandError;
use msph::ode::Stats;
use std::path::Path;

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

/// The particle intervals across the plastic strain rate's peak at half its height
/// ([`RatePeak::intervals`]) below which the band's centre counts as under-resolved
/// ([`RunSummary::band_under_resolved_from_us`]). Set from the refinements of the 442 layout
/// (default scheme, snapshots every 0.1 us from 60.5 to 61.5 us): refined to 2000 particles,
/// the coarsest whose `gamma_p(0)` at 61.0 and 61.5 us is within 0.4 % of the 4000-particle
/// run's, the peak spans at least 5.4 intervals; refined to 1000 (-1.7 % and -6.9 %) it falls to
/// 3.1 at 60.9 us; on the 442 layout itself 2.1 to 3.7 from 60.5 us on.
pub const RESOLVED_PEAK_INTERVALS: f64 = 5.0;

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
    /// The unknowns per particle the model holds ([`crate::model::Fields`]).
    pub unknowns_per_particle: usize,
    /// The names of the unknowns, in their order within a particle.
    pub fields: Vec<&'static str>,
    /// The operators the model built ([`crate::model::ShearOperators::names`]).
    pub operators: Vec<&'static str>,
    /// The scales of the physical units the summary and the run's files are written in.
    pub scales: Scales,
    /// `t_ASB` at the primary threshold, us ([`crate::measure::t_asb`]).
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
    /// The plastic strain rate's peak at half its height ([`Snapshot::rate_peak`]) at each
    /// snapshot from `t_ASB` on, `(t_us, peak)`; judged by
    /// [`Self::band_under_resolved_from_us`].
    pub rate_peaks: Vec<(f64, RatePeak)>,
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
    /// The part of [`Self::wall_s`] spent in the measurements and outputs of the output times
    /// (the fields derived from the state, the observers, their CSV rows).
    pub output_s: f64,
    /// The integrator's work.
    pub work: Work,
    /// The snapshots taken.
    pub snapshots: Vec<Snapshot>,
    /// The time history at `y = 0` kept in memory (rows of
    /// [`crate::output::HISTORY_HEADER`]): every output time of a run of up to
    /// [`super::History::CAPACITY`] of them, evenly thinned beyond (the CSV file holds all).
    pub history: Vec<[f64; 7]>,
    /// The energy balance at the last output time ([`crate::energy`]).
    pub energy: EnergyLedger,
    /// Its residual relative to the energy exchanged at the boundary,
    /// [`EnergyLedger::relative_residual`].
    pub conservation_residual: f64,
    /// Whether the run was stopped by [`super::RunControl::stop`] (a checkpoint was written).
    pub stopped: bool,
    /// The output time the run was resumed after, us (`None`: started at 0).
    pub resumed_from_us: Option<f64>,
    /// Checkpoints written in this session.
    pub checkpoints_written: usize,
    /// The time of the largest plastic strain rate at `y = 0` over the time history, us
    /// ([`peak_time`]: the vertex of the parabola through the largest sample and its two
    /// neighbours, so between the output times; `None` without a history).
    pub peak_rate_time_us: Option<f64>,
    /// The particles at the end (more than [`Self::particles`] after a refinement).
    pub particles_final: usize,
    /// The refinements of the layout during the run (none with [`RunConfig::refine`] off).
    pub refinements: Vec<Refinement>,
    /// The energy the remaps changed, `sum E(new) - E(old)` (0 without refinement), booked in
    /// [`Self::energy_residual`].
    pub remap_energy: f64,
}

impl RunSummary {
    /// The energy balance's residual with the remaps booked: [`EnergyLedger::residual`] minus
    /// [`Self::remap_energy`].
    pub fn energy_residual(&self) -> f64 {
        self.energy.residual() - self.remap_energy
    }

    /// The first snapshot time of [`Self::rate_peaks`] at which the peak spans fewer than
    /// [`RESOLVED_PEAK_INTERVALS`] particle intervals: from then on the band's centre is finer
    /// than the layout, and what is measured there (`gamma_p(0)`, the rate at `y = 0` and the
    /// time of its peak) depends on the layout more than on the model. `None`: resolved at
    /// every snapshot, or no band.
    pub fn band_under_resolved_from_us(&self) -> Option<f64> {
        self.rate_peaks
            .iter()
            .find(|(_, p)| p.intervals() < RESOLVED_PEAK_INTERVALS)
            .map(|&(t, _)| t)
    }

    /// The fewest particle intervals across the rate's peak over [`Self::rate_peaks`] (`None`
    /// without a band).
    pub fn fewest_peak_intervals(&self) -> Option<f64> {
        self.rate_peaks
            .iter()
            .map(|(_, p)| p.intervals())
            .reduce(f64::min)
    }
}

/// What the observers of a run collected, and how it ended.
pub(super) struct Collected {
    pub onsets: OnsetLog,
    pub history: HistoryLog,
    pub energy: EnergyLog,
    pub arrivals: ArrivalLog,
    pub snapshots: SnapshotLog,
    pub layout: LayoutState,
}

/// How a session ended, for the summary.
pub(super) struct Ending {
    pub failure: Option<String>,
    pub stopped: bool,
    pub resumed_from_us: Option<f64>,
    pub checkpoints_written: usize,
    pub wall_s: f64,
    pub output_s: f64,
}

fn work(stats: &Stats, onsets: &[Onset], primary_beta: f64) -> Work {
    Work {
        steps: stats.steps,
        rejected_steps: stats.rejected_steps,
        rhs_calls: stats.rhs_calls,
        jac_evals: stats.jac_evals,
        factorizations: stats.factorizations,
        newton_iters: stats.newton_iters,
        steps_before_asb: onsets
            .iter()
            .find(|o| o.beta == primary_beta)
            .and_then(|o| o.steps),
    }
}

/// The summary of a run from what it collected; writes `front_arrivals.csv` into the output
/// directory when the band formed.
pub(super) fn summarize(
    config: &RunConfig,
    model: &ShearBand,
    stats: &Stats,
    collected: Collected,
    ending: Ending,
) -> Result<RunSummary, ShearBandError> {
    // The snapshots as taken (each on the layout of its time); those of a resumed run's
    // first session, from their states on the model.
    let snapshots = match collected.snapshots.taken.len() == collected.snapshots.states.len() {
        true => collected.snapshots.taken.clone(),
        false => collected
            .snapshots
            .states
            .iter()
            .map(|(t, u)| Snapshot::new(model, *t, u))
            .collect::<Result<Vec<_>, _>>()?,
    };
    let last = match &collected.snapshots.last {
        Some((t, u)) => Some(Snapshot::new(model, *t, u)?),
        None => None,
    };
    let onsets = collected.onsets.onsets;
    let at = |t_us: f64| {
        snapshots
            .iter()
            .find(|s: &&Snapshot| (s.t_us() - t_us).abs() < 1e-6)
    };
    let material = model.material();
    let scales = model.scales();
    // Without a band there is no unloading front: no wave speed, no jumps.
    let t_asb_us = t_asb(&onsets, config.primary_beta);
    let banded = t_asb_us.is_some();
    let rho_c = material.rho * material.wave_speed();
    let arrivals = collected.arrivals.arrivals;
    // `None` cannot happen (the primary threshold is one of the betas, checked by
    // `RunConfig::validate`); no arrivals then means no gauge.
    let primary_arrivals = arrivals.at(config.primary_beta).unwrap_or(&[]);
    let jumps = match (at(JUMPS_BEFORE_US), at(JUMPS_AFTER_US)) {
        (Some(b), Some(a)) if banded => {
            gauge_jumps(b, a, primary_arrivals, JUMP_GAUGES_Y, material)
        }
        _ => None,
    };
    let y = model.positions();
    let wave_speeds = config
        .betas
        .iter()
        .map(|&beta| {
            let w = arrivals.speed(y, beta, FRONT_GAUGES_Y).filter(|_| banded);
            (beta, w.map(|w| w.speed))
        })
        .collect();
    if let (Some(dir), true) = (&config.out_dir, banded) {
        write_arrivals(dir, y, &arrivals, scales)?;
    }
    let width = |f: &dyn Fn(&Snapshot) -> Option<f64>| {
        at(BAND_WIDTH_AT_US)
            .and_then(f)
            .map(|y| 2.0 * y * scales.um_per_y())
    };
    let (peak_plastic_strain, peak_temperature_c, t_reached_us, odd_even_v) = match &last {
        Some(s) => (
            s.gamma_p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            s.theta.iter().copied().fold(f64::NEG_INFINITY, f64::max) * scales.k_per_theta(),
            s.t_us(),
            s.odd_even_amplitude(CORE_Y),
        ),
        None => (f64::NAN, f64::NAN, 0.0, f64::NAN),
    };
    let rate_peaks = rate_peaks(&snapshots, t_asb_us);
    let energy = collected.energy.ledger;
    let remap_energy = collected.layout.remap_energy();
    let residual = energy.residual() - remap_energy;
    let conservation_residual = if energy.exchanged > 0.0 {
        residual / energy.exchanged
    } else {
        f64::NAN
    };
    let history = collected.history.history.rows;
    Ok(RunSummary {
        peak_rate_time_us: peak_time(&history, 4),
        particles_final: model.particles(),
        refinements: collected.layout.refinements,
        remap_energy,
        particles: config.layout.len(),
        unknowns_per_particle: model.fields().per_particle(),
        fields: model.fields().names(),
        operators: model.operators().names(),
        scales: *scales,
        t_asb_us,
        work: work(stats, &onsets, config.primary_beta),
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
        rate_peaks,
        peak_plastic_strain,
        odd_even_v,
        peak_temperature_c,
        t_reached_us,
        failure: ending.failure,
        wall_s: ending.wall_s,
        output_s: ending.output_s,
        conservation_residual,
        energy,
        stopped: ending.stopped,
        resumed_from_us: ending.resumed_from_us,
        checkpoints_written: ending.checkpoints_written,
        snapshots,
        history,
    })
}

/// The time (column 0) at which column `col` of the history `rows` is largest: the vertex of
/// the parabola through the largest sample and its neighbours (exact for a quadratic peak; its
/// error is `O(dt^2)` of the output interval, 0.002 us around the band), the sample's own
/// time at either end. `None` for no rows.
pub fn peak_time(rows: &[[f64; 7]], col: usize) -> Option<f64> {
    let k = (0..rows.len()).max_by(|&a, &b| rows[a][col].total_cmp(&rows[b][col]))?;
    if k == 0 || k + 1 == rows.len() {
        return Some(rows[k][0]);
    }
    let (t0, t1, t2) = (rows[k - 1][0], rows[k][0], rows[k + 1][0]);
    let (f0, f1, f2) = (rows[k - 1][col], rows[k][col], rows[k + 1][col]);
    // The vertex of the interpolating parabola (Newton form).
    let d01 = (f1 - f0) / (t1 - t0);
    let d12 = (f2 - f1) / (t2 - t1);
    let c = (d12 - d01) / (t2 - t0);
    if c.is_nan() || c >= 0.0 {
        return Some(t1);
    }
    let t = 0.5 * (t0 + t1) - d01 / (2.0 * c);
    Some(t.clamp(t0, t2))
}

/// The rate's peak at half height at each snapshot from `t_asb_us` on (none without a band).
fn rate_peaks(snapshots: &[Snapshot], t_asb_us: Option<f64>) -> Vec<(f64, RatePeak)> {
    let Some(t_asb_us) = t_asb_us else {
        return Vec::new();
    };
    snapshots
        .iter()
        .filter(|s| s.t_us() >= t_asb_us)
        .filter_map(|s| s.rate_peak(0.5).map(|p| (s.t_us(), p)))
        .collect()
}

/// Writes `front_arrivals.csv`: per particle `y`, `y_um` and the front's arrival time in us for
/// each threshold (empty where it has not arrived or was already below the level when
/// recording began).
fn write_arrivals(
    dir: &Path,
    y: &[f64],
    arrivals: &FrontArrivals,
    scales: &Scales,
) -> Result<(), ShearBandError> {
    let names: Vec<String> = arrivals
        .betas
        .iter()
        .map(|b| format!("t_us_beta_{b}"))
        .collect();
    let mut header = vec!["y", "y_um"];
    header.extend(names.iter().map(String::as_str));
    let mut w = CsvWriter::create(&dir.join(ARRIVALS_FILE), &header)?;
    for (i, &yi) in y.iter().enumerate() {
        let mut row = vec![yi, yi * scales.um_per_y()];
        row.extend(arrivals.arrivals.iter().map(|a| {
            if a[i].is_finite() {
                scales.t_us(a[i])
            } else {
                f64::NAN
            }
        }));
        w.row(&row)?;
    }
    Ok(())
}
