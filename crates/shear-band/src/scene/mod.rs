//! Scenes: the whole shear band problem in physical units, one type for the scene file (TOML)
//! and for the command line.
//!
//! A [`Scene`] states the material, the loading, the initial state, the time span, the numerics
//! and the outputs. Every physical key carries its unit in its name (`density_kg_m3`,
//! `yield_stress_pa`, ...), so a scene without units cannot be written: a key given without its
//! unit is refused with the keyed name to use ([`SceneError::MissingUnit`]). Every field is
//! optional in the file and on the command line; [`Scene::paper`] holds the defaults (the
//! paper's run of Sec. 3.2), and [`Scene::overlay`] lays a file and then the command line over
//! them. The resolved scene ([`Scene::resolve`]) has every field set and is written beside a
//! run's output, so that `--scene <out>/scene.toml` reruns it.
//!
//! ## From physical units to the equations (Eq. 3.12)
//! With the yield stress `k0`, the nominal strain rate `g0` and the half height `H`:
//! `rho_bar = rho H^2 g0^2 / k0`, `mu_bar = mu / k0`, `kappa_bar = kappa / (rho c g0 H^2)`,
//! `b_bar = b g0`, and temperatures in units of `T_ref = k0 / (rho c)` (so `a_bar = a T_ref`),
//! times in units of `1 / g0`, positions in units of `H`, velocities in units of `H g0`.
//! The paper gives only the nondimensional values (Eq. 3.22), for "a typical steel" at
//! `g0 = 500 1/s`, `H = 2.58 mm`, with `T_ref = 89.6 K`; [`Scene::paper`] states the physical
//! constants those values imply with a steel density of 7860 kg/m^3 (`k0 = 333 MPa`,
//! `mu = 80.0 GPa`, `c = 473 J/(kg K)`, `kappa = 49.2 W/(m K)`), written to 17 digits so that
//! the groups come back to round-off.
//!
//! Any other scales are served too: the run reports in the scene's own units ([`Scales`],
//! carried by the model into the CSV files, the summary and the figures), and its time marks
//! (history intervals, the arming of the onset events) keep their nominal strain.
//!
//! ## What the model holds
//! The resolved [`Problem::physics`] ([`crate::model::Physics`]) follows the scene: a
//! conductivity of 0 drops conduction (no `theta_yy` is built), `hardening_exponent_n = 0`
//! drops `psi` from the unknowns, `plasticity = false` leaves the elastic wave pair, and
//! `thermal_face = "held"` holds `theta(H)` at its initial value. `numerics.all_terms = true`
//! keeps conduction and `psi` whatever the material needs (the full model, for timing).

use crate::config::TimeIntegrator;
use crate::model::{BoundaryVolume, ElasticPair};
use crate::run::RunConfig;
use crate::ShearBandError;
use clap::{Args, ValueEnum};
use msph::neighbours::PairSmoothing;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

mod applies;
mod resolve;
mod run_config;
#[cfg(test)]
mod tests;

use crate::units::paper;
pub use crate::units::Scales;
pub use applies::{Choices, NotRead};
pub use resolve::Problem;

/// A scene that cannot be served: the key, the value, and what to do.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A physical key given without its unit.
    #[error("key `{key}` has no unit: write it as `{with_unit}`")]
    MissingUnit {
        /// The key as written.
        key: String,
        /// The key the scene format knows.
        with_unit: String,
    },
    /// A key the scene format does not know.
    #[error("unknown key `{key}` in [{section}]; the keys there are: {known}")]
    UnknownKey {
        /// The section.
        section: String,
        /// The key as written.
        key: String,
        /// The keys of that section.
        known: String,
    },
    /// A value outside its range.
    #[error("`{key}` = {value}: {fix}")]
    BadValue {
        /// The key.
        key: &'static str,
        /// The value as given.
        value: String,
        /// What it must satisfy, and how to mend it.
        fix: String,
    },
    /// A key (an option) that the scene's choices do not read ([`Scene::not_read`]).
    #[error("{0}")]
    NotRead(Box<NotRead>),
    /// The file could not be read or parsed.
    #[error("{path}: {why}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        why: String,
    },
}

impl From<SceneError> for ShearBandError {
    fn from(e: SceneError) -> Self {
        ShearBandError::Scene(e.to_string())
    }
}

/// The thermal softening law `g(theta)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SofteningLaw {
    /// `g = 1 - a theta` (Eq. 3.11).
    Affine,
    /// `g = exp(-a theta)` (Sec. 3.6).
    Exponential,
}

/// The shape of the initial temperature perturbation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PerturbationShape {
    /// `(1 - y^2)^9 exp(-5 y^2)` with `y` in units of `H` (Eq. 3.19); its half width at half
    /// height is 0.33 H, and `width_m` does not apply.
    Paper,
    /// `exp(-(y / w)^2)` with `w = width_m`.
    Gaussian,
    /// No perturbation: the homogeneous problem.
    None,
}

/// The thermal condition at the slab's face `y = H`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ThermalFace {
    /// `theta_y = 0` (Eq. 3.21).
    Insulated,
    /// The temperature held at its initial value.
    Held,
}

/// The material (Sec. 3.1): elasticity, heat, and the flow rule of Eq. 3.11.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct MaterialScene {
    /// Mass density, kg/m^3.
    #[arg(long)]
    pub density_kg_m3: Option<f64>,
    /// Shear modulus, Pa.
    #[arg(long)]
    pub shear_modulus_pa: Option<f64>,
    /// Specific heat, J/(kg K).
    #[arg(long)]
    pub specific_heat_j_kg_k: Option<f64>,
    /// Thermal conductivity, W/(m K); 0 gives an adiabatic run (no conduction is computed).
    #[arg(long)]
    pub conductivity_w_m_k: Option<f64>,
    /// Yield stress in a quasi-static isothermal shear test `k0`, Pa.
    #[arg(long)]
    pub yield_stress_pa: Option<f64>,
    /// Strain-rate hardening `b`, seconds (Eq. 3.11).
    #[arg(long)]
    pub rate_hardening_b_s: Option<f64>,
    /// Strain-rate sensitivity `m` (dimensionless).
    #[arg(long)]
    pub rate_sensitivity_m: Option<f64>,
    /// Work-hardening exponent `n` (dimensionless); 0: no strain hardening.
    #[arg(long)]
    pub hardening_exponent_n: Option<f64>,
    /// Work-hardening parameter `psi0` (dimensionless).
    #[arg(long)]
    pub hardening_psi0: Option<f64>,
    /// Thermal softening law.
    #[arg(long, value_enum)]
    pub softening: Option<SofteningLaw>,
    /// Thermal softening coefficient `a`, 1/K.
    #[arg(long)]
    pub softening_a_per_k: Option<f64>,
    /// Plastic flow (Eq. 3.11); `false` leaves the elastic wave pair alone (no heat, no
    /// plastic strain: 2 unknowns per particle).
    #[arg(long)]
    pub plasticity: Option<bool>,
}

/// The loading and the geometry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct LoadingScene {
    /// Nominal (average) shear strain rate `g0`, 1/s.
    #[arg(long)]
    pub strain_rate_per_s: Option<f64>,
    /// Half height of the slab `H`, m.
    #[arg(long)]
    pub half_height_m: Option<f64>,
    /// The thermal condition at `y = H`.
    #[arg(long, value_enum)]
    pub thermal_face: Option<ThermalFace>,
    /// The final time, microseconds.
    #[arg(long, allow_negative_numbers = true)]
    pub t_end_us: Option<f64>,
}

/// The initial state (Eq. 3.19).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct InitialScene {
    /// The homogeneous temperature rise, K.
    #[arg(long)]
    pub temperature_rise_k: Option<f64>,
    /// The work-hardening variable `psi` (dimensionless).
    #[arg(long)]
    pub psi: Option<f64>,
    /// The shape of the temperature perturbation.
    #[arg(long, value_enum)]
    pub perturbation: Option<PerturbationShape>,
    /// The perturbation's amplitude, K.
    #[arg(long)]
    pub perturbation_amplitude_k: Option<f64>,
    /// The width `w` of a Gaussian perturbation, m.
    #[arg(long)]
    pub perturbation_width_m: Option<f64>,
}

/// The kernel (Sec. 2, 3.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum KernelChoice {
    /// The Gaussian-polynomial kernel, Eq. 2.15.
    Gaussian,
    /// The truncated exponential, Eq. 3.26.
    Exponential,
    /// The modified quartic spline, Sec. 3.4.
    Quartic,
    /// The cubic B-spline.
    Cubic,
}

impl KernelChoice {
    /// The name `msph::kernel::kernel_by_name` takes.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gaussian => "gaussian",
            Self::Exponential => "exponential",
            Self::Quartic => "quartic",
            Self::Cubic => "cubic",
        }
    }
}

/// The particle layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum LayoutChoice {
    /// Eq. 3.25 with `particles` one of 198, 267, 354, 442.
    Paper,
    /// The 442 layout of Eq. 3.25 refined smoothly to `particles` points
    /// ([`crate::layout::refined`]).
    Refined,
    /// The positions in `layout_file`, one a line.
    File,
}

/// The pair smoothing length of a particle pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PairChoice {
    /// `h_i`.
    Gather,
    /// `h_j`.
    Scatter,
    /// `(h_i + h_j) / 2`.
    Mean,
}

/// The scheme after the collapse ([`crate::model::Scheme`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeChoice {
    /// The paper's collocated scheme, nothing added.
    Collocated,
    /// The collocated pair with the order-4 hyperviscosity of strength `dissipation`.
    Dissipative,
    /// Stress points: the velocity between the particles ([`crate::model::Scheme::Staggered`]),
    /// with the hyperviscosity of strength `staggered_dissipation` on it; the default.
    Staggered,
}

impl SchemeChoice {
    /// The choice of a scheme (the scene's default is [`crate::model::Scheme::default`]'s).
    pub fn of(scheme: &crate::model::Scheme) -> Self {
        match scheme {
            crate::model::Scheme::Collocated => Self::Collocated,
            crate::model::Scheme::Dissipative { .. } => Self::Dissipative,
            crate::model::Scheme::Staggered { .. } => Self::Staggered,
        }
    }
}

/// The numerics: layout, kernel, smoothing length, derivative pair, integrator.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct NumericsScene {
    /// The particle layout.
    #[arg(long, value_enum)]
    pub layout: Option<LayoutChoice>,
    /// Particles (with `layout = paper`: 198, 267, 354 or 442).
    #[arg(long)]
    pub particles: Option<usize>,
    /// A file of positions in `[0, 1]` (units of H), one a line, sorted (with `layout = file`).
    #[arg(long)]
    pub layout_file: Option<PathBuf>,
    /// The kernel.
    #[arg(long, value_enum)]
    pub kernel: Option<KernelChoice>,
    /// `c` in `h = c Delta`.
    #[arg(long)]
    pub h_factor: Option<f64>,
    /// The pair smoothing length.
    #[arg(long, value_enum)]
    pub pair: Option<PairChoice>,
    /// The elastic derivative pair.
    #[arg(long, value_enum)]
    pub elastic_pair: Option<ElasticPair>,
    /// The volumes of the particles at `y = 0` and `y = H`.
    #[arg(long, value_enum)]
    pub boundary_volume: Option<BoundaryVolume>,
    /// The scheme after the collapse (default staggered: stress points; `collocated` with
    /// `integrator = "bdf"` is the paper's run; `dissipative` the collocated pair with a
    /// hyperviscosity).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeChoice>,
    /// The dissipative scheme's dimensionless strength `eps_0`.
    #[arg(long)]
    pub dissipation: Option<f64>,
    /// The staggered scheme's `c` in `h = c Delta` of its operators (`s_y`, `v_y`,
    /// `theta_yy`; it replaces `h_factor` for that scheme).
    #[arg(long)]
    pub staggered_h_factor: Option<f64>,
    /// The staggered scheme's hyperviscosity strength `eps_0` on its velocity points (0: none,
    /// the bare stress points).
    #[arg(long)]
    pub staggered_dissipation: Option<f64>,
    /// Relative tolerance of the integrator.
    #[arg(long, allow_negative_numbers = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator.
    #[arg(long, allow_negative_numbers = true)]
    pub atol: Option<f64>,
    /// The time integrator (default radau; `bdf` with `scheme = "collocated"` is the paper's
    /// run).
    #[arg(long, value_enum)]
    pub integrator: Option<TimeIntegrator>,
    /// The largest BDF order (1 to 5; BDF only).
    #[arg(long)]
    pub max_order: Option<usize>,
    /// The onset threshold `beta` that defines `t_ASB` (one of 3, 10, 30, 100, 300).
    #[arg(long)]
    pub beta: Option<f64>,
    /// Keep every field and term, also those the scene does not need (conduction with zero
    /// conductivity, `psi` with `n = 0`): the full model, to time the reduced one against.
    #[arg(long)]
    pub all_terms: Option<bool>,
    /// Refine the layout around the band as it narrows (`false`: the fixed layout of the
    /// paper).
    #[arg(long)]
    pub refine: Option<bool>,
    /// The refinement's criterion: the particle intervals the plastic strain rate's peak must
    /// span at half its height (with `refine = true`).
    #[arg(long)]
    pub refine_peak_intervals: Option<f64>,
    /// The smallest particle spacing the refinement makes, micrometres (with `refine = true`).
    #[arg(long)]
    pub refine_min_spacing_um: Option<f64>,
}

/// What a run writes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct OutputScene {
    /// The output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The times of the spatial snapshots, microseconds.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub snapshot_times_us: Option<Vec<f64>>,
    /// End the run 0.1 us after the onset of the band (`t_ASB`).
    #[arg(long)]
    pub stop_at_onset: Option<bool>,
    /// Draw the PNG figures.
    #[arg(long)]
    pub plots: Option<bool>,
    /// Simulated time between checkpoints, microseconds.
    #[arg(long)]
    pub checkpoint_every_us: Option<f64>,
    /// Wall-clock time between checkpoints, seconds.
    #[arg(long)]
    pub checkpoint_every_s: Option<f64>,
}

/// A whole problem: material, loading, initial state, numerics, outputs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The material.
    #[command(flatten)]
    #[serde(default)]
    pub material: MaterialScene,
    /// The loading.
    #[command(flatten)]
    #[serde(default)]
    pub loading: LoadingScene,
    /// The initial state.
    #[command(flatten)]
    #[serde(default)]
    pub initial: InitialScene,
    /// The numerics.
    #[command(flatten)]
    #[serde(default)]
    pub numerics: NumericsScene,
    /// The outputs.
    #[command(flatten)]
    #[serde(default)]
    pub output: OutputScene,
}

/// The default smallest spacing of the refinement, micrometres (`numerics.refine_min_spacing_um`):
/// about the centre spacing of the 4000-particle refined layout (2.2e-6 H).
pub const DEFAULT_REFINE_MIN_SPACING_UM: f64 = 0.005;

/// Lays `over` on `base`, field by field: a field set in `over` wins.
macro_rules! overlay_fields {
    ($base:expr, $over:expr, $ty:ident { $($f:ident),* $(,)? }) => {
        $ty { $($f: $over.$f.or($base.$f)),* }
    };
}

impl Scene {
    /// The paper's problem (Sec. 3.1-3.2, Eqs. 3.19 and 3.22) with every field set.
    pub fn paper() -> Self {
        Self {
            material: MaterialScene {
                density_kg_m3: Some(paper::DENSITY),
                shear_modulus_pa: Some(paper::SHEAR_MODULUS),
                specific_heat_j_kg_k: Some(paper::SPECIFIC_HEAT),
                conductivity_w_m_k: Some(paper::CONDUCTIVITY),
                yield_stress_pa: Some(paper::YIELD_STRESS),
                rate_hardening_b_s: Some(5e6 / paper::STRAIN_RATE),
                rate_sensitivity_m: Some(0.025),
                hardening_exponent_n: Some(0.09),
                hardening_psi0: Some(0.017),
                softening: Some(SofteningLaw::Affine),
                softening_a_per_k: Some(paper::SOFTENING_A),
                plasticity: Some(true),
            },
            loading: LoadingScene {
                strain_rate_per_s: Some(paper::STRAIN_RATE),
                half_height_m: Some(paper::HALF_HEIGHT),
                thermal_face: Some(ThermalFace::Insulated),
                t_end_us: Some(61.5),
            },
            initial: InitialScene {
                temperature_rise_k: Some(0.1003 * 89.6),
                psi: Some(0.1),
                perturbation: Some(PerturbationShape::Paper),
                perturbation_amplitude_k: Some(0.1 * 89.6),
                perturbation_width_m: Some(0.0),
            },
            numerics: NumericsScene {
                layout: Some(LayoutChoice::Paper),
                particles: Some(442),
                layout_file: None,
                kernel: Some(KernelChoice::Gaussian),
                h_factor: Some(1.5),
                pair: Some(PairChoice::Mean),
                elastic_pair: Some(ElasticPair::AdjointConsistent),
                boundary_volume: Some(BoundaryVolume::Mirrored),
                scheme: Some(SchemeChoice::of(&crate::model::Scheme::default())),
                dissipation: Some(crate::scheme::DEFAULT_STRENGTH),
                staggered_h_factor: Some(crate::scheme::STAGGERED_H_FACTOR),
                staggered_dissipation: Some(crate::scheme::STAGGERED_STRENGTH),
                rtol: Some(1e-7),
                atol: Some(1e-7),
                integrator: Some(TimeIntegrator::Radau),
                max_order: Some(2),
                beta: Some(10.0),
                all_terms: Some(false),
                refine: Some(false),
                refine_peak_intervals: Some(crate::run::RESOLVED_PEAK_INTERVALS),
                refine_min_spacing_um: Some(DEFAULT_REFINE_MIN_SPACING_UM),
            },
            output: OutputScene {
                out: Some(PathBuf::from("out/adiabatic_shear")),
                snapshot_times_us: Some(crate::run::paper_snapshot_times_us()),
                stop_at_onset: Some(false),
                plots: Some(true),
                checkpoint_every_us: Some(5.0),
                checkpoint_every_s: Some(60.0),
            },
        }
    }

    /// `over` laid on `self`: every field `over` sets replaces this one's.
    pub fn overlay(self, over: Scene) -> Self {
        let (m, om) = (self.material, over.material);
        let (l, ol) = (self.loading, over.loading);
        let (i, oi) = (self.initial, over.initial);
        let (nu, onu) = (self.numerics, over.numerics);
        let (o, oo) = (self.output, over.output);
        Self {
            material: overlay_fields!(
                m,
                om,
                MaterialScene {
                    density_kg_m3,
                    shear_modulus_pa,
                    specific_heat_j_kg_k,
                    conductivity_w_m_k,
                    yield_stress_pa,
                    rate_hardening_b_s,
                    rate_sensitivity_m,
                    hardening_exponent_n,
                    hardening_psi0,
                    softening,
                    softening_a_per_k,
                    plasticity,
                }
            ),
            loading: overlay_fields!(
                l,
                ol,
                LoadingScene {
                    strain_rate_per_s,
                    half_height_m,
                    thermal_face,
                    t_end_us,
                }
            ),
            initial: overlay_fields!(
                i,
                oi,
                InitialScene {
                    temperature_rise_k,
                    psi,
                    perturbation,
                    perturbation_amplitude_k,
                    perturbation_width_m,
                }
            ),
            numerics: overlay_fields!(
                nu,
                onu,
                NumericsScene {
                    layout,
                    particles,
                    layout_file,
                    kernel,
                    h_factor,
                    pair,
                    elastic_pair,
                    boundary_volume,
                    scheme,
                    dissipation,
                    staggered_h_factor,
                    staggered_dissipation,
                    rtol,
                    atol,
                    integrator,
                    max_order,
                    beta,
                    all_terms,
                    refine,
                    refine_peak_intervals,
                    refine_min_spacing_um,
                }
            ),
            output: overlay_fields!(
                o,
                oo,
                OutputScene {
                    out,
                    snapshot_times_us,
                    stop_at_onset,
                    plots,
                    checkpoint_every_us,
                    checkpoint_every_s,
                }
            ),
        }
    }

    /// Reads a scene file.
    ///
    /// # Errors
    /// [`SceneError::File`] if it cannot be read or is not TOML, [`SceneError::MissingUnit`]
    /// for a physical key written without its unit, [`SceneError::UnknownKey`] for any other
    /// key the format does not know, [`SceneError::NotRead`] for a key the file's own choices
    /// do not read (e.g. `h_factor` under the staggered scheme).
    pub fn from_toml(text: &str, path: &str) -> Result<Self, SceneError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| SceneError::File {
            path: path.to_string(),
            why: e.to_string(),
        })?;
        check_keys(&table)?;
        let scene: Self = toml::from_str(text).map_err(|e| SceneError::File {
            path: path.to_string(),
            why: e.to_string(),
        })?;
        scene.check_read(&scene.choices())?;
        Ok(scene)
    }

    /// The scene as TOML, every field that is set.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene of numbers, strings and enums serialises")
    }
}

/// The keys of each section, from the types themselves (a fully set scene serialised).
fn known_keys() -> Vec<(String, Vec<String>)> {
    let mut full = Scene::paper();
    full.numerics.layout_file = Some(PathBuf::new());
    let v = toml::Value::try_from(full).expect("the paper's scene serialises");
    let table = v.as_table().expect("a scene is a table");
    table
        .iter()
        .map(|(s, t)| {
            let keys = t
                .as_table()
                .map_or(Vec::new(), |t| t.keys().cloned().collect());
            (s.clone(), keys)
        })
        .collect()
}

/// Refuses unknown sections and keys, naming the keyed form of a key given without its unit.
fn check_keys(table: &toml::Table) -> Result<(), SceneError> {
    let known = known_keys();
    for (section, value) in table {
        let Some((_, keys)) = known.iter().find(|(s, _)| s == section) else {
            return Err(SceneError::UnknownKey {
                section: "top level".into(),
                key: section.clone(),
                known: known
                    .iter()
                    .map(|(s, _)| format!("[{s}]"))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let Some(entries) = value.as_table() else {
            return Err(SceneError::File {
                path: section.clone(),
                why: format!("`{section}` must be a table ([{section}])"),
            });
        };
        for key in entries.keys() {
            if keys.contains(key) {
                continue;
            }
            let prefix = format!("{key}_");
            if let Some(with_unit) = keys.iter().find(|k| k.starts_with(&prefix)) {
                return Err(SceneError::MissingUnit {
                    key: key.clone(),
                    with_unit: with_unit.clone(),
                });
            }
            return Err(SceneError::UnknownKey {
                section: section.clone(),
                key: key.clone(),
                known: keys.join(", "),
            });
        }
    }
    Ok(())
}
