//! Which fields and terms a problem needs ([`Physics`]), and where each field sits in the
//! interleaved state ([`Fields`]): the one description the model, its Jacobian, the
//! measurements, the energy balance, the outputs and the checkpoints all read.
//!
//! A term a scene switches off is not computed and its field is not stored:
//! - no conduction (`kappa = 0`): no `kappa theta_yy` term, no Laplacian `theta -> theta_yy`
//!   is built and the Jacobian has no entries for it;
//! - no strain hardening (`n = 0`): the flow stress does not depend on `psi` (Eq. 3.11), so
//!   `psi` is not an unknown (4 per particle: `v, s, theta, gamma_p`);
//! - no plasticity: the elastic wave pair `v, s` alone (2 per particle); `theta`, `psi` and
//!   `gamma_p` do not enter it.
//!
//! [`Physics::full`] keeps every field and term (with `kappa = 0` or `n = 0` the terms are then
//! computed and multiplied by zero): the reference against which the reduced models are timed
//! (the crate's README).

use crate::{Material, ShearBandError};

/// Field id of the velocity `v`.
pub const V: usize = 0;
/// Field id of the shear stress `s`.
pub const S: usize = 1;
/// Field id of the temperature rise `theta`.
pub const THETA: usize = 2;
/// Field id of the work-hardening variable `psi`.
pub const PSI: usize = 3;
/// Field id of the plastic strain `gamma_p`.
pub const GAMMA_P: usize = 4;
/// The number of field ids.
pub const FIELD_IDS: usize = 5;
/// The fields' names, by id.
pub const FIELD_NAMES: [&str; FIELD_IDS] = ["v", "s", "theta", "psi", "gamma_p"];

/// The thermal condition at the face `y = 1`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Face {
    /// `theta_y = 0` (Eq. 3.21): `theta` even about `y = 1`.
    #[default]
    Insulated,
    /// `theta(1, t)` held at the given value: `theta - value` odd about `y = 1`, and the
    /// particle on the face keeps its temperature.
    Held(f64),
}

/// The fields and terms of a problem (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Physics {
    /// Plastic flow (Eqs. 3.11, 3.16-3.17); without it the model is the elastic wave pair.
    pub plasticity: bool,
    /// Heat conduction `kappa theta_yy` (Eq. 3.14).
    pub conduction: bool,
    /// Strain hardening: `psi` is an unknown (Eq. 3.15) and enters the flow stress.
    pub hardening: bool,
    /// The thermal condition at `y = 1`.
    pub face: Face,
}

impl Default for Physics {
    fn default() -> Self {
        Self::full()
    }
}

impl Physics {
    /// Every field and term, insulated face: the paper's model.
    pub fn full() -> Self {
        Self {
            plasticity: true,
            conduction: true,
            hardening: true,
            face: Face::Insulated,
        }
    }

    /// What `material` needs: conduction if `kappa > 0`, hardening if `n > 0`, with plastic
    /// flow, insulated face.
    pub fn of(material: &Material) -> Self {
        Self {
            plasticity: true,
            conduction: material.kappa > 0.0,
            hardening: material.n > 0.0,
            face: Face::Insulated,
        }
    }

    /// The elastic wave pair alone (no plastic flow, no heat).
    pub fn elastic() -> Self {
        Self {
            plasticity: false,
            conduction: false,
            hardening: false,
            face: Face::Insulated,
        }
    }

    /// The same with the thermal condition `face` at `y = 1`.
    pub fn with_face(self, face: Face) -> Self {
        Self { face, ..self }
    }

    /// The same with conduction and hardening on whatever the material needs, keeping the
    /// face and the choice of plasticity (which changes the problem, not only its cost): for
    /// timing a reduced model against the full one.
    pub fn all_terms(self) -> Self {
        Self {
            conduction: true,
            hardening: true,
            ..self
        }
    }

    /// Where each field sits in the state.
    pub fn fields(&self) -> Fields {
        Fields::new(self)
    }

    /// Checks that `material` needs no term this description leaves out.
    ///
    /// # Errors
    /// [`ShearBandError::BadParameter`]: `kappa > 0` without conduction, `n > 0` without
    /// hardening (their terms would be silently dropped).
    pub fn check(&self, material: &Material) -> Result<(), ShearBandError> {
        if self.plasticity && !self.conduction && material.kappa != 0.0 {
            return Err(ShearBandError::BadParameter {
                name: "kappa",
                value: material.kappa,
                why: "the model was built without conduction: give conductivity 0 or keep conduction on",
            });
        }
        if self.plasticity && !self.hardening && material.n != 0.0 {
            return Err(ShearBandError::BadParameter {
                name: "n",
                value: material.n,
                why: "the model was built without strain hardening: give n = 0 or keep psi as an unknown",
            });
        }
        Ok(())
    }
}

/// Where each field sits in the interleaved state: particle `i`'s field `c` is
/// `u[i * per_particle + offset(c)]`, the fields in the order of their ids (so `v` and `s`,
/// always unknowns, are at offsets 0 and 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    offsets: [Option<usize>; FIELD_IDS],
    per_particle: usize,
}

impl Fields {
    /// The fields `physics` needs.
    pub fn new(physics: &Physics) -> Self {
        let present = [
            true,
            true,
            physics.plasticity,
            physics.plasticity && physics.hardening,
            physics.plasticity,
        ];
        let mut offsets = [None; FIELD_IDS];
        let mut k = 0;
        for (c, &on) in present.iter().enumerate() {
            if on {
                offsets[c] = Some(k);
                k += 1;
            }
        }
        Self {
            offsets,
            per_particle: k,
        }
    }

    /// Unknowns per particle.
    pub fn per_particle(&self) -> usize {
        self.per_particle
    }

    /// Whether field `c` is an unknown.
    pub fn has(&self, c: usize) -> bool {
        self.offsets[c].is_some()
    }

    /// The offset of field `c` within a particle's unknowns (`None`: not an unknown).
    pub fn offset(&self, c: usize) -> Option<usize> {
        self.offsets[c]
    }

    /// The index of particle `i`'s field `c` in the state (`None`: not an unknown).
    #[inline]
    pub fn index(&self, i: usize, c: usize) -> Option<usize> {
        self.offsets[c].map(|o| i * self.per_particle + o)
    }

    /// The index of particle `i`'s field `c`, which must be an unknown.
    ///
    /// # Panics
    /// If field `c` is not an unknown.
    #[inline]
    pub fn at(&self, i: usize, c: usize) -> usize {
        self.index(i, c)
            .unwrap_or_else(|| panic!("{} is not an unknown of this model", FIELD_NAMES[c]))
    }

    /// Field `c` at every particle of the state `u` (`None`: not an unknown).
    pub fn field(&self, u: &[f64], c: usize) -> Option<Vec<f64>> {
        let o = self.offsets[c]?;
        Some(
            u.iter()
                .skip(o)
                .step_by(self.per_particle)
                .copied()
                .collect(),
        )
    }

    /// The ids of the unknowns, in their order within a particle.
    pub fn ids(&self) -> Vec<usize> {
        (0..FIELD_IDS).filter(|&c| self.has(c)).collect()
    }

    /// The names of the unknowns, in their order within a particle.
    pub fn names(&self) -> Vec<&'static str> {
        self.ids().into_iter().map(|c| FIELD_NAMES[c]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_follow_the_physics() {
        let full = Physics::full().fields();
        assert_eq!(full.per_particle(), 5);
        assert_eq!(full.index(3, PSI), Some(18));
        let mut p = Physics::full();
        p.hardening = false;
        let f = p.fields();
        assert_eq!(f.names(), ["v", "s", "theta", "gamma_p"]);
        assert_eq!((f.index(2, GAMMA_P), f.index(2, PSI)), (Some(11), None));
        let e = Physics::elastic().fields();
        assert_eq!((e.per_particle(), e.index(1, S)), (2, Some(3)));
        let u = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(e.field(&u, S), Some(vec![1.0, 3.0]));
        assert_eq!(e.field(&u, THETA), None);
    }
}
