//! How the equations are discretised ([`Discretisation`]): the kernel, the smoothing length,
//! the pair rule, the volumes on the planes ([`BoundaryVolume`]), the elastic pair
//! ([`ElasticPair`]) and the scheme after the collapse. The model's docs explain each choice.

use super::Scheme;
use clap::ValueEnum;
use msph::neighbours::PairSmoothing;
use serde::{Deserialize, Serialize};

/// The volumes of the particles on the mirror planes ([`crate::model`] docs); a scene's
/// `numerics.boundary_volume` (`mirrored`, `half`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryVolume {
    /// The full mirrored cell (twice the half cell).
    #[default]
    #[value(help = "The full mirrored cell")]
    Mirrored,
    /// The half cell inside `[0, 1]`.
    #[value(help = "The half cell inside the slab")]
    Half,
}

/// How the equations are discretised.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretisation {
    /// The kernel by name ([`kernel_by_name`](msph::kernel::kernel_by_name)); default `gaussian` (Eq. 2.15).
    pub kernel: String,
    /// `c` in `h = c Delta` (Sec. 3.2); default 1.5.
    pub h_factor: f64,
    /// The pair smoothing rule; default [`PairSmoothing::Mean`] ([`crate::model`] docs).
    pub pair: PairSmoothing,
    /// The volumes at `y = 0` and `y = 1`; default [`BoundaryVolume::Mirrored`].
    pub boundary_volume: BoundaryVolume,
    /// How `v_y` is built ([`crate::model`] docs); default [`ElasticPair::AdjointConsistent`].
    pub elastic_pair: ElasticPair,
    /// The cure of the odd-even mode, if any ([`crate::scheme`]); default
    /// [`Scheme::staggered`] (it does not use [`Self::h_factor`]: its own `h_factor` is in the
    /// scheme).
    pub scheme: Scheme,
}

/// How the pair of first derivatives of the elastic part (`s_y` in the momentum equation,
/// `v_y` in the stress equation) is built ([`crate::model`] docs, "Elastic pair"). In every variant
/// `s_y` is the MSPH estimate (Eq. 2.12, `s` even at both planes). A scene's
/// `numerics.elastic_pair` (`msph`, `adjoint`, `adjoint-consistent`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ElasticPair {
    /// `v_y` by MSPH too, with its own parities (odd at `y = 0`, odd about 1 at `y = 1`).
    /// Consistent, but the elastic operator is not skew-adjoint in the energy norm: transient
    /// growth of short waves, which after the collapse costs about a million steps.
    #[value(help = "v_y by MSPH too")]
    Msph,
    /// `v_y = -M^{-1} (P D_s)^T M` on the free velocities (`M = diag(V)` with the half cells
    /// at the planes, `P` the rows of the free velocities), plus the offset that makes `v = y`
    /// exact. The elastic operator is exactly skew-adjoint in the energy inner product
    /// (energy conserved to round-off), but `v_y` is not consistent where the grading of the
    /// spacing changes (errors of order 1 at `y ~ 0.003` and `y ~ 0.1` on the Eq. 3.25
    /// layouts). Stable with every kernel: the pair to use with the truncated exponential.
    /// On the 442 layout its `t_ASB` (60.420 us) lies nearer the converged value (about
    /// 60.412 us) than the default's (60.393), but on the coarser layouts of Eq. 3.25 it lets
    /// large odd-even velocity modes grow after the collapse.
    #[value(help = "v_y the negative adjoint of s_y")]
    Adjoint,
    /// [`Self::Adjoint`] plus the diagonal term that makes `v_y` of a constant vanish in the
    /// rows clear of the planes: consistent (errors ~1e-2 at the grading changes, of the order
    /// of the jump of the spacing ratio there: refine with [`crate::layout::refined`], not by
    /// subdividing intervals), nearly skew-adjoint (the only non-skew part is diagonal and
    /// local). The default. Stable with the Gaussian and quartic kernels; with the truncated
    /// exponential (Eq. 3.26), whose derivative jumps at the support edge, it has a growing
    /// mode (Re = 188 at h = 1.5 Delta on the 442 layout; check with
    /// [`ShearOperators::elastic_spectrum`](super::ShearOperators::elastic_spectrum)).
    #[default]
    #[value(
        help = "The adjoint with the row-sum term that makes v_y of a constant vanish (default)"
    )]
    AdjointConsistent,
}

impl Default for Discretisation {
    fn default() -> Self {
        Self {
            kernel: "gaussian".into(),
            h_factor: 1.5,
            pair: PairSmoothing::Mean,
            boundary_volume: BoundaryVolume::Mirrored,
            elastic_pair: ElasticPair::AdjointConsistent,
            scheme: Scheme::default(),
        }
    }
}
