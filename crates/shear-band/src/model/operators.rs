//! The MSPH operators of the model ([`ShearOperators`]): `s_y`, `v_y` by the elastic pair,
//! `theta_yy` where the problem conducts heat, and the dissipative scheme's hyperviscosity.

use super::{BoundaryVolume, Discretisation, Dissipation, ElasticPair, Face, Physics, Scheme};
use crate::ShearBandError;
use msph::cloud::{smoothing_lengths_1d, volumes_1d, Cloud};
use msph::derived::{affine_offset, negative_adjoint, Consistency};
use msph::kernel::kernel_by_name;
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, Operator, OperatorBuilder};

/// The folded MSPH operators of the problem on a layout.
#[derive(Clone, Debug)]
pub struct ShearOperators {
    /// `s -> s_y`, `s` even at both planes.
    pub ds: Operator,
    /// `v -> v_y`, `v` odd at `y = 0`, odd about 1 at `y = 1` (affine: an offset).
    pub dv: Operator,
    /// `theta -> theta_yy`, `theta` even at `y = 0` and at `y = 1` even (insulated face) or
    /// odd about the held value (held face); `None` when the problem has no conduction.
    pub lap: Option<Operator>,
    /// The dissipation of [`Scheme::Dissipative`] (`None` for the other schemes).
    pub dissipation: Option<Dissipation>,
}

impl ShearOperators {
    /// Builds the operators of the paper's problem (every term, insulated face) on the sorted
    /// layout `y` (checked by [`crate::layout::validate`]): [`Self::for_physics`] with
    /// [`Physics::full`].
    ///
    /// # Errors
    /// A bad layout, an unknown kernel, `h_factor <= 0`, or an operator build failure
    /// (ill-conditioned moment matrix, too few neighbours).
    pub fn new(y: &[f64], disc: &Discretisation) -> Result<Self, ShearBandError> {
        Self::for_physics(y, disc, &Physics::full())
    }

    /// Builds the operators `physics` needs: `s_y` and `v_y` always; `theta_yy` only with
    /// conduction; the second-derivative moments only for `theta_yy` or the dissipative
    /// scheme's hyperviscosity (see [`Self::names`]).
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn for_physics(
        y: &[f64],
        disc: &Discretisation,
        physics: &Physics,
    ) -> Result<Self, ShearBandError> {
        crate::layout::validate(y)?;
        let kernel = kernel_by_name(&disc.kernel).ok_or_else(|| ShearBandError::UnknownKernel {
            name: disc.kernel.clone(),
        })?;
        let h = smoothing_lengths_1d(y, disc.h_factor)?;
        let mut vol = volumes_1d(y, 0.0, 1.0)?;
        if disc.boundary_volume == BoundaryVolume::Mirrored {
            let n = vol.len();
            vol[0] *= 2.0;
            vol[n - 1] *= 2.0;
        }
        let conduction = physics.plasticity && physics.conduction;
        let second = conduction || disc.scheme != Scheme::Collocated;
        let cloud = Cloud::new(y.iter().map(|&yi| [yi]).collect(), vol, h.clone())?;
        let mut builder = OperatorBuilder::new(&cloud, &kernel)
            .mirror(MirrorPlane::new(0, 0.0))
            .mirror(MirrorPlane::new(0, 1.0))
            .pair_smoothing(disc.pair)
            .request(Derivative::D(0));
        if second {
            builder = builder.request(Derivative::D2(0, 0));
        }
        let ops = builder.build()?;
        let even = [Parity::Even, Parity::Even];
        let dissipation = Dissipation::build(&ops, y, &h, disc.scheme)?;
        let ds = ops.operator(Derivative::D(0), &even)?;
        let dv = match disc.elastic_pair {
            ElasticPair::Msph => {
                ops.operator(Derivative::D(0), &[Parity::Odd, Parity::OddAbout(1.0)])?
            }
            ElasticPair::Adjoint | ElasticPair::AdjointConsistent => {
                // The quadrature of [0, 1]: half cells at the planes, whatever the kernel sums use.
                let m = volumes_1d(y, 0.0, 1.0)?;
                let consistent = disc.elastic_pair == ElasticPair::AdjointConsistent;
                adjoint_velocity_derivative(&ds, &m, y, consistent)?
            }
        };
        let lap = if conduction {
            let face = match physics.face {
                Face::Insulated => Parity::Even,
                Face::Held(theta) => Parity::OddAbout(theta),
            };
            Some(ops.operator(Derivative::D2(0, 0), &[Parity::Even, face])?)
        } else {
            None
        };
        Ok(Self {
            ds,
            dv,
            lap,
            dissipation,
        })
    }

    /// The names of the operators built, in the order they are applied: `s_y`, `v_y`,
    /// `theta_yy` (conduction), and for the dissipative scheme the two second derivatives it
    /// is built from, `v_yy` (odd parities, for `Q_v`) and `s_yy` (even, for `Q_s`), then
    /// `Q_v` and `Q_s` (only the last two are kept).
    pub fn names(&self) -> Vec<&'static str> {
        let mut names = vec!["s_y", "v_y"];
        if self.lap.is_some() {
            names.push("theta_yy");
        }
        if self.dissipation.is_some() {
            names.extend(["v_yy (for Q_v)", "s_yy (for Q_s)", "Q_v", "Q_s"]);
        }
        names
    }
}

/// `D_v = -M^{-1} (P D_s)^T M` restricted to the free velocities (`1..n-1`), with
/// `M = diag(vol)` ([`msph::derived::negative_adjoint`]), and the offset
/// `b_i = 1 - sum_j (D_v)_ij y_j` that makes the homogeneous field `v = y` (`v_0 = 0`,
/// `v_{n-1} = 1` held) exact ([`msph::derived::affine_offset`]). With `consistent`, each row
/// whose `D_s` stencil reaches neither plane particle also gets `-sum_j (D_v)_ij` on its
/// diagonal, so that `D_v 1 = 0` there.
fn adjoint_velocity_derivative(
    ds: &Operator,
    vol: &[f64],
    y: &[f64],
    consistent: bool,
) -> Result<Operator, ShearBandError> {
    let n = y.len();
    let held: Vec<bool> = (0..n).map(|i| i == 0 || i == n - 1).collect();
    let consistency = if consistent {
        Consistency::ZeroRowSum
    } else {
        Consistency::None
    };
    let matrix = negative_adjoint(&ds.matrix, vol, &held, consistency)?;
    let offset = affine_offset(&matrix, y, &vec![1.0; n])?;
    Ok(Operator { matrix, offset })
}
