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

use crate::model::{BoundaryVolume, ElasticPair};
use crate::run::RunConfig;
use crate::ShearBandError;
use clap::{Args, ValueEnum};
use msph::neighbours::PairSmoothing;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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

/// How the elastic pair of first derivatives is built ([`crate::model::ElasticPair`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ElasticPairChoice {
    /// [`crate::model::ElasticPair::AdjointConsistent`].
    AdjointConsistent,
    /// [`crate::model::ElasticPair::Adjoint`].
    Adjoint,
    /// [`crate::model::ElasticPair::Msph`].
    Msph,
}

/// The volumes of the particles on the planes ([`crate::model::BoundaryVolume`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryVolumeChoice {
    /// The full mirrored cell.
    Mirrored,
    /// The half cell inside the slab.
    Half,
}

/// The scheme after the collapse ([`crate::model::Scheme`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeChoice {
    /// The paper's collocated scheme, nothing added.
    Collocated,
    /// The collocated pair with the order-4 hyperviscosity of strength `dissipation`.
    Dissipative,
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
    pub elastic_pair: Option<ElasticPairChoice>,
    /// The volumes of the particles at `y = 0` and `y = H`.
    #[arg(long, value_enum)]
    pub boundary_volume: Option<BoundaryVolumeChoice>,
    /// The scheme after the collapse.
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeChoice>,
    /// The dissipative scheme's dimensionless strength `eps_0`.
    #[arg(long)]
    pub dissipation: Option<f64>,
    /// Relative tolerance of the integrator.
    #[arg(long, allow_negative_numbers = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator.
    #[arg(long, allow_negative_numbers = true)]
    pub atol: Option<f64>,
    /// The largest BDF order (1 to 5).
    #[arg(long)]
    pub max_order: Option<usize>,
    /// The onset threshold `beta` that defines `t_ASB` (one of 3, 10, 30, 100, 300).
    #[arg(long)]
    pub beta: Option<f64>,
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

/// Lays `over` on `base`, field by field: a field set in `over` wins.
macro_rules! overlay_fields {
    ($base:expr, $over:expr, $ty:ident { $($f:ident),* $(,)? }) => {
        $ty { $($f: $over.$f.or($base.$f)),* }
    };
}

/// The paper's physical constants (module docs): Eq. 3.22 in SI units for a steel density of
/// 7860 kg/m^3 at 500 1/s and H = 2.58 mm.
mod paper {
    pub const DENSITY: f64 = 7860.0;
    pub const YIELD_STRESS: f64 = 332_989_460.285_132_4;
    pub const SHEAR_MODULUS: f64 = 80_017_367_306.517_32;
    pub const SPECIFIC_HEAT: f64 = 472.824_456_284_550_54;
    pub const CONDUCTIVITY: f64 = 49.203_576_622_835_37;
    pub const SOFTENING_A: f64 = 0.005_550_223_214_285_715;
    pub const STRAIN_RATE: f64 = 500.0;
    pub const HALF_HEIGHT: f64 = 2.58e-3;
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
                elastic_pair: Some(ElasticPairChoice::AdjointConsistent),
                boundary_volume: Some(BoundaryVolumeChoice::Mirrored),
                scheme: Some(SchemeChoice::Dissipative),
                dissipation: Some(crate::scheme::DEFAULT_STRENGTH),
                rtol: Some(1e-7),
                atol: Some(1e-7),
                max_order: Some(2),
                beta: Some(10.0),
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
                    rtol,
                    atol,
                    max_order,
                    beta,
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
    /// key the format does not know.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, SceneError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| SceneError::File {
            path: path.to_string(),
            why: e.to_string(),
        })?;
        check_keys(&table)?;
        toml::from_str(text).map_err(|e| SceneError::File {
            path: path.to_string(),
            why: e.to_string(),
        })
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

/// The scales of Eq. 3.12 that turn physical values into the equations' and back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// The half height `H`, m.
    pub length_m: f64,
    /// The nominal strain rate `g0`, 1/s: times are in units of `1 / g0`.
    pub strain_rate_per_s: f64,
    /// The temperature unit `T_ref = k0 / (rho c)`, K.
    pub temperature_k: f64,
    /// The stress unit `k0`, Pa.
    pub stress_pa: f64,
}

impl Scales {
    /// Microseconds of a nondimensional time.
    pub fn t_us(&self, t: f64) -> f64 {
        t / self.strain_rate_per_s * 1e6
    }
    /// The nondimensional time of `us` microseconds.
    pub fn t_from_us(&self, us: f64) -> f64 {
        us * 1e-6 * self.strain_rate_per_s
    }
    /// Metres per second per unit of velocity, `H g0`.
    pub fn velocity_m_s(&self) -> f64 {
        self.length_m * self.strain_rate_per_s
    }
}

/// A resolved scene in the equations' variables: the material of Eqs. 3.13-3.17, the initial
/// state of Eq. 3.19, the face condition and the scales.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The nondimensional material (Eq. 3.22 for the paper's scene).
    pub material: crate::Material,
    /// The initial state.
    pub initial: crate::InitialConditions,
    /// The perturbation's shape and, for [`PerturbationShape::Gaussian`], its width in units
    /// of `H`.
    pub perturbation: (PerturbationShape, f64),
    /// The thermal condition at `y = 1`.
    pub thermal_face: ThermalFace,
    /// The scales of Eq. 3.12.
    pub scales: Scales,
    /// The final time, microseconds.
    pub t_end_us: f64,
}

fn shown(v: Option<f64>) -> String {
    v.map_or("missing".into(), |x| x.to_string())
}

fn positive(key: &'static str, v: Option<f64>) -> Result<f64, SceneError> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        other => Err(SceneError::BadValue {
            key,
            value: shown(other),
            fix: "must be positive and finite".into(),
        }),
    }
}

fn non_negative(key: &'static str, v: Option<f64>) -> Result<f64, SceneError> {
    match v {
        Some(x) if x.is_finite() && x >= 0.0 => Ok(x),
        other => Err(SceneError::BadValue {
            key,
            value: shown(other),
            fix: "must be zero or positive, and finite".into(),
        }),
    }
}

impl Scene {
    /// The problem this scene states, after [`Scene::paper`]'s defaults are laid under it.
    ///
    /// # Errors
    /// [`SceneError::BadValue`] naming the key: a constant that is negative, zero where it
    /// must be positive, or not finite; a softening coefficient that makes the flow stress
    /// vanish at `t = 0` anywhere in the slab; a Gaussian perturbation wider than the slab.
    pub fn resolve(self) -> Result<(Scene, Problem), SceneError> {
        let s = Scene::paper().overlay(self);
        let (m, l, i) = (&s.material, &s.loading, &s.initial);
        let rho = positive("material.density_kg_m3", m.density_kg_m3)?;
        let mu = positive("material.shear_modulus_pa", m.shear_modulus_pa)?;
        let c = positive("material.specific_heat_j_kg_k", m.specific_heat_j_kg_k)?;
        let kappa = non_negative("material.conductivity_w_m_k", m.conductivity_w_m_k)?;
        let k0 = positive("material.yield_stress_pa", m.yield_stress_pa)?;
        let b = positive("material.rate_hardening_b_s", m.rate_hardening_b_s)?;
        let rate_m = positive("material.rate_sensitivity_m", m.rate_sensitivity_m)?;
        let n = non_negative("material.hardening_exponent_n", m.hardening_exponent_n)?;
        let psi0 = positive("material.hardening_psi0", m.hardening_psi0)?;
        let a = non_negative("material.softening_a_per_k", m.softening_a_per_k)?;
        let g0 = positive("loading.strain_rate_per_s", l.strain_rate_per_s)?;
        let h = positive("loading.half_height_m", l.half_height_m)?;
        let t_end_us = positive("loading.t_end_us", l.t_end_us)?;
        let theta0_k = non_negative("initial.temperature_rise_k", i.temperature_rise_k)?;
        let psi = non_negative("initial.psi", i.psi)?;
        let amp_k = non_negative(
            "initial.perturbation_amplitude_k",
            i.perturbation_amplitude_k,
        )?;
        let width_m = non_negative("initial.perturbation_width_m", i.perturbation_width_m)?;
        let shape = i.perturbation.unwrap_or(PerturbationShape::Paper);
        let t_ref = k0 / (rho * c);
        let scales = Scales {
            length_m: h,
            strain_rate_per_s: g0,
            temperature_k: t_ref,
            stress_pa: k0,
        };
        let a_bar = a * t_ref;
        let softening = match m.softening.unwrap_or(SofteningLaw::Affine) {
            SofteningLaw::Affine => crate::Softening::Affine(crate::Affine { a: a_bar }),
            SofteningLaw::Exponential => {
                crate::Softening::Exponential(crate::Exponential { a: a_bar })
            }
        };
        let material = crate::Material {
            rho: rho * h * h * g0 * g0 / k0,
            mu: mu / k0,
            n,
            kappa: kappa / (rho * c * g0 * h * h),
            psi0,
            m: rate_m,
            b: b * g0,
            softening,
        };
        let width = width_m / h;
        if shape == PerturbationShape::Gaussian && !(width > 0.0 && width <= 1.0) {
            return Err(SceneError::BadValue {
                key: "initial.perturbation_width_m",
                value: format!("{width_m}"),
                fix: format!("a Gaussian perturbation needs a width in (0, H = {h} m]"),
            });
        }
        let amplitude = if shape == PerturbationShape::None {
            0.0
        } else {
            amp_k / t_ref
        };
        let initial = crate::InitialConditions {
            theta0: theta0_k / t_ref,
            perturbation: amplitude,
            profile: match shape {
                PerturbationShape::Gaussian => crate::PerturbationProfile::Gaussian { width },
                _ => crate::PerturbationProfile::Paper,
            },
            psi,
        };
        // The hottest point is the perturbation's peak at y = 0.
        let theta_max = initial.theta0 + amplitude;
        if matches!(softening, crate::Softening::Affine(_)) && a_bar * theta_max >= 1.0 {
            return Err(SceneError::BadValue {
                key: "material.softening_a_per_k",
                value: format!("{a}"),
                fix: format!(
                    "affine softening 1 - a T vanishes at T = {:.4} K, below the initial peak \
                     temperature rise {:.4} K: lower a, the initial temperature or the perturbation",
                    1.0 / a,
                    theta_max * t_ref
                ),
            });
        }
        let thermal_face = l.thermal_face.unwrap_or(ThermalFace::Insulated);
        let problem = Problem {
            material,
            initial,
            perturbation: (shape, width),
            thermal_face,
            scales,
            t_end_us,
        };
        Ok((s, problem))
    }
}

impl Scene {
    /// The run this resolved scene describes (call on the scene [`Scene::resolve`] returned).
    ///
    /// # Errors
    /// [`SceneError::BadValue`] naming the key: a layout and particle count that do not fit
    /// together (`layout = paper` takes 198, 267, 354 or 442; `layout = file` needs
    /// `layout_file`), a tolerance or order out of range, an unreadable layout file.
    pub fn run_config(&self, problem: &Problem) -> Result<RunConfig, SceneError> {
        let nu = &self.numerics;
        if problem.thermal_face == ThermalFace::Held {
            return Err(SceneError::BadValue {
                key: "loading.thermal_face",
                value: "held".into(),
                fix: "the MSPH model has the insulated face of Eq. 3.21 only; use \"insulated\""
                    .into(),
            });
        }
        check_paper_scales(&problem.scales)?;
        let particles = nu.particles.unwrap_or(442);
        let layout = match nu.layout.unwrap_or(LayoutChoice::Paper) {
            LayoutChoice::Paper => {
                crate::layout::paper_layout(particles).map_err(|_| SceneError::BadValue {
                    key: "numerics.particles",
                    value: particles.to_string(),
                    fix: "layout = \"paper\" (Eq. 3.25) has 198, 267, 354 or 442 particles; \
                          for another count use layout = \"refined\""
                        .into(),
                })?
            }
            LayoutChoice::Refined => {
                let base = crate::layout::paper_layout(442).expect("Eq. 3.25 has 442");
                crate::layout::refined(&base, particles).map_err(|e| SceneError::BadValue {
                    key: "numerics.particles",
                    value: particles.to_string(),
                    fix: format!("layout = \"refined\": {e}"),
                })?
            }
            LayoutChoice::File => read_layout(nu.layout_file.as_ref(), nu.particles)?,
        };
        let rtol = positive("numerics.rtol", nu.rtol)?;
        let atol = positive("numerics.atol", nu.atol)?;
        let max_order = match nu.max_order {
            Some(q @ 1..=5) => q,
            other => {
                return Err(SceneError::BadValue {
                    key: "numerics.max_order",
                    value: format!("{other:?}"),
                    fix: "BDF orders are 1 to 5".into(),
                })
            }
        };
        let mut config = RunConfig::paper(442).expect("Eq. 3.25 has 442");
        config.layout = layout;
        config.material = problem.material;
        config.initial = problem.initial;
        config.rtol = rtol;
        config.atol = atol;
        config.max_order = max_order;
        config.t_end_us = problem.t_end_us;
        config.primary_beta = nu.beta.unwrap_or(config.primary_beta);
        if let Some(t) = &self.output.snapshot_times_us {
            config.snapshot_times_us = t.clone();
        }
        if self.output.stop_at_onset == Some(true) {
            config.stop_after_asb_us = Some(0.1);
        }
        config.out_dir = self.output.out.clone();
        let d = config
            .discretisation_mut()
            .expect("RunConfig::paper is an MSPH run");
        d.kernel = nu.kernel.unwrap_or(KernelChoice::Gaussian).name().into();
        d.h_factor = positive("numerics.h_factor", nu.h_factor)?;
        d.pair = match nu.pair.unwrap_or(PairChoice::Mean) {
            PairChoice::Gather => PairSmoothing::Gather,
            PairChoice::Scatter => PairSmoothing::Scatter,
            PairChoice::Mean => PairSmoothing::Mean,
        };
        d.elastic_pair = match nu
            .elastic_pair
            .unwrap_or(ElasticPairChoice::AdjointConsistent)
        {
            ElasticPairChoice::AdjointConsistent => ElasticPair::AdjointConsistent,
            ElasticPairChoice::Adjoint => ElasticPair::Adjoint,
            ElasticPairChoice::Msph => ElasticPair::Msph,
        };
        d.scheme = match nu.scheme.unwrap_or(SchemeChoice::Dissipative) {
            SchemeChoice::Collocated => crate::model::Scheme::Collocated,
            SchemeChoice::Dissipative => {
                let strength = positive("numerics.dissipation", nu.dissipation)?;
                match crate::model::Scheme::dissipative() {
                    crate::model::Scheme::Dissipative { order, .. } => {
                        crate::model::Scheme::Dissipative { strength, order }
                    }
                    other => other,
                }
            }
        };
        d.boundary_volume = match nu.boundary_volume.unwrap_or(BoundaryVolumeChoice::Mirrored) {
            BoundaryVolumeChoice::Mirrored => BoundaryVolume::Mirrored,
            BoundaryVolumeChoice::Half => BoundaryVolume::Half,
        };
        Ok(config)
    }
}

/// Refuses scales other than the paper's: the run's outputs (CSV, figures, summary) are written
/// in the paper's units (`crate::units`: 500 1/s, H = 2.58 mm, 89.6 K per unit of
/// temperature), so a scene that changes the strain rate, the height, or the temperature unit
/// `k0 / (rho c)` would be reported in the wrong units. Materials that keep `k0 / (rho c)` (any
/// shear modulus, conductivity, flow-rule constant or softening coefficient) are free.
fn check_paper_scales(s: &Scales) -> Result<(), SceneError> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    let checks = [
        (
            "loading.strain_rate_per_s",
            s.strain_rate_per_s,
            crate::units::STRAIN_RATE,
            "1/s",
        ),
        (
            "loading.half_height_m",
            s.length_m,
            crate::units::UM_PER_Y * 1e-6,
            "m",
        ),
        (
            "material.yield_stress_pa / (density_kg_m3 specific_heat_j_kg_k)",
            s.temperature_k,
            crate::units::C_PER_THETA,
            "K",
        ),
    ];
    for (key, value, paper, unit) in checks {
        if !close(value, paper) {
            return Err(SceneError::BadValue {
                key: "loading",
                value: format!("{key} = {value} {unit}"),
                fix: format!(
                    "the run reports in the paper's units, which need {paper} {unit} here; \
                     scale the other constants instead (Eq. 3.12)"
                ),
            });
        }
    }
    Ok(())
}

/// The positions of a layout file, one a line, checked against `particles` where it is given.
fn read_layout(path: Option<&PathBuf>, particles: Option<usize>) -> Result<Vec<f64>, SceneError> {
    let Some(path) = path else {
        return Err(SceneError::BadValue {
            key: "numerics.layout_file",
            value: "none".into(),
            fix: "layout = \"file\" needs layout_file = \"<path>\"".into(),
        });
    };
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
        path: shown.clone(),
        why: e.to_string(),
    })?;
    let y = text
        .split_whitespace()
        .map(|w| {
            w.parse::<f64>().map_err(|e| SceneError::File {
                path: shown.clone(),
                why: format!("{w:?}: {e}"),
            })
        })
        .collect::<Result<Vec<f64>, _>>()?;
    if let Some(n) = particles.filter(|&n| n != y.len()) {
        return Err(SceneError::BadValue {
            key: "numerics.particles",
            value: n.to_string(),
            fix: format!(
                "{shown} holds {} positions; give that count or none",
                y.len()
            ),
        });
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's scene gives Eq. 3.22 back. Tolerance: the physical constants are written to
    /// 17 digits and each group is a product of at most five of them, so a few ulps.
    #[test]
    fn the_paper_scene_gives_eq_3_22() {
        let (_, p) = Scene::default().resolve().unwrap();
        let m = crate::Material::paper();
        let close = |a: f64, b: f64| (a - b).abs() <= 8.0 * f64::EPSILON * b.abs();
        assert!(close(p.material.rho, m.rho), "{}", p.material.rho);
        assert!(close(p.material.mu, m.mu));
        assert!(close(p.material.kappa, m.kappa));
        assert!(close(p.material.b, m.b));
        assert!(close(p.material.softening.a(), m.softening.a()));
        assert_eq!(
            (p.material.n, p.material.m, p.material.psi0),
            (m.n, m.m, m.psi0)
        );
        let ic = crate::InitialConditions::default();
        assert!(
            close(p.initial.theta0, ic.theta0) && close(p.initial.perturbation, ic.perturbation)
        );
        assert!((p.scales.temperature_k - 89.6).abs() < 1e-12);
    }

    #[test]
    fn a_key_without_its_unit_names_the_keyed_form() {
        let e = Scene::from_toml("[material]\ndensity = 7860\n", "x.toml").unwrap_err();
        assert_eq!(
            e,
            SceneError::MissingUnit {
                key: "density".into(),
                with_unit: "density_kg_m3".into()
            }
        );
        let e = Scene::from_toml("[loading]\nspeed = 1\n", "x.toml").unwrap_err();
        assert!(matches!(e, SceneError::UnknownKey { .. }), "{e}");
        let e = Scene::from_toml("[physics]\nx = 1\n", "x.toml").unwrap_err();
        assert!(e.to_string().contains("[material]"), "{e}");
    }

    #[test]
    fn bad_values_name_the_key_and_the_fix() {
        let mut s = Scene::default();
        s.material.shear_modulus_pa = Some(-1.0);
        let e = s.resolve().unwrap_err();
        assert!(e.to_string().contains("material.shear_modulus_pa"), "{e}");
        let mut s = Scene::default();
        s.material.softening_a_per_k = Some(0.2);
        let e = s.resolve().unwrap_err();
        assert!(e.to_string().contains("vanishes"), "{e}");
        let mut s = Scene::default();
        s.initial.perturbation = Some(PerturbationShape::Gaussian);
        s.initial.perturbation_width_m = Some(1.0);
        let e = s.resolve().unwrap_err();
        assert!(e.to_string().contains("perturbation_width_m"), "{e}");
    }

    #[test]
    fn a_resolved_scene_round_trips_through_toml() {
        let mut over = Scene::default();
        over.loading.strain_rate_per_s = Some(1000.0);
        let (resolved, p) = over.resolve().unwrap();
        let text = resolved.to_toml();
        let back = Scene::from_toml(&text, "scene.toml").unwrap();
        assert_eq!(back, resolved);
        assert_eq!(back.resolve().unwrap().1, p);
        assert!(text.contains("strain_rate_per_s = 1000.0"), "{text}");
        // The groups follow the rate (Eq. 3.12), but the run refuses to report in wrong units.
        assert!((p.material.rho / crate::Material::paper().rho - 4.0).abs() < 1e-12);
        let e = resolved.run_config(&p).unwrap_err();
        assert!(e.to_string().contains("strain_rate_per_s = 1000"), "{e}");
    }

    #[test]
    fn the_paper_scene_is_the_paper_run() {
        let (resolved, p) = Scene::default().resolve().unwrap();
        let c = resolved.run_config(&p).unwrap();
        let paper = RunConfig::paper(442).unwrap();
        assert_eq!(c.layout, paper.layout);
        assert_eq!(c.method, paper.method);
        assert_eq!(
            (c.rtol, c.atol, c.max_order),
            (paper.rtol, paper.atol, paper.max_order)
        );
        assert_eq!(c.snapshot_times_us, paper.snapshot_times_us);
        assert_eq!(c.t_end_us, paper.t_end_us);
    }

    #[test]
    fn layout_and_particle_count_must_fit() {
        let mut s = Scene::default();
        s.numerics.particles = Some(300);
        let (r, p) = s.resolve().unwrap();
        let e = r.run_config(&p).unwrap_err();
        assert!(e.to_string().contains("198, 267, 354 or 442"), "{e}");
        let mut s = Scene::default();
        s.numerics.layout = Some(LayoutChoice::Refined);
        s.numerics.particles = Some(1000);
        let (r, p) = s.resolve().unwrap();
        assert_eq!(r.run_config(&p).unwrap().layout.len(), 1000);
        let mut s = Scene::default();
        s.numerics.layout = Some(LayoutChoice::File);
        let (r, p) = s.resolve().unwrap();
        assert!(r
            .run_config(&p)
            .unwrap_err()
            .to_string()
            .contains("layout_file"));
    }
}
