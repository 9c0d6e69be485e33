//! From a scene in physical units to the equations' variables (Eq. 3.12).

use super::*;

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
    /// The fields and terms the problem needs ([`crate::model::Physics`]): conduction if the
    /// conductivity is positive, `psi` if `n > 0`, plastic flow unless switched off; every
    /// term with `numerics.all_terms`.
    pub physics: crate::model::Physics,
    /// The scales of Eq. 3.12.
    pub scales: Scales,
    /// The final time, microseconds.
    pub t_end_us: f64,
}

fn shown(v: Option<f64>) -> String {
    v.map_or("missing".into(), |x| x.to_string())
}

pub(super) fn positive(key: &'static str, v: Option<f64>) -> Result<f64, SceneError> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        other => Err(SceneError::BadValue {
            key,
            value: shown(other),
            fix: "must be positive and finite".into(),
        }),
    }
}

pub(super) fn non_negative(key: &'static str, v: Option<f64>) -> Result<f64, SceneError> {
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
    /// The problem this scene states, after [`Scene::paper`]'s defaults are laid under it; the
    /// resolved scene holds only the keys its choices read ([`Scene::not_read`]).
    ///
    /// # Errors
    /// [`SceneError::BadValue`] naming the key: a constant that is negative, zero where it
    /// must be positive, or not finite; a softening coefficient that makes the flow stress
    /// vanish at `t = 0` anywhere in the slab; a Gaussian perturbation wider than the slab.
    pub fn resolve(self) -> Result<(Scene, Problem), SceneError> {
        let s = Scene::paper().overlay(self);
        let choices = s.choices();
        let s = s.without_not_read(&choices);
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
        let width_m = match i.perturbation_width_m {
            None => 0.0,
            w => non_negative("initial.perturbation_width_m", w)?,
        };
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
        let face = match thermal_face {
            ThermalFace::Insulated => crate::model::Face::Insulated,
            ThermalFace::Held => crate::model::Face::Held(initial.theta(1.0)),
        };
        let mut physics = crate::model::Physics::of(&material).with_face(face);
        if m.plasticity == Some(false) {
            physics = crate::model::Physics::elastic().with_face(face);
        }
        if s.numerics.all_terms == Some(true) {
            physics = physics.all_terms();
        }
        let problem = Problem {
            material,
            initial,
            perturbation: (shape, width),
            thermal_face,
            physics,
            scales,
            t_end_us,
        };
        Ok((s, problem))
    }
}
