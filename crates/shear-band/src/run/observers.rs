//! What a run collects at its output times: each [`Observer`] is handed every [`Output`] in
//! turn and keeps (and writes) its own part: the time history at `y = 0` ([`HistoryLog`]),
//! the energy balance ([`EnergyLog`]), the unloading front's arrivals ([`ArrivalLog`]), the
//! spatial snapshots ([`SnapshotLog`]); the onset events go to an [`OnsetLog`]. The summary of
//! a run ([`super::summary`]) is computed from what they collected, and a checkpoint
//! ([`crate::checkpoint`]) stores it.

use crate::energy::{EnergyLedger, ENERGY_HEADER};
use crate::measure::{FrontArrivals, Onset, Snapshot};
use crate::model::ShearBand;
use crate::output::{history_row, write_snapshot, CsvWriter, HISTORY_HEADER};
use crate::state::History;
use crate::ShearBandError;
use std::path::{Path, PathBuf};

/// One output time of a run, as the observers see it.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    /// The model.
    pub model: &'a ShearBand,
    /// Nondimensional time.
    pub t: f64,
    /// The same in microseconds, as listed by [`super::OutputTimes`].
    pub t_us: f64,
    /// The state (interleaved unknowns of [`crate::model`]).
    pub u: &'a [f64],
    /// The fields derived from it.
    pub snapshot: &'a Snapshot,
    /// Whether this is one of [`super::RunConfig::snapshot_times_us`].
    pub is_snapshot: bool,
}

/// Something that is handed every output of a run.
pub trait Observer {
    /// Records (and writes) what it keeps of `out`.
    ///
    /// # Errors
    /// Output that cannot be written; a state the model refuses.
    fn observe(&mut self, out: &Output<'_>) -> Result<(), ShearBandError>;
}

/// The time history at `y = 0`: [`History`] in memory, every row in `history_y0.csv`.
#[derive(Debug)]
pub struct HistoryLog {
    /// The rows kept.
    pub history: History,
    csv: Option<CsvWriter>,
}

/// The file name of the time history at `y = 0`.
pub const HISTORY_FILE: &str = "history_y0.csv";
/// The file name of the energy balance.
pub const ENERGY_FILE: &str = "energy.csv";
/// The file name of the front's arrival times.
pub const ARRIVALS_FILE: &str = "front_arrivals.csv";

impl HistoryLog {
    /// A log continuing `history`, appending to `dir/`[`HISTORY_FILE`] after its first
    /// `csv_bytes` bytes (`None`: a new file).
    ///
    /// # Errors
    /// The file cannot be created or is shorter than `csv_bytes`.
    pub fn open(
        history: History,
        dir: Option<&Path>,
        csv_bytes: Option<u64>,
    ) -> Result<Self, ShearBandError> {
        let csv = dir
            .map(|d| CsvWriter::open(&d.join(HISTORY_FILE), &HISTORY_HEADER, csv_bytes))
            .transpose()?;
        Ok(Self { history, csv })
    }

    /// Bytes written to the CSV file so far (0 without one).
    pub fn csv_bytes(&self) -> u64 {
        self.csv.as_ref().map_or(0, CsvWriter::bytes)
    }
}

impl Observer for HistoryLog {
    fn observe(&mut self, out: &Output<'_>) -> Result<(), ShearBandError> {
        let row = history_row(out.snapshot, out.model.scales());
        if let Some(w) = self.csv.as_mut() {
            w.row(&row)?;
        }
        self.history.push(row);
        Ok(())
    }
}

/// The energy balance ([`EnergyLedger`]), every output in `energy.csv`.
#[derive(Debug)]
pub struct EnergyLog {
    /// The ledger.
    pub ledger: EnergyLedger,
    csv: Option<CsvWriter>,
}

impl EnergyLog {
    /// A log continuing `ledger`, appending to `dir/`[`ENERGY_FILE`] after its first
    /// `csv_bytes` bytes (`None`: a new file).
    ///
    /// # Errors
    /// The file cannot be created or is shorter than `csv_bytes`.
    pub fn open(
        ledger: EnergyLedger,
        dir: Option<&Path>,
        csv_bytes: Option<u64>,
    ) -> Result<Self, ShearBandError> {
        let csv = dir
            .map(|d| CsvWriter::open(&d.join(ENERGY_FILE), &ENERGY_HEADER, csv_bytes))
            .transpose()?;
        Ok(Self { ledger, csv })
    }

    /// Bytes written to the CSV file so far (0 without one).
    pub fn csv_bytes(&self) -> u64 {
        self.csv.as_ref().map_or(0, CsvWriter::bytes)
    }
}

impl Observer for EnergyLog {
    fn observe(&mut self, out: &Output<'_>) -> Result<(), ShearBandError> {
        self.ledger.record(out.model, out.t, out.u);
        if let Some(w) = self.csv.as_mut() {
            w.row(&self.ledger.row(out.model.scales()))?;
        }
        Ok(())
    }
}

/// The unloading front's arrival at every particle ([`FrontArrivals`]), from
/// [`super::RunConfig::onset_armed_from_us`] on.
#[derive(Clone, Debug)]
pub struct ArrivalLog {
    /// The arrivals.
    pub arrivals: FrontArrivals,
    /// Outputs before this time (us) are not recorded.
    pub armed_from_us: f64,
}

impl Observer for ArrivalLog {
    fn observe(&mut self, out: &Output<'_>) -> Result<(), ShearBandError> {
        if out.t_us >= self.armed_from_us {
            let rates = out
                .model
                .stress_rates_over_mu_with(out.u, &out.snapshot.plastic_rate);
            self.arrivals.record(out.t, &rates);
        }
        Ok(())
    }
}

/// The states at the snapshot times, each also written as a CSV file
/// ([`crate::output::write_snapshot`]); and the state at the last output.
#[derive(Clone, Debug, Default)]
pub struct SnapshotLog {
    /// `(t, u)` at each snapshot time so far.
    pub states: Vec<(f64, Vec<f64>)>,
    /// The snapshots taken in this session, each on the layout of its time (a refined run's
    /// states differ in length).
    pub taken: Vec<Snapshot>,
    /// `(t, u)` at the last output.
    pub last: Option<(f64, Vec<f64>)>,
    /// Where the CSV files go.
    pub dir: Option<PathBuf>,
}

impl Observer for SnapshotLog {
    fn observe(&mut self, out: &Output<'_>) -> Result<(), ShearBandError> {
        if out.is_snapshot {
            if let Some(dir) = &self.dir {
                write_snapshot(dir, out.snapshot, out.model.scales())?;
            }
            self.states.push((out.t, out.u.to_vec()));
            self.taken.push(out.snapshot.clone());
        }
        match &mut self.last {
            Some((t, u)) if u.len() == out.u.len() => {
                *t = out.t;
                u.copy_from_slice(out.u);
            }
            last => *last = Some((out.t, out.u.to_vec())),
        }
        Ok(())
    }
}

/// The onsets located by the integrator's events: the first falling crossing of each
/// threshold at or after [`super::RunConfig::onset_armed_from_us`].
#[derive(Clone, Debug, PartialEq)]
pub struct OnsetLog {
    /// One per threshold, in the order of [`super::RunConfig::betas`].
    pub onsets: Vec<Onset>,
    /// Crossings before this time (us) are ignored.
    pub armed_from_us: f64,
}

impl OnsetLog {
    /// No onset yet for each of `betas`.
    pub fn new(betas: &[f64], armed_from_us: f64) -> Self {
        Self {
            onsets: betas
                .iter()
                .map(|&beta| Onset {
                    beta,
                    t_us: None,
                    steps: None,
                })
                .collect(),
            armed_from_us,
        }
    }

    /// The event `index` at `t_us` microseconds, `rising` or falling, after `steps` steps.
    pub fn event(&mut self, index: usize, t_us: f64, rising: bool, steps: usize) {
        if let Some(o) = self.onsets.get_mut(index)
            && !rising
            && o.t_us.is_none()
            && t_us >= self.armed_from_us
        {
            o.t_us = Some(t_us);
            o.steps = Some(steps);
        }
    }
}
