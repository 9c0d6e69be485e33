//! The energy balance of the shear band: the work done at the boundary against the change of
//! kinetic, elastic and thermal energy.
//!
//! Nondimensionally, per unit area of the half domain `[0, 1]`,
//!
//! `E = int_0^1 (rho v^2 / 2 + s^2 / (2 mu) + theta) dy`,
//!
//! and Eqs. 3.13-3.15 give `dE/dt = [s v]_0^1 + kappa [theta_y]_0^1 = s(1, t) v(1, t)` (the
//! plastic work `s gamma_p'` leaves the elastic energy and enters the heat equation unchanged,
//! `v(0) = 0`, both ends insulated). The residual
//!
//! `R(t) = E(t) - E(0) - int_0^t s(1) v(1) dt'`
//!
//! vanishes for the exact solution. The MSPH semi-discretisation does not conserve `E` exactly
//! (its first derivatives do not satisfy a summation-by-parts rule on a graded cloud), and the
//! integrator adds its own error, so `R` measures both.
//!
//! ## Quadrature
//! - In space: the particles' 1D Voronoi cells in `[0, 1]` ([`msph::cloud::volumes_1d`], half
//!   cells at the ends, summing to 1) as quadrature weights, whatever the boundary volumes the
//!   operators use. With the staggered scheme ([`super::model::Scheme::Staggered`]) the kinetic
//!   energy is summed over the velocity points with their own cells `M_v`
//!   ([`ShearBand::velocity_cells`]), the stored energies over the particles with theirs, `M_s`:
//!   the quadrature in which its adjoint pair conserves the elastic energy.
//! - In time: the boundary power `P = s(1) v(1)` by the trapezoidal rule on the times at which
//!   [`EnergyLedger::record`] is called (the run's output times). Its error is
//!   `-(T dt^2 / 12) P''`: with the run's output intervals (0.1 us, 0.002 us from 60 us) it is
//!   far below the spatial part (measured by halving the interval, see the run's report); the
//!   alternative, the work as an extra unknown of the ODE system, would change the system the
//!   integrator sees and its step sequence, which this diagnostic must not do.
//!
//! With the dissipative scheme ([`super::model::Scheme::Dissipative`]) the dissipation's power
//! `P_d` ([`ShearBand::dissipation_power`]) is integrated the same way
//! ([`EnergyLedger::dissipated`]) and enters the balance: `R = E - E(0) - W - int P_d dt`.
//!
//! With a held face (`loading.thermal_face = "held"`, [`crate::model::Face::Held`]) heat
//! leaves the slab through `y = 1` (`kappa theta_y(1) < 0`): its power `P_q`
//! ([`ShearBand::face_heat_power`]: what conduction takes from the particles off the face plus
//! the plastic work the held particle does not keep) is integrated the same way
//! ([`EnergyLedger::face_heat`]) and enters the balance, `R = E - E(0) - W - int P_d dt -
//! int P_q dt`. The thermal part of the residual then no longer checks conduction (it is booked
//! as the discretisation gives it); the rest of the balance is checked as before.
//!
//! The residual is reported relative to the energy exchanged with the boundary,
//! `int_0^t |P| dt'` ([`EnergyLedger::relative_residual`]).
//!
//! ## What it measures (442 particles, default discretisation)
//! | t (us) | rtol 1e-7 | rtol 1e-9 |
//! |---|---|---|
//! | 20 | 1.239e-4 | 1.241e-4 |
//! | 60.0 | 3.818e-4 | 3.823e-4 |
//! | 60.6 | 3.04e-3 | 2.57e-3 |
//! | 60.8 | 7.75e-2 | 7.59e-2 |
//! | 60.954 | 9.53e-2 | 9.18e-2 |
//! | 61.5 | 1.588e-1 | - |
//!
//! (relative residuals; energy exchanged 0.0163 at 20 us, 0.0494 at 61.5 us). Before the band
//! the residual is the spatial discretisation's: it changes by 5e-7 between the tolerances,
//! falls by 7.6 from 198 to 442 particles, and by 1.2e-7 when the output interval of the time
//! quadrature is halved (`tests/shear_band/energy.rs`). After localisation (60.4 us) the
//! discrete system *creates* energy, 4.7e-3 by 61 us against a kinetic energy of 3e-3: the
//! MSPH first derivatives on the graded layout are not skew-adjoint (see [`super::model`]:
//! the numerical abscissa of the elastic operator in the energy norm is positive) and the
//! short waves behind the unloading front grow; the tolerance changes that by a few percent
//! only. The residual is thus a measure of the spurious post-localisation oscillation.

use super::model::{ShearBand, S, THETA, V};
use super::ShearBandError;
use msph::cloud::volumes_1d;

/// The parts of the energy of a state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `int rho v^2 / 2 dy`.
    pub kinetic: f64,
    /// `int s^2 / (2 mu) dy`.
    pub elastic: f64,
    /// `int theta dy`.
    pub thermal: f64,
}

impl Energy {
    /// The total `kinetic + elastic + thermal`.
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic + self.thermal
    }
}

/// The quadrature weights of the model's particles: their Voronoi cells in `[0, 1]`.
///
/// # Errors
/// A layout that is not sorted in `[0, 1]` (the model has checked it already).
pub fn quadrature_weights(model: &ShearBand) -> Result<Vec<f64>, ShearBandError> {
    Ok(volumes_1d(model.positions(), 0.0, 1.0)?)
}

/// The energy of the interleaved state `u` with the quadrature `weights` of the particles
/// (stress, temperature) and the velocity's own cells ([`ShearBand::velocity_cells`]: the
/// same cells unless the scheme is staggered). Without plasticity `theta` is not an unknown and
/// no heat is produced: the thermal part is left at zero.
pub fn energy(model: &ShearBand, weights: &[f64], u: &[f64]) -> Energy {
    let m = model.material();
    let f = model.fields();
    let mut e = Energy::default();
    for ((i, &w), &wv) in weights.iter().enumerate().zip(model.velocity_cells()) {
        let (v, s) = (u[f.at(i, V)], u[f.at(i, S)]);
        e.kinetic += wv * 0.5 * m.rho * v * v;
        e.elastic += w * s * s / (2.0 * m.mu);
        if let Some(k) = f.index(i, THETA) {
            e.thermal += w * u[k];
        }
    }
    e
}

/// The boundary power `s(1) v(1)` of the state `u` of `model` (the last particle and the last
/// velocity position sit at `y = 1`).
pub fn boundary_power(model: &ShearBand, u: &[f64]) -> f64 {
    let (f, last) = (model.fields(), model.particles() - 1);
    u[f.at(last, S)] * u[f.at(last, V)]
}

/// The running energy balance of a run (module docs). Its fields are its whole state, so a
/// checkpoint can store and restore it exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyLedger {
    /// The quadrature weights.
    pub weights: Vec<f64>,
    /// `E` at the first recorded time.
    pub e0: f64,
    /// The last recorded time (nondimensional).
    pub t: f64,
    /// The boundary power at that time.
    pub power: f64,
    /// `int s(1) v(1) dt` so far (trapezoidal rule).
    pub work: f64,
    /// `int |s(1) v(1)| dt` so far.
    pub exchanged: f64,
    /// The dissipation's power at the last recorded time ([`ShearBand::dissipation_power`]).
    pub dissipation_power: f64,
    /// `int P_d dt` so far (trapezoidal rule): the energy the dissipation of
    /// [`crate::model::Scheme::Dissipative`] or [`crate::model::Scheme::Staggered`] with a
    /// strength has removed (negative), zero for the other schemes.
    pub dissipated: f64,
    /// The heat power through a held face at the last recorded time
    /// ([`ShearBand::face_heat_power`]; zero for an insulated face).
    pub face_power: f64,
    /// `int P_q dt` so far (trapezoidal rule): the heat that has left through a held face
    /// (negative), zero for an insulated one.
    pub face_heat: f64,
    /// The energy at the last recorded time.
    pub last: Energy,
}

impl EnergyLedger {
    /// Starts the balance at time `t` with state `u`.
    ///
    /// # Errors
    /// See [`quadrature_weights`].
    pub fn new(model: &ShearBand, t: f64, u: &[f64]) -> Result<Self, ShearBandError> {
        let weights = quadrature_weights(model)?;
        let last = energy(model, &weights, u);
        let dissipation_power = model.dissipation_power(&weights, u);
        let face_power = model.face_heat_power(&weights, u);
        Ok(Self {
            face_power,
            face_heat: 0.0,
            e0: last.total(),
            weights,
            t,
            power: boundary_power(model, u),
            work: 0.0,
            exchanged: 0.0,
            dissipation_power,
            dissipated: 0.0,
            last,
        })
    }

    /// Adds the state `u` at time `t` (not before the last recorded time; a repeated time adds
    /// nothing).
    pub fn record(&mut self, model: &ShearBand, t: f64, u: &[f64]) {
        let p = boundary_power(model, u);
        let pd = model.dissipation_power(&self.weights, u);
        let pq = model.face_heat_power(&self.weights, u);
        let dt = t - self.t;
        if dt > 0.0 {
            self.work += 0.5 * dt * (self.power + p);
            self.exchanged += 0.5 * dt * (self.power.abs() + p.abs());
            self.dissipated += 0.5 * dt * (self.dissipation_power + pd);
            self.face_heat += 0.5 * dt * (self.face_power + pq);
        }
        self.t = t;
        self.power = p;
        self.dissipation_power = pd;
        self.face_power = pq;
        self.last = energy(model, &self.weights, u);
    }

    /// `E(t) - E(0) - int_0^t s(1) v(1) dt' - int_0^t P_d dt' - int_0^t P_q dt'` at the last
    /// recorded time (`P_d` the dissipation's power, zero without dissipation; `P_q` the heat
    /// power through a held face, zero for an insulated one).
    pub fn residual(&self) -> f64 {
        self.last.total() - self.e0 - self.work - self.dissipated - self.face_heat
    }

    /// [`Self::residual`] over the energy exchanged `int |s(1) v(1)| dt` (`NaN` before any
    /// exchange).
    pub fn relative_residual(&self) -> f64 {
        if self.exchanged > 0.0 {
            self.residual() / self.exchanged
        } else {
            f64::NAN
        }
    }
}

/// The columns of the energy CSV (`energy.csv`): time, the three parts, the total, the boundary
/// work so far, the residual and the residual relative to the energy exchanged.
pub const ENERGY_HEADER: [&str; 8] = [
    "t_us",
    "kinetic",
    "elastic",
    "thermal",
    "energy",
    "boundary_work",
    "residual",
    "relative_residual",
];

impl EnergyLedger {
    /// The row of [`ENERGY_HEADER`] at the last recorded time, its time converted by `scales`.
    pub fn row(&self, scales: &crate::units::Scales) -> [f64; 8] {
        [
            scales.t_us(self.t),
            self.last.kinetic,
            self.last.elastic,
            self.last.thermal,
            self.last.total(),
            self.work,
            self.residual(),
            self.relative_residual(),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Discretisation;
    use crate::{InitialConditions, Material};

    /// The quadrature integrates the initial state's pieces as the midpoint-like rule should:
    /// `int theta0 dy = theta0` exactly for the homogeneous state, `int rho y^2 / 2 = rho / 6`
    /// to the quadrature's O(Delta^2) (here within 1 %).
    #[test]
    fn energy_of_the_homogeneous_state() {
        let y: Vec<f64> = (0..101).map(|i| i as f64 / 100.0).collect();
        let model = ShearBand::new(&y, Material::paper(), &Discretisation::default()).unwrap();
        let ic = InitialConditions::homogeneous();
        let u = model.initial_state(&ic);
        let w = quadrature_weights(&model).unwrap();
        let e = energy(&model, &w, &u);
        assert!((e.thermal - ic.theta0).abs() < 1e-14, "{}", e.thermal);
        let rho = Material::paper().rho;
        assert!(
            (e.kinetic / (rho / 6.0) - 1.0).abs() < 1e-2,
            "{}",
            e.kinetic
        );
        assert!((boundary_power(&model, &u) - u[model.fields().at(100, S)]).abs() < 1e-15);
        let mut ledger = EnergyLedger::new(&model, 0.0, &u).unwrap();
        ledger.record(&model, 1.0, &u);
        // Constant power P over [0, 1]: work P, residual -P (the state did not change).
        assert!((ledger.work - boundary_power(&model, &u)).abs() < 1e-15);
        assert!((ledger.relative_residual() + 1.0).abs() < 1e-15);
    }
}
