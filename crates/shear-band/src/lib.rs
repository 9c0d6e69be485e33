//! The adiabatic shear band (ASB) problem of Batra and Zhang (J. Comput. Phys. 201, 2004,
//! Sec. 3): simple shearing of an elasto-thermo-viscoplastic slab, nondimensional
//! Eqs. 3.13-3.17 on the half-height `0 <= y <= 1`, discretised by MSPH.
//!
//! - this module: the material law (Eqs. 3.10-3.11, 3.16-3.17, parameters Eq. 3.22), the
//!   thermal softening ([`ThermalSoftening`]), the initial conditions (Eq. 3.19) and the errors
//!   ([`ShearBandError`]);
//! - [`units`]: the paper's units and the [`units::Scales`] of any problem;
//! - [`layout`]: the particle layouts of Eq. 3.25 and user layouts;
//! - [`physics`]: which fields and terms a problem needs, and where each field sits in the state;
//! - [`scheme`]: the schemes of the elastic pair after the collapse and their hyperviscosity;
//! - [`fe`]: the finite element reference's operators and meshes (Eqs. 3.23-3.24);
//! - [`model`]: the MSPH semi-discretisation, a system of ODEs with a banded analytic Jacobian,
//!   holding only what its [`physics::Physics`] needs, and the spectrum of its elastic part;
//! - [`measure`]: t_ASB, the unloading wave, the band width and the peaks;
//! - [`energy`]: the energy balance (boundary work against kinetic + elastic + thermal);
//! - [`output`]: CSV writers that flush row by row;
//! - [`config`]: what a run is ([`config::RunConfig`]);
//! - [`state`]: what a run has and a checkpoint keeps (history, integrator, run state);
//! - [`checkpoint`]: the checkpoint file, to resume a run;
//! - [`run`]: a whole run to a final time with outputs and measurements, by MSPH or by the
//!   finite element reference;
//! - [`scene`]: a problem in physical units, from a TOML file or the command line;
//! - [`study`]: the error measure of Eq. 3.24 over time, parameter sensitivities, Eq. 3.28.
//!
//! ## Layers
//! Each module uses only modules on the rows below its own (the test `tests/layers.rs` reads
//! the `use` paths and fails on an import cycle); the crate root's types (material, errors)
//! are below them all:
//!
//! ```text
//! scene   study            problems in physical units; studies over many runs
//! run                      the driver: integrate, observe, checkpoint, summarise
//! checkpoint               the file format
//! state                    history, integrator snapshot, run state
//! config                   what a run is
//! output                   CSV files of the history and the snapshots
//! measure energy           what is measured of a state; the energy balance
//! model                    the semi-discretisation, its operators and their spectrum
//! scheme  fe               the schemes' definitions; the finite element reference
//! units   layout  physics  scales, particle layouts, fields
//! ```
//!
//! ## The flow rule (Eq. 3.17, made odd in `s`)
//! The plastic strain rate is `gamma_p' = A s = phi(s, Y)` with the flow stress
//! `Y = g(theta) (1 + psi/psi0)^n` and
//!
//! `phi(s, Y) = sign(s) max(0, ((|s| / Y)^(1/m) - 1) / b)`,
//!
//! which is Eq. 3.17 for `s > 0` and extends it oddly to the negative stresses the reflected
//! unloading wave carries (Sec. 3.2), where Eq. 3.17's `(s / Y)^(1/m)` is undefined. Then `A s^2 = s phi >= 0`, and Eqs. 3.14-3.16 read
//! `theta' = kappa theta_yy + s phi`, `s' = mu (v_y - phi)`, `psi' = s phi / (1 + psi/psi0)^n`.
//! A flow stress `Y <= 0` (affine softening at `theta >= 1/a`) or a rate that overflows is
//! refused with [`ShearBandError::FlowStressVanished`] / [`ShearBandError::FlowRateOverflow`],
//! naming the particle, never a NaN.

pub mod checkpoint;
pub mod config;
pub mod energy;
pub mod fe;
pub mod layout;
pub mod measure;
pub mod model;
pub mod output;
pub mod physics;
pub mod run;
pub mod scene;
pub mod scheme;
pub mod state;
pub mod study;
pub mod units;

use msph::error::MsphError;
use thiserror::Error;

/// Errors of the shear band model: bad input, and states the material law refuses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShearBandError {
    /// A kernel name [`msph::kernel::kernel_by_name`] does not know.
    #[error("unknown kernel {name:?}; use one of gaussian, exponential, quartic, cubic")]
    UnknownKernel {
        /// The name given.
        name: String,
    },
    /// A particle layout that is not a strictly increasing sequence from 0 to 1.
    #[error("bad layout at particle {particle}: {why}")]
    BadLayout {
        /// The first offending particle.
        particle: usize,
        /// What is wrong.
        why: String,
    },
    /// A parameter outside its range.
    #[error("{name} = {value}: {why}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        why: &'static str,
    },
    /// The flow stress `Y = g(theta) (1 + psi/psi0)^n` is not positive (thermal softening has
    /// consumed it, or `psi` left its domain).
    #[error("particle {particle}: flow stress {flow_stress:e} is not positive (theta = {theta}, psi = {psi})")]
    FlowStressVanished {
        /// The particle.
        particle: usize,
        /// Its temperature rise.
        theta: f64,
        /// Its work-hardening variable.
        psi: f64,
        /// The flow stress found.
        flow_stress: f64,
    },
    /// `(|s| / Y)^(1/m)` overflows.
    #[error("particle {particle}: plastic strain rate overflows (|s|/Y = {ratio:e})")]
    FlowRateOverflow {
        /// The particle.
        particle: usize,
        /// `|s| / Y`.
        ratio: f64,
    },
    /// The MSPH operators could not be built.
    #[error(transparent)]
    Operators(#[from] MsphError),
    /// Integration failed.
    #[error("integration failed: {0}")]
    Integration(String),
    /// Writing output failed.
    #[error("output: {0}")]
    Io(String),
    /// A checkpoint that cannot be resumed ([`checkpoint::load`]).
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
    /// An output folder that cannot be used: it cannot be created or written, is not a folder,
    /// or holds another run's files ([`run::prepare_out_dir`]).
    #[error("output folder {path}: {why}")]
    OutputFolder {
        /// The folder.
        path: std::path::PathBuf,
        /// What is wrong, and the fix.
        why: String,
    },
    /// A scene that cannot be served ([`scene::SceneError`]).
    #[error("scene: {0}")]
    Scene(String),
    /// A combination of options that is not served, and what to do instead.
    #[error("{what} is not served: {fix}")]
    NotServed {
        /// What was asked.
        what: &'static str,
        /// What to do instead.
        fix: &'static str,
    },
}

impl From<std::io::Error> for ShearBandError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e.to_string())
    }
}

/// A thermal softening function `g(theta)` multiplying the flow stress (Eq. 3.11 has
/// `g = 1 - a theta`).
pub trait ThermalSoftening {
    /// `g(theta)`.
    fn g(&self, theta: f64) -> f64;
    /// `dg/dtheta`.
    fn dg(&self, theta: f64) -> f64;
}

/// Affine softening `g = 1 - a theta` (Eqs. 3.10-3.11); the flow stress vanishes at `theta = 1/a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// The thermal softening coefficient `a` (Eq. 3.22: 0.4973).
    pub a: f64,
}

impl ThermalSoftening for Affine {
    fn g(&self, theta: f64) -> f64 {
        1.0 - self.a * theta
    }
    fn dg(&self, _theta: f64) -> f64 {
        -self.a
    }
}

/// Exponential softening `g = exp(-a theta)`, the form of Bayliss et al. (1994) that Sec. 3.6
/// mentions (the paper does not print it; this is the usual one). It never vanishes, and agrees
/// with [`Affine`] to first order in `a theta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exponential {
    /// The coefficient `a`.
    pub a: f64,
}

impl ThermalSoftening for Exponential {
    fn g(&self, theta: f64) -> f64 {
        (-self.a * theta).exp()
    }
    fn dg(&self, theta: f64) -> f64 {
        -self.a * (-self.a * theta).exp()
    }
}

/// The thermal softening laws available to [`Material`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Softening {
    /// [`Affine`], Eq. 3.11.
    Affine(Affine),
    /// [`Exponential`], Sec. 3.6.
    Exponential(Exponential),
}

impl Softening {
    /// The coefficient `a`.
    pub fn a(&self) -> f64 {
        match self {
            Self::Affine(s) => s.a,
            Self::Exponential(s) => s.a,
        }
    }
    /// A law by name, `affine` or `exponential`, with coefficient `a`.
    pub fn by_name(name: &str, a: f64) -> Option<Self> {
        match name {
            "affine" => Some(Self::Affine(Affine { a })),
            "exponential" => Some(Self::Exponential(Exponential { a })),
            _ => None,
        }
    }
    /// The name [`Self::by_name`] accepts.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Affine(_) => "affine",
            Self::Exponential(_) => "exponential",
        }
    }
}

impl ThermalSoftening for Softening {
    fn g(&self, theta: f64) -> f64 {
        match self {
            Self::Affine(s) => s.g(theta),
            Self::Exponential(s) => s.g(theta),
        }
    }
    fn dg(&self, theta: f64) -> f64 {
        match self {
            Self::Affine(s) => s.dg(theta),
            Self::Exponential(s) => s.dg(theta),
        }
    }
}

/// The nondimensional material parameters of Eq. 3.22.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Mass density `rho`.
    pub rho: f64,
    /// Shear modulus `mu`.
    pub mu: f64,
    /// Work hardening exponent `n`.
    pub n: f64,
    /// Thermal conductivity `kappa` of Eq. 3.14 (the `k = 3.978e-3` listed in Eq. 3.22 is this
    /// nondimensional conductivity, not the hardening function `k` of Eq. 3.9).
    pub kappa: f64,
    /// Work hardening parameter `psi0`.
    pub psi0: f64,
    /// Strain-rate sensitivity `m`.
    pub m: f64,
    /// Strain-rate hardening parameter `b`.
    pub b: f64,
    /// Thermal softening `g(theta)`.
    pub softening: Softening,
}

/// The plastic strain rate `phi` at a particle and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlowRate {
    /// `phi = A s`.
    pub phi: f64,
    /// `d phi / d s`.
    pub d_s: f64,
    /// `d phi / d theta`.
    pub d_theta: f64,
    /// `d phi / d psi`.
    pub d_psi: f64,
    /// The hardening factor `(1 + psi/psi0)^n`.
    pub hardening: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self::paper()
    }
}

impl Material {
    /// Eq. 3.22: `rho = 3.928e-5, mu = 240.3, a = 0.4973, n = 0.09, kappa = 3.978e-3,
    /// psi0 = 0.017, m = 0.025, b = 5e6`, affine softening.
    pub fn paper() -> Self {
        Self {
            rho: 3.928e-5,
            mu: 240.3,
            n: 0.09,
            kappa: 3.978e-3,
            psi0: 0.017,
            m: 0.025,
            b: 5e6,
            softening: Softening::Affine(Affine { a: 0.4973 }),
        }
    }

    /// Checks that every parameter is finite, and `rho, mu, psi0, m, b > 0`, `kappa, n >= 0`.
    ///
    /// # Errors
    /// [`ShearBandError::BadParameter`] naming the first bad one.
    pub fn validate(&self) -> Result<(), ShearBandError> {
        let positive = [
            ("rho", self.rho),
            ("mu", self.mu),
            ("psi0", self.psi0),
            ("m", self.m),
            ("b", self.b),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ShearBandError::BadParameter {
                    name,
                    value,
                    why: "must be positive and finite",
                });
            }
        }
        for (name, value) in [("kappa", self.kappa), ("n", self.n)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ShearBandError::BadParameter {
                    name,
                    value,
                    why: "must be non-negative and finite",
                });
            }
        }
        let a = self.softening.a();
        if !a.is_finite() {
            return Err(ShearBandError::BadParameter {
                name: "a",
                value: a,
                why: "must be finite",
            });
        }
        Ok(())
    }

    /// The elastic shear wave speed `sqrt(mu / rho)` (2473.38 for Eq. 3.22).
    pub fn wave_speed(&self) -> f64 {
        (self.mu / self.rho).sqrt()
    }

    /// The flow stress `Y = g(theta) (1 + psi/psi0)^n` (Eq. 3.11 at zero plastic strain rate).
    pub fn flow_stress(&self, theta: f64, psi: f64) -> f64 {
        self.softening.g(theta) * (1.0 + psi / self.psi0).powf(self.n)
    }

    /// The plastic strain rate of the odd flow rule (module docs) and its derivatives, at
    /// particle `particle` (only used to name it in errors).
    ///
    /// # Errors
    /// [`ShearBandError::FlowStressVanished`] if `Y <= 0` or `1 + psi/psi0 <= 0`;
    /// [`ShearBandError::FlowRateOverflow`] if `(|s|/Y)^(1/m)` exceeds `1e300`.
    #[inline]
    pub fn flow_rate(
        &self,
        particle: usize,
        s: f64,
        theta: f64,
        psi: f64,
    ) -> Result<FlowRate, ShearBandError> {
        let base = 1.0 + psi / self.psi0;
        let g = self.softening.g(theta);
        let hardening = if base > 0.0 {
            base.powf(self.n)
        } else {
            f64::NAN
        };
        let y = g * hardening;
        let refused = y.is_nan() || y <= 0.0 || y.is_infinite() || !s.is_finite();
        if refused {
            return Err(ShearBandError::FlowStressVanished {
                particle,
                theta,
                psi,
                flow_stress: y,
            });
        }
        let abs_s = s.abs();
        if abs_s <= y {
            return Ok(FlowRate {
                hardening,
                ..FlowRate::default()
            });
        }
        let ln_p = (abs_s / y).ln() / self.m;
        if ln_p > 690.0 {
            return Err(ShearBandError::FlowRateOverflow {
                particle,
                ratio: abs_s / y,
            });
        }
        let p = ln_p.exp();
        let sign = s.signum();
        let c = p / (self.m * self.b);
        Ok(FlowRate {
            phi: sign * (p - 1.0) / self.b,
            d_s: c / abs_s,
            d_theta: -sign * c * self.softening.dg(theta) / g,
            d_psi: -sign * c * self.n / (self.psi0 + psi),
            hardening,
        })
    }
}

/// The shape of the initial temperature perturbation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PerturbationProfile {
    /// `(1 - y^2)^9 exp(-5 y^2)`, Eq. 3.19.
    #[default]
    Paper,
    /// `exp(-(y / width)^2)`, `0 < width <= 1`.
    Gaussian {
        /// The width in units of the half height.
        width: f64,
    },
}

impl PerturbationProfile {
    /// The profile at `y`, 1 at `y = 0`.
    pub fn at(&self, y: f64) -> f64 {
        match *self {
            Self::Paper => (1.0 - y * y).powi(9) * (-5.0 * y * y).exp(),
            Self::Gaussian { width } => (-(y / width).powi(2)).exp(),
        }
    }
}

/// The initial conditions of Eq. 3.19.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialConditions {
    /// The homogeneous temperature rise, 0.1003.
    pub theta0: f64,
    /// The amplitude of the temperature perturbation, 0.1 (0 for none).
    pub perturbation: f64,
    /// The shape of the perturbation.
    pub profile: PerturbationProfile,
    /// The initial work-hardening variable, 0.1.
    pub psi: f64,
}

impl Default for InitialConditions {
    fn default() -> Self {
        Self {
            theta0: 0.1003,
            perturbation: 0.1,
            profile: PerturbationProfile::Paper,
            psi: 0.1,
        }
    }
}

impl InitialConditions {
    /// The paper's conditions without the perturbation: a homogeneous state.
    pub fn homogeneous() -> Self {
        Self {
            perturbation: 0.0,
            ..Self::default()
        }
    }
    /// `theta(y, 0) = theta0 + perturbation (1 - y^2)^9 exp(-5 y^2)` (Eq. 3.19), or with the
    /// [`PerturbationProfile`] given.
    pub fn theta(&self, y: f64) -> f64 {
        self.theta0 + self.perturbation * self.profile.at(y)
    }
    /// `v(y, 0) = y`.
    pub fn v(&self, y: f64) -> f64 {
        y
    }
    /// `s(y, 0) = (1 + psi/psi0)^n g(theta(y, 0)) (1 + b)^m`: the stress at which the plastic
    /// strain rate is exactly 1 (with [`Affine`] softening this is Eq. 3.19 as printed).
    pub fn s(&self, material: &Material, y: f64) -> f64 {
        material.flow_stress(self.theta(y), self.psi) * (1.0 + material.b).powf(material.m)
    }
}
