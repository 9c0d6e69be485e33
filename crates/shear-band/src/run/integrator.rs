//! The time integrator of a run: BDF (capped at [`RunConfig::max_order`]) or Radau IIA of
//! order 5 ([`TimeIntegrator`]), behind one type ([`RunIntegrator`]) the driver steps, and
//! the state a checkpoint keeps of either ([`IntegratorSnapshot`], in [`crate::state`]).

use crate::config::{RunConfig, TimeIntegrator};
use crate::model::ShearBand;
use crate::state::IntegratorSnapshot;
use crate::ShearBandError;
use msph::ode::{Bdf, BdfOptions, Integrator, OdeError, Radau, RadauOptions, Tolerance};

/// Radau's LU factors of step size `h_f` serve a step `h` while `|h / h_f - 1| <= 0.2`
/// ([`RadauOptions::refactor_ratio`]; RADAU5 refactorises at every new step size). Chosen by
/// measurement (`shear_band_integrators --refactor-ratio`): on the 442-particle run the
/// Newton iteration's slower contraction costs less than the factorisations it saves.
pub const RADAU_REFACTOR_RATIO: f64 = 0.2;

/// Radau re-evaluates the Jacobian after a step whose Newton contraction rate exceeded 0.01
/// ([`RadauOptions::jacobian_rate`]; RADAU5: 0.001), chosen with [`RADAU_REFACTOR_RATIO`].
pub const RADAU_JACOBIAN_RATE: f64 = 0.01;

/// Radau eliminates the unknowns whose Jacobian row and column hold at most 4 entries
/// ([`RadauOptions::condense_max_entries`]): psi and gamma_p, which only their own particle's
/// equations see, so its Newton systems are solved on `v`, `s` and `theta` alone (3 of the 5
/// unknowns per particle). Set to 0 in [`radau_options`]'s result to solve the full systems.
pub const RADAU_CONDENSE_MAX_ENTRIES: usize = 4;

/// Radau's Newton iteration stops at `θ/(1-θ) ||ΔW|| <= κ` with `κ` this many times RADAU5's
/// default `sqrt(rtol')` (`rtol' = 0.1 rtol^{2/3}`), capped at RADAU5's 0.03
/// ([`RadauOptions::newton_tol`]; see [`radau_newton_tol`]): at the paper's rtol 1e-7 it is
/// 0.03 instead of 1.5e-3. Chosen by measurement (`shear_band_integrators --newton-tol`, 442
/// particles to 61.5 us): 3534 right-hand sides and 2535 solves instead of 4577 and 3232,
/// 17 % less wall time. The demo's t_ASB moves from 60.39894 to 60.39843 us (60.39872 at
/// rtol 1e-10): a step-sequence change of 5e-4 us, of the size of the tolerance error itself.
/// Scaled with `sqrt(rtol')`, not fixed, so that tighter tolerances still converge their
/// Newton iterations proportionally (a fixed 0.03 at rtol 1e-9 leaves gamma_p(0) at 61.5 us
/// 2.4e-5 from the rtol 1e-10 value, against 4e-7 with RADAU5's `κ`).
pub const RADAU_NEWTON_TOL_FACTOR: f64 = 20.0;

/// `κ` of [`RADAU_NEWTON_TOL_FACTOR`] for the user's relative tolerance `rtol`.
pub fn radau_newton_tol(rtol: f64) -> f64 {
    let rtol_t = 0.1 * rtol.max(1e-15).powf(2.0 / 3.0);
    (RADAU_NEWTON_TOL_FACTOR * rtol_t.sqrt()).min(0.03)
}

/// The integrator of a run, either method.
pub enum RunIntegrator {
    /// BDF.
    Bdf(Bdf<ShearBand>),
    /// Radau IIA.
    Radau(Radau<ShearBand>),
}

/// BDF's options for `config`.
pub fn bdf_options(config: &RunConfig) -> BdfOptions {
    BdfOptions::default()
        .rtol(config.rtol)
        .atol(Tolerance::Scalar(config.atol))
        .max_steps(config.max_steps)
        .max_order(config.max_order)
}

/// Radau's options for `config`.
pub fn radau_options(config: &RunConfig) -> RadauOptions {
    let mut o = RadauOptions::with_tolerances(config.rtol, Tolerance::Scalar(config.atol));
    o.common.max_steps = config.max_steps;
    o.refactor_ratio = RADAU_REFACTOR_RATIO;
    o.jacobian_rate = RADAU_JACOBIAN_RATE;
    o.condense_max_entries = RADAU_CONDENSE_MAX_ENTRIES;
    o.newton_tol = Some(radau_newton_tol(config.rtol));
    o
}

impl RunIntegrator {
    /// `config`'s integrator started at `(0, u0)`.
    ///
    /// # Errors
    /// The integrator's refusal of the options or the initial state.
    pub fn new(config: &RunConfig, model: ShearBand, u0: &[f64]) -> Result<Self, OdeError> {
        Self::restart(config, model, 0.0, u0)
    }

    /// The integrator of `config` started afresh at `t0` from `u0`, as after a refinement of
    /// the layout: Radau IIA from its first step, BDF from order 1.
    ///
    /// # Errors
    /// The integrator's, on a state its first step cannot take.
    pub fn restart(
        config: &RunConfig,
        model: ShearBand,
        t0: f64,
        u0: &[f64],
    ) -> Result<Self, OdeError> {
        Ok(match config.integrator {
            TimeIntegrator::Bdf => Self::Bdf(Bdf::new(model, t0, u0, bdf_options(config))?),
            TimeIntegrator::Radau => Self::Radau(Radau::new(model, t0, u0, radau_options(config))?),
        })
    }

    /// `config`'s integrator continued from `snapshot` bit for bit.
    ///
    /// # Errors
    /// [`ShearBandError::Integration`]: a snapshot of the other method than `config`'s, or
    /// one that does not fit the model.
    pub fn from_snapshot(
        config: &RunConfig,
        model: ShearBand,
        snapshot: IntegratorSnapshot,
    ) -> Result<Self, ShearBandError> {
        let restored = match snapshot {
            IntegratorSnapshot::Bdf(s) if config.integrator == TimeIntegrator::Bdf => {
                Bdf::from_snapshot(model, *s, bdf_options(config)).map(Self::Bdf)
            }
            IntegratorSnapshot::Radau(s) if config.integrator == TimeIntegrator::Radau => {
                Radau::from_snapshot(model, *s, radau_options(config)).map(Self::Radau)
            }
            other => {
                return Err(ShearBandError::Integration(format!(
                    "the checkpoint holds a {} state, the run integrates with {}",
                    other.method().name(),
                    config.integrator.name()
                )))
            }
        };
        restored.map_err(|e| ShearBandError::Integration(e.to_string()))
    }

    /// The state to continue from.
    pub fn snapshot(&self) -> IntegratorSnapshot {
        match self {
            Self::Bdf(b) => IntegratorSnapshot::Bdf(Box::new(b.snapshot())),
            Self::Radau(r) => IntegratorSnapshot::Radau(Box::new(r.snapshot())),
        }
    }

    /// The integrator as the common interface.
    pub fn get(&self) -> &dyn Integrator<System = ShearBand> {
        match self {
            Self::Bdf(b) => b,
            Self::Radau(r) => r,
        }
    }

    /// The integrator as the common interface, mutable.
    pub fn get_mut(&mut self) -> &mut dyn Integrator<System = ShearBand> {
        match self {
            Self::Bdf(b) => b,
            Self::Radau(r) => r,
        }
    }
}
