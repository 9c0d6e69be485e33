//! What a run has at an output time and a checkpoint keeps: the time history kept in memory
//! ([`History`]), the integrator's whole state ([`IntegratorSnapshot`]) and the run's
//! ([`RunState`]). Below the checkpoint's file format ([`crate::checkpoint`]) and the run
//! driver ([`crate::run`]), which both use these types.

use crate::config::TimeIntegrator;
use crate::energy::EnergyLedger;
use crate::measure::{FrontArrivals, Onset};
use msph::ode::{BdfSnapshot, RadauSnapshot};

/// The rows of the time history at `y = 0` kept in memory: every row while there are at most
/// [`History::CAPACITY`], then every second one, every fourth, ... (each time the store fills,
/// every second kept row is dropped and the stride doubles), so that its memory is bounded
/// whatever the length of the run. The CSV file holds every row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// The rows kept (columns [`HISTORY_HEADER`](crate::output::HISTORY_HEADER)).
    pub rows: Vec<[f64; 7]>,
    /// A row is kept when its index is a multiple of this.
    pub stride: usize,
    /// Rows seen so far.
    pub seen: usize,
}

impl History {
    /// The most rows kept (at 0.002 us, the fine history interval, 100 us of history).
    pub const CAPACITY: usize = 50_000;

    /// An empty history.
    pub fn new() -> Self {
        Self {
            rows: Vec::new(),
            stride: 1,
            seen: 0,
        }
    }

    /// Offers a row.
    pub fn push(&mut self, row: [f64; 7]) {
        if self.seen.is_multiple_of(self.stride) {
            if self.rows.len() == Self::CAPACITY {
                let mut k = 0;
                self.rows.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.rows.push(row);
            }
        }
        self.seen += 1;
    }
}

/// The integrator's whole state in a checkpoint (serialised through msph's `serde` feature,
/// which keeps every `f64` bit for bit; the variant named `bdf` or `radau`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorSnapshot {
    /// [`Bdf::snapshot`] (both boxed: the states differ in size by hundreds of bytes).
    Bdf(Box<BdfSnapshot>),
    /// [`Radau::snapshot`].
    Radau(Box<RadauSnapshot>),
}

impl IntegratorSnapshot {
    /// The method that wrote it.
    pub fn method(&self) -> TimeIntegrator {
        match self {
            Self::Bdf(_) => TimeIntegrator::Bdf,
            Self::Radau(_) => TimeIntegrator::Radau,
        }
    }
}

/// Everything a run needs to continue.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// [`config_items`](crate::checkpoint::config_items) of the configuration that wrote it.
    pub configuration: Vec<(String, String)>,
    /// The last output time processed, us (later output times are still to do).
    pub last_output_us: f64,
    /// The onsets located so far.
    pub onsets: Vec<Onset>,
    /// The time history kept in memory.
    pub history: History,
    /// The length of `history_y0.csv` when the checkpoint was written, bytes.
    pub history_csv_bytes: u64,
    /// The length of `energy.csv` when the checkpoint was written, bytes.
    pub energy_csv_bytes: u64,
    /// The times (nondimensional) and interleaved states of the snapshots taken so far.
    pub snapshot_states: Vec<(f64, Vec<f64>)>,
    /// The time and state of the last output (for the final measurements).
    pub last_state: Option<(f64, Vec<f64>)>,
    /// The energy balance.
    pub energy: EnergyLedger,
    /// The front's arrivals recorded so far.
    pub arrivals: FrontArrivals,
    /// The integrator.
    pub integrator: IntegratorSnapshot,
}

/// One refinement of the layout during a run ([`crate::run`]): when, and how many particles it
/// added.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Refinement {
    /// The output time at which the run was stopped, remapped and restarted, us.
    pub t_us: f64,
    /// The particles added.
    pub added: usize,
    /// The particles after it.
    pub particles: usize,
    /// The energy the remap changed, `E(new) - E(old)` at that time (nondimensional, the
    /// balance's units).
    pub energy: f64,
}

/// The layout a run has reached and how it got there: the positions the model runs on now
/// (the configuration's layout until the first refinement) and every refinement so far. A
/// checkpoint of a refined run must carry it to rebuild the model it resumes.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LayoutState {
    /// The current particle positions, sorted, from 0 to 1.
    pub positions: Vec<f64>,
    /// The refinements, in time order.
    pub refinements: Vec<Refinement>,
}

impl LayoutState {
    /// The energy all remaps have changed so far (0 without refinement).
    pub fn remap_energy(&self) -> f64 {
        self.refinements.iter().fold(0.0, |e, r| e + r.energy)
    }
}
