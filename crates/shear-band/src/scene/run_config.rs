//! The run a resolved scene describes.

use super::resolve::{non_negative, positive};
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
            None if nu.integrator != Some(TimeIntegrator::Bdf) => 2,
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
        config.physics = problem.physics;
        config.scales = problem.scales;
        config.initial = problem.initial;
        config.rtol = rtol;
        config.atol = atol;
        config.max_order = max_order;
        config.integrator = nu.integrator.unwrap_or(TimeIntegrator::Radau);
        config.t_end_us = problem.t_end_us;
        // The run's own time marks (history intervals, where the fine history starts, when
        // onsets are armed) are the paper's at 500 1/s: at another strain rate they are kept
        // at the same nominal strain (for the paper's scene the factor is exactly 1).
        let k = crate::units::STRAIN_RATE / problem.scales.strain_rate_per_s;
        if k != 1.0 {
            config.history_interval_us *= k;
            config.fine_history_from_us *= k;
            config.fine_history_interval_us *= k;
            config.onset_armed_from_us *= k;
        }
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
        // The staggered scheme does not read `h_factor` (its own is `staggered_h_factor`): the
        // discretisation keeps the default there.
        d.h_factor = match nu.h_factor {
            None if nu.scheme == Some(SchemeChoice::Staggered) => d.h_factor,
            h => positive("numerics.h_factor", h)?,
        };
        d.pair = match nu.pair.unwrap_or(PairChoice::Mean) {
            PairChoice::Gather => PairSmoothing::Gather,
            PairChoice::Scatter => PairSmoothing::Scatter,
            PairChoice::Mean => PairSmoothing::Mean,
        };
        d.elastic_pair = nu.elastic_pair.unwrap_or(ElasticPair::AdjointConsistent);
        d.scheme = match nu
            .scheme
            .unwrap_or(SchemeChoice::of(&crate::model::Scheme::default()))
        {
            SchemeChoice::Collocated => crate::model::Scheme::Collocated,
            SchemeChoice::Staggered => crate::model::Scheme::Staggered {
                h_factor: positive("numerics.staggered_h_factor", nu.staggered_h_factor)?,
                strength: non_negative("numerics.staggered_dissipation", nu.staggered_dissipation)?,
            },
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
        d.boundary_volume = nu.boundary_volume.unwrap_or(BoundaryVolume::Mirrored);
        if nu.refine == Some(true) {
            let um = problem.scales.um_per_y();
            config.refine = Some(crate::config::Refine {
                peak_intervals: positive(
                    "numerics.refine_peak_intervals",
                    nu.refine_peak_intervals,
                )?,
                min_spacing: positive("numerics.refine_min_spacing_um", nu.refine_min_spacing_um)?
                    / um,
            });
        }
        Ok(config)
    }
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
