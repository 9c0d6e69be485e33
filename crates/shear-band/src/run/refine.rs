//! The run's refinement around the band ([`RunConfig::refine`]): when it is due, the new
//! layout, and every unknown remapped onto it.
//!
//! **When.** At an output time from [`RunConfig::onset_armed_from_us`] on, when the plastic
//! strain rate's peak at half its height ([`Snapshot::rate_peak`]) spans fewer than
//! [`TRIGGER`] times [`Refine::peak_intervals`] of the coarsest particle interval under it
//! (before the collapse its flanks lie where the layout grades out; the margin keeps the peak
//! above the criterion itself between two output times, 0.002 us apart around the band).
//!
//! **Where.** The particles within [`ZONE`] peak widths of the peak's centre ask for the spacing
//! `width / (OVERSHOOT peak_intervals)` ([`OVERSHOOT`]: the peak then spans twice the criterion,
//! so that the band can halve its width before the next refinement), never below
//! [`Refine::min_spacing`]; the layout is refined by [`msph::refine::refine_line`] with the
//! grading [`GRADING`] (adjacent spacings within 4 %, as the Eq. 3.25 layouts' 5 %: the
//! three-point second derivative of the staggered scheme's hyperviscosity stays three
//! points wide, [`crate::scheme::NEAREST_H_FACTOR`]). At the smallest spacing nothing more
//! is done (and the run's resolution warning speaks).
//!
//! **The remap.** Every unknown by [`msph::refine::remap_operator`] at Taylor order 2 from the
//! old points to the new (the particles for `s`, `theta`, `psi`, `gamma_p`; the velocity's own
//! points for `v`, the staggered scheme's included), with the fields' parities at the planes
//! (`v` odd at 0 and odd about 1 at 1, `theta` odd about its held value at a held face, the
//! rest even), `h = 1.5 Delta` of each set: quadratics exactly, and the particles the
//! refinement keeps (all outside the stretch laid anew, and its two ends, `y = 0` among them)
//! keep their values exactly.

use super::RunConfig;
use crate::config::Refine;
use crate::energy::{energy, quadrature_weights};
use crate::measure::Snapshot;
use crate::model::{Face, ShearBand, GAMMA_P, PSI, S, THETA, V};
use crate::ShearBandError;
use msph::cloud::{smoothing_lengths_1d, Cloud};
use msph::kernel::kernel_by_name;
use msph::neighbours::{MirrorPlane, Parity};
use msph::refine::{refine_line, remap_operator, LineOptions, RemapOptions};

/// A refinement is due below this many times [`Refine::peak_intervals`].
pub const TRIGGER: f64 = 1.25;
/// A refinement makes the peak span this many times [`Refine::peak_intervals`].
pub const OVERSHOOT: f64 = 2.0;
/// The particles within this many peak widths of the peak's centre ask for the finer spacing.
pub const ZONE: f64 = 2.0;
/// The largest ratio of neighbouring spacings of the refined layout's graded request.
pub const GRADING: f64 = 1.04;
/// `c` in `h = c Delta` of the remap's clouds.
const REMAP_H_FACTOR: f64 = 1.5;

/// The state on a refined layout.
pub(super) struct Remapped {
    /// The model on the new layout.
    pub model: ShearBand,
    /// The state, remapped.
    pub u: Vec<f64>,
    /// For each new particle, the old one it is (`None`: inserted).
    pub origin: Vec<Option<usize>>,
    /// The particles added.
    pub added: usize,
    /// `E(new) - E(old)`.
    pub energy: f64,
}

/// The spacing asked for at each particle of `snapshot`, if a refinement is due (module docs).
pub(super) fn request(crit: &Refine, snapshot: &Snapshot) -> Option<Vec<f64>> {
    let p = snapshot.rate_peak(0.5)?;
    let (y, yc) = (&snapshot.y, snapshot.y[p.particle]);
    // The coarsest interval under the peak's half-height zone (its flanks may lie where the
    // layout grades out, coarser than at its top).
    let coarsest = y
        .windows(2)
        .filter(|w| w[1] >= yc - 0.5 * p.width && w[0] <= yc + 0.5 * p.width)
        .map(|w| w[1] - w[0])
        .fold(p.spacing, f64::max);
    if p.width / coarsest >= TRIGGER * crit.peak_intervals {
        return None;
    }
    let spacing = (p.width / (OVERSHOOT * crit.peak_intervals)).max(crit.min_spacing);
    if spacing >= 0.999 * coarsest {
        return None;
    }
    Some(
        y.iter()
            .map(|&yi| match (yi - yc).abs() <= ZONE * p.width {
                true => spacing,
                false => 1.0,
            })
            .collect(),
    )
}

/// The state `u` of `model` on the layout refined as `target` asks (`None`: nothing to add,
/// the smallest spacing reached).
///
/// # Errors
/// A finite element run; a refined layout whose operators or remap cannot be built.
pub(super) fn refine(
    config: &RunConfig,
    model: &ShearBand,
    u: &[f64],
    target: &[f64],
    crit: &Refine,
) -> Result<Option<Remapped>, ShearBandError> {
    let Some(d) = config.method.discretisation() else {
        return Err(not_served());
    };
    let opts = LineOptions {
        grading: GRADING,
        min_spacing: crit.min_spacing,
    };
    let r = refine_line(model.positions(), target, &opts)?;
    if r.added == 0 {
        return Ok(None);
    }
    let new_config = RunConfig {
        layout: r.positions.clone(),
        ..config.clone()
    };
    let new = new_config.model()?;
    let kernel = kernel_by_name(&d.kernel).ok_or_else(|| ShearBandError::UnknownKernel {
        name: d.kernel.clone(),
    })?;
    let remap_opts = RemapOptions {
        planes: vec![MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)],
        ..RemapOptions::default()
    };
    let particles = (
        cloud(model.positions(), &quadrature_weights(model)?)?,
        cloud(new.positions(), &quadrature_weights(&new)?)?,
    );
    let velocity = (
        cloud(model.velocity_positions(), model.velocity_cells())?,
        cloud(new.velocity_positions(), new.velocity_cells())?,
    );
    let theta_face = match model.physics().face {
        Face::Held(theta) => Parity::OddAbout(theta),
        Face::Insulated => Parity::Even,
    };
    let mut un = vec![0.0; new.unknowns()];
    for c in [V, S, THETA, PSI, GAMMA_P] {
        let Some(f) = model.field(u, c) else { continue };
        let (clouds, parity) = match c {
            V => (&velocity, [Parity::Odd, Parity::OddAbout(1.0)]),
            THETA => (&particles, [Parity::Even, theta_face]),
            _ => (&particles, [Parity::Even, Parity::Even]),
        };
        let op = remap_operator(&clouds.0, &clouds.1, &*kernel, &parity, &remap_opts)?;
        for (i, x) in op.apply(&f).into_iter().enumerate() {
            un[new.fields().at(i, c)] = x;
        }
    }
    let before = energy(model, &quadrature_weights(model)?, u).total();
    let after = energy(&new, &quadrature_weights(&new)?, &un).total();
    Ok(Some(Remapped {
        model: new,
        u: un,
        origin: r.origin,
        added: r.added,
        energy: after - before,
    }))
}

/// The points `x` with their cells and `h = 1.5 Delta`.
fn cloud(x: &[f64], cells: &[f64]) -> Result<Cloud<1>, ShearBandError> {
    Ok(Cloud::new(
        x.iter().map(|&p| [p]).collect(),
        cells.to_vec(),
        smoothing_lengths_1d(x, REMAP_H_FACTOR)?,
    )?)
}

/// The refinement of the finite element reference is not served.
pub(super) fn not_served() -> ShearBandError {
    ShearBandError::NotServed {
        what: "refinement of the finite element reference",
        fix: "refine MSPH runs only (numerics.refine = false with the finite elements)",
    }
}
