//! What a run is: the points, the material, the discretisation, the time integrator
//! ([`TimeIntegrator`]), the tolerances, the output times, the onset thresholds
//! ([`RunConfig`]), and the output times generated as the run goes ([`OutputTimes`]). Below
//! the checkpoints, which store a configuration item by item, and the run driver.

use crate::fe::fe_mesh;
use crate::layout::paper_layout;
use crate::model::{Discretisation, Physics, ShearBand, ShearOperators, DEFAULT_BETAS};
use crate::units::Scales;
use crate::{InitialConditions, Material, ShearBandError};
use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Which stiff integrator a run uses; a scene's `numerics.integrator` (`bdf`, `radau`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum TimeIntegrator {
    /// Variable-order BDF (`msph::ode::Bdf`) up to [`RunConfig::max_order`]. The paper's run
    /// ([`RunConfig::paper`]): the elastic pair's eigenvalues on the imaginary axis cap the
    /// usable order at 2, which sets the step count.
    #[default]
    #[value(help = "BDF up to max_order")]
    Bdf,
    /// Radau IIA of order 5 (`msph::ode::Radau`): A-stable, so the imaginary-axis modes allow
    /// order 5 with steps set by accuracy; with [`RADAU_REFACTOR_RATIO`](crate::run::RADAU_REFACTOR_RATIO) and
    /// [`RADAU_JACOBIAN_RATE`](crate::run::RADAU_JACOBIAN_RATE). [`RunConfig::max_order`] does not apply.
    #[value(help = "Radau IIA of order 5")]
    Radau,
}

impl TimeIntegrator {
    /// The name used by the scene and the command line: `bdf` or `radau`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bdf => "bdf",
            Self::Radau => "radau",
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
    /// The Galerkin linear finite elements of [`crate::fe`] with nodes at the points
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
    /// The fields and terms the model holds (default [`Physics::full`]; a scene's run holds
    /// only what it needs).
    pub physics: Physics,
    /// The scales of the outputs' physical units (default [`Scales::paper`]).
    pub scales: Scales,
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
    /// The times of the spatial snapshots, microseconds.
    pub snapshot_times_us: Vec<f64>,
    /// The onset thresholds `beta` (see [`crate::model::DEFAULT_BETAS`]).
    pub betas: Vec<f64>,
    /// The threshold that defines `t_ASB` (one of [`Self::betas`]).
    pub primary_beta: f64,
    /// Onset crossings before this time (us) are ignored: the initial state of Eq. 3.19 lies
    /// only roughly on the homogeneous solution (its stress is about 0.8 % above it), so the
    /// run starts with a small physical elastic transient, which is not the band (default
    /// 10 us; no crossing was seen before 60 us with `max_order = 2`).
    pub onset_armed_from_us: f64,
    /// Where to write CSV files (`None`: nothing is written).
    pub out_dir: Option<PathBuf>,
    /// The integrator's step budget.
    pub max_steps: usize,
    /// The time integrator (default BDF, the paper's run; see [`TimeIntegrator`]).
    pub integrator: TimeIntegrator,
    /// The largest BDF order (default 2; see [`RunConfig::paper`]); not used by Radau.
    pub max_order: usize,
    /// End the run at the first output time this long (us) after `t_ASB` (`None`, the
    /// default: run to [`Self::t_end_us`]). For studies of `t_ASB` alone, where the
    /// post-localisation phase is only cost.
    pub stop_after_asb_us: Option<f64>,
    /// Refine the layout around the band as it narrows ([`Refine`]; `None`, the default: the
    /// fixed layout [`Self::layout`]).
    pub refine: Option<Refine>,
}

/// The criterion of the run's refinement around the band ([`crate::run`]): at an output time
/// after `t_ASB` where the plastic strain rate's peak at half its height would span fewer than
/// `peak_intervals` particle intervals by the next output time, the particles under the peak
/// (and a margin) are halved in spacing, down to `min_spacing`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refine {
    /// The intervals the peak must span (default
    /// [`RESOLVED_PEAK_INTERVALS`](crate::run::RESOLVED_PEAK_INTERVALS)).
    pub peak_intervals: f64,
    /// The smallest spacing made, in units of the half height.
    pub min_spacing: f64,
}

/// The snapshot times of the paper's figures: 0, 20, 40 us and every 0.1 us from 60.5 to
/// 61.5 us.
pub fn paper_snapshot_times_us() -> Vec<f64> {
    let mut t = vec![0.0, 20.0, 40.0];
    t.extend((0..=10).map(|k| 60.5 + 0.1 * k as f64));
    t
}

/// The default onset threshold: the stress at `y = 0` falling at 10 times the elastic loading
/// rate `mu`. Before the band the stress there softens at about `0.5 mu`; the steepest part of
/// the collapse reaches about `60 mu` (442 particles), so `beta = 10` marks the start of the
/// 0.1 us collapse the paper describes (Sec. 3.2); see [`crate::measure::t_asb`].
pub const DEFAULT_PRIMARY_BETA: f64 = 10.0;

impl RunConfig {
    /// The paper's run with `particles` particles (Eq. 3.25), `rtol = atol = 1e-7` (Sec. 3.2),
    /// to 61.5 us, with the crate's default discretisation ([`Discretisation::default`]: after
    /// the collapse the staggered scheme, [`crate::model::Scheme::default`]; the paper's own is
    /// [`crate::model::Scheme::Collocated`]) and BDF (the scenes integrate by Radau IIA).
    ///
    /// # Errors
    /// For a number of particles Eq. 3.25 does not give.
    pub fn paper(particles: usize) -> Result<Self, ShearBandError> {
        Ok(Self {
            layout: paper_layout(particles)?,
            material: Material::paper(),
            method: Method::Msph(Discretisation::default()),
            physics: Physics::full(),
            scales: Scales::paper(),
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
            integrator: TimeIntegrator::Bdf,
            max_order: 2,
            stop_after_asb_us: None,
            refine: None,
        })
    }

    /// The paper's finite element reference (Sec. 3.2): Galerkin linear elements on the
    /// [`FE_NODES`]-node mesh `y_n = ((n - 1) / 200)^p` of Eq. 3.23, otherwise as
    /// [`Self::paper`] (tolerances, outputs, thresholds) except the largest BDF order, 3.
    ///
    /// Order 3, not 5: the FE system has nearly imaginary eigenvalues up to ~1e15 (elements of
    /// 3e-12 at the band centre), where BDF4-5 are not stable; over the long runs of weaker
    /// softening they let a spurious oscillation grow at the centre nodes that crosses the
    /// onset thresholds (the measurements are in the crate's README).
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
            Method::Msph(d) => ShearOperators::for_physics(&self.layout, d, &self.physics)?,
            Method::FiniteElement => {
                if self.physics.face != crate::model::Face::Insulated {
                    return Err(ShearBandError::BadParameter {
                        name: "thermal face",
                        value: f64::NAN,
                        why: "the finite element reference has the insulated face of Eq. 3.21 only",
                    });
                }
                ShearOperators::finite_element(&self.layout)?
            }
        };
        Ok(
            ShearBand::from_parts(&self.layout, self.material, ops, self.physics)?
                .with_event_thresholds(&self.betas)
                .with_scales(self.scales),
        )
    }

    /// Checks the parameters a run needs beyond the model's: the tolerances, the final time,
    /// the history intervals and the primary threshold.
    ///
    /// # Errors
    /// [`ShearBandError::BadParameter`] naming the parameter as the command line does.
    pub fn validate(&self) -> Result<(), ShearBandError> {
        if !self.betas.contains(&self.primary_beta) {
            return Err(ShearBandError::BadParameter {
                name: "beta",
                value: self.primary_beta,
                why: "must be one of the onset thresholds (3, 10, 30, 100, 300 by default)",
            });
        }
        for (name, value) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("t_end (us)", self.t_end_us),
            ("history interval (us)", self.history_interval_us),
            ("fine history interval (us)", self.fine_history_interval_us),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ShearBandError::BadParameter {
                    name,
                    value,
                    why: "must be positive and finite",
                });
            }
        }
        if let Some(&t) = self.snapshot_times_us.iter().find(|t| !t.is_finite()) {
            return Err(ShearBandError::BadParameter {
                name: "snapshot time (us)",
                value: t,
                why: "must be finite",
            });
        }
        Ok(())
    }

    /// The output times of the run after `after_us` (exclusive, with a margin of 1e-9 us),
    /// generated one at a time ([`OutputTimes`]).
    pub fn output_times(&self, after_us: f64) -> OutputTimes {
        let mut snapshots: Vec<f64> = self
            .snapshot_times_us
            .iter()
            .copied()
            .filter(|&t| t <= self.t_end_us + MERGE_US)
            .collect();
        snapshots.sort_by(f64::total_cmp);
        OutputTimes {
            coarse_interval: self.history_interval_us,
            coarse_until: self.fine_history_from_us.min(self.t_end_us),
            fine_interval: self.fine_history_interval_us,
            t_end_us: self.t_end_us,
            coarse_k: 0,
            fine_k: 0,
            snapshots,
            next_snapshot: 0,
            after_us,
        }
    }
}

/// Output times closer than this (us) are one.
const MERGE_US: f64 = 1e-9;

/// The output times of a run in increasing order, each `(t_us, is_snapshot)`: every
/// [`RunConfig::history_interval_us`] from 0 until [`RunConfig::fine_history_from_us`], every
/// [`RunConfig::fine_history_interval_us`] from there to [`RunConfig::t_end_us`], and the
/// snapshot times, times closer than 1e-9 us merged (a merged time is a snapshot if any of
/// its parts is). Each time is computed from its index (`t0 + k dt`, no accumulated sum), and
/// the iterator holds only its counters and the snapshot times: its memory does not grow
/// with the final time.
#[derive(Clone, Debug)]
pub struct OutputTimes {
    coarse_interval: f64,
    coarse_until: f64,
    fine_interval: f64,
    t_end_us: f64,
    coarse_k: usize,
    fine_k: usize,
    snapshots: Vec<f64>,
    next_snapshot: usize,
    after_us: f64,
}

impl OutputTimes {
    fn coarse(&self) -> Option<f64> {
        let t = self.coarse_k as f64 * self.coarse_interval;
        (t < self.coarse_until).then_some(t)
    }
    fn fine(&self) -> Option<f64> {
        let t = self.coarse_until + self.fine_k as f64 * self.fine_interval;
        (t <= self.t_end_us + MERGE_US).then_some(t)
    }
    fn snapshot(&self) -> Option<f64> {
        self.snapshots.get(self.next_snapshot).copied()
    }
    /// The smallest of the three heads, consumed: `(t_us, is_snapshot)`.
    fn pop(&mut self) -> Option<(f64, bool)> {
        let heads = [self.coarse(), self.fine(), self.snapshot()];
        let (k, t) = heads
            .iter()
            .enumerate()
            .filter_map(|(k, t)| t.map(|t| (k, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
        match k {
            0 => self.coarse_k += 1,
            1 => self.fine_k += 1,
            _ => self.next_snapshot += 1,
        }
        Some((t, k == 2))
    }
    fn peek(&self) -> Option<f64> {
        [self.coarse(), self.fine(), self.snapshot()]
            .into_iter()
            .flatten()
            .min_by(f64::total_cmp)
    }
}

impl Iterator for OutputTimes {
    type Item = (f64, bool);

    fn next(&mut self) -> Option<(f64, bool)> {
        loop {
            let (t, mut snapshot) = self.pop()?;
            while self.peek().is_some_and(|u| (u - t).abs() < MERGE_US) {
                snapshot |= self.pop().is_some_and(|p| p.1);
            }
            if t > self.after_us + MERGE_US {
                return Some((t, snapshot));
            }
        }
    }
}
