//! The run a resolved scene describes.

use super::resolve::{positive, Scales};
use super::*;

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
        config.integrator = match nu.integrator.unwrap_or(IntegratorChoice::Radau) {
            IntegratorChoice::Bdf => crate::run::TimeIntegrator::Bdf,
            IntegratorChoice::Radau => crate::run::TimeIntegrator::Radau,
        };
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
