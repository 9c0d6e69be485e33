//! The schemes of the elastic pair after the collapse ([`Scheme`], chosen by
//! [`Discretisation::scheme`](crate::model::Discretisation::scheme)): what is done about the
//! odd-even velocity mode that neither `s_y` nor `v_y` of the collocated pair sees, and the
//! hyperviscosity operators ([`Dissipation`]) two of them add. The stability check of the
//! linearised elastic part is the model's
//! ([`ShearOperators::elastic_audit`](crate::model::ShearOperators::elastic_audit)).
//!
//! - [`Scheme::Collocated`], the paper's: velocity and stress on the particles, nothing added.
//! - [`Scheme::Dissipative`]: the collocated pair plus the order-4 hyperviscosity of
//!   [`msph::derived::hyperviscosity`] on `v - y` and on `s`,
//!   `eps Q = -eps M^-1 L^T M H^3 L`, `eps = eps_0 sqrt(mu / rho)`, with `L` the MSPH
//!   Laplacian (odd parities for `v - y`, even for `s`), `H` the smoothing lengths and `M` the
//!   cells of `[0, 1]`. It only removes energy (booked in the energy balance,
//!   [`ShearBand::dissipation_power`](crate::model::ShearBand::dissipation_power)), damps the
//!   odd-even mode at a rate `~ eps / h` and vanishes as `h^3` on smooth fields.
//! - [`Scheme::Staggered`], stress points (the default): `s`, `theta`, `psi`, `gamma_p` on the
//!   particles `y_0 = 0 < ... < y_{n-1} = 1`, the velocity on the points
//!   `z_i = (y_i + y_{i+1}) / 2` and `z_{n-1} = 1` ([`Staggering`](crate::model::Staggering)),
//!   each first derivative taken from one set to the other by a rectangular MSPH operator
//!   ([`msph::operators::OperatorBuilder::targets`]); `v_y` by the
//!   [`ElasticPair`](crate::model::ElasticPair) (the adjoint-consistent pair by default). Each
//!   set has `h = c Delta` of its own spacing with [`STAGGERED_H_FACTOR`]; with a strength
//!   ([`STAGGERED_STRENGTH`] by default) the order-4 hyperviscosity
//!   `Q_v = -eps_0 M_v^-1 L_v^T M_v H_v^3 L_v` acts on the velocity points
//!   ([`Dissipation::staggered`]), `L_v` the three-point MSPH second derivative of
//!   [`NEAREST_H_FACTOR`], so that `Q_v` stays five points wide, inside the Jacobian's band.
//!   The kinetic energy is summed over the velocity points, the stored energies over the
//!   particles ([`crate::energy`]).
//!
//! The sweeps that chose the defaults (strengths, smoothing lengths, the targets against
//! 4000-particle runs) are in `crates/shear-band/docs/schemes.md`; one scheme on the 442
//! layout with its measures:
//!
//! ```text
//! cargo run --release -p shear-band --example shear_band_schemes -- --table --eta \
//!     --layouts 442 --schemes staggered,staggered=0,dissipative,collocated
//! ```
//!
//! The paper's own run is `--scheme collocated --integrator bdf` of the demo.

use crate::ShearBandError;
use msph::cloud::volumes_1d;
use msph::derived::hyperviscosity;
use msph::neighbours::Parity;
use msph::operators::{Derivative, Operators};
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// The scheme of the elastic pair after the collapse (module docs). The default is
/// [`Scheme::staggered`] (the choice is measured in `crates/shear-band/docs/schemes.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Scheme {
    /// The paper's: velocity and stress collocated on the particles, nothing added. Its
    /// defect: the odd-even velocity mode that neither `s_y` nor `v_y` sees grows after the
    /// collapse in the uniform core (`y <= 0.003`; RMS 6.2 at 61.5 us on the 442 layout) and
    /// drives the plastic strain at the centre 37 % above the refined layouts' by 61.5 us.
    Collocated,
    /// The collocated pair plus the order-`order` hyperviscosity of
    /// [`msph::derived::hyperviscosity`] on `v - y` (odd at both planes) and on `s` (even),
    /// with strength `eps = strength * sqrt(mu / rho)` and the smoothing lengths as `h`:
    /// `v' += eps Q_v (v - y)`, `s' += eps Q_s s`. It removes energy only (`<f, Q f>_M <= 0`),
    /// acts on the odd-even mode at the rate `~ eps / h`, and on the band's profile (width
    /// `w`) at `~ eps h^(order-1) / w^order`.
    Dissipative {
        /// The dimensionless strength `eps_0`.
        strength: f64,
        /// The order `2p` (4, 8, ...).
        order: usize,
    },
    /// Stress points: `s`, `theta`, `psi`, `gamma_p` on the particles, the velocity on the
    /// points between them ([`Staggering`](crate::model::Staggering)), each first derivative taken from one set to the
    /// other by a rectangular MSPH operator ([`msph::operators::OperatorBuilder::targets`]);
    /// `v_y` by [`Discretisation::elastic_pair`](super::model::Discretisation::elastic_pair)
    /// (the rectangular MSPH operator, or the negative adjoint of `s_y` between the two sets'
    /// cells). Nothing added: the odd-even mode of the collocated pair is not in its null
    /// space (docs/schemes.md, "Stress points").
    Staggered {
        /// `c` in `h = c Delta` of the scheme's operators: the two rectangular first
        /// derivatives (each point set's own spacing, [`crate::model::Staggering::new`]) and
        /// `theta_yy`; it replaces
        /// [`Discretisation::h_factor`](super::model::Discretisation::h_factor), which the
        /// scheme does not use. Default [`STAGGERED_H_FACTOR`] (docs/schemes.md, "Stress points":
        /// at the collocated schemes' 1.5 the band wanders off the centre).
        h_factor: f64,
        /// The dimensionless strength `eps_0` of the order-4 hyperviscosity on the velocity
        /// points ([`Dissipation::staggered`]; 0: none, the bare stress points). Default
        /// [`STAGGERED_STRENGTH`] (docs/schemes.md, "Stress points with dissipation").
        strength: f64,
    },
}

impl Default for Scheme {
    fn default() -> Self {
        Self::staggered()
    }
}

impl Scheme {
    /// The dissipative scheme at the strength and order measured best on the 442 layout (see
    /// docs/schemes.md, "Schemes").
    pub fn dissipative() -> Self {
        Self::Dissipative {
            strength: DEFAULT_STRENGTH,
            order: 4,
        }
    }

    /// The staggered scheme with the smoothing length measured best (docs/schemes.md, "Stress
    /// points").
    pub fn staggered() -> Self {
        Self::Staggered {
            h_factor: STAGGERED_H_FACTOR,
            strength: STAGGERED_STRENGTH,
        }
    }

    /// The strength `eps_0` of the scheme's hyperviscosity (0 for [`Scheme::Collocated`] and
    /// the bare stress points).
    pub fn strength(&self) -> f64 {
        match *self {
            Self::Collocated => 0.0,
            Self::Dissipative { strength, .. } | Self::Staggered { strength, .. } => strength,
        }
    }

    /// A short name: `collocated`, `dissipative` or `staggered`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Collocated => "collocated",
            Self::Dissipative { .. } => "dissipative",
            Self::Staggered { .. } => "staggered",
        }
    }
}

/// The default strength `eps_0` of [`Scheme::dissipative`] (docs/schemes.md, "Schemes").
pub const DEFAULT_STRENGTH: f64 = 7e-4;

/// The default `c` in `h = c Delta` of [`Scheme::staggered`]'s first derivatives (module
/// docs, "Stress points").
pub const STAGGERED_H_FACTOR: f64 = 1.0;

/// The default strength `eps_0` of the hyperviscosity on [`Scheme::staggered`]'s velocity
/// points (docs/schemes.md, "Stress points with dissipation").
pub const STAGGERED_STRENGTH: f64 = 1.5e-3;

/// `c` in `h = c Delta` of the velocity points' second derivative in
/// [`Dissipation::staggered`]: a support of `1.8 Delta` holds the two nearest neighbours only
/// (adjacent spacings of the Eq. 3.25 layouts and their refinements differ by at most 5 %, so
/// the second neighbours lie beyond `1.95 Delta`; measured: `Q_v` five points wide on 198 to
/// 2000 particles; a layout graded faster keeps more neighbours, a wider `Q_v`), so the MSPH moment
/// system is the three-point second difference, exact for quadratics whatever the kernel, and
/// `Q_v` is five points wide, inside the Jacobian's bandwidth of the elastic pair.
pub const NEAREST_H_FACTOR: f64 = 0.9;

/// The relative size below which a weight of the velocity points' second derivative is
/// dropped before [`Dissipation::staggered`] squares it ([`CsrMatrix::pruned`]): round-off.
const PRUNE: f64 = 1e-12;

/// The hyperviscosity operators of [`Scheme::Dissipative`] and of [`Scheme::Staggered`] with a
/// strength, `eps_0` folded in, without the wave speed `sqrt(mu / rho)` (the model multiplies
/// by it).
#[derive(Clone, Debug)]
pub struct Dissipation {
    /// On `v - y` (odd at both planes), `y` the velocity's positions: the particles, or the
    /// staggered scheme's velocity points.
    pub v: CsrMatrix,
    /// On `s` (even at both planes); an empty matrix (no entries) for the staggered scheme,
    /// whose stress needs none (docs/schemes.md, "Stress points with dissipation").
    pub s: CsrMatrix,
}

impl Dissipation {
    /// The hyperviscosity of `scheme` on the layout `y` with smoothing lengths `h`, from the
    /// MSPH second derivative in `ops` (`None` for [`Scheme::Collocated`] and
    /// [`Scheme::Staggered`], whose velocity points build theirs with [`Self::staggered`]).
    ///
    /// # Errors
    /// A bad layout, an order that is not a multiple of 4, a negative strength, or a second
    /// derivative that was not built.
    pub fn build(
        ops: &Operators<1>,
        y: &[f64],
        h: &[f64],
        scheme: Scheme,
    ) -> Result<Option<Self>, ShearBandError> {
        let even = [Parity::Even, Parity::Even];
        Ok(match scheme {
            Scheme::Collocated | Scheme::Staggered { .. } => None,
            Scheme::Dissipative { strength, order } => {
                let m = volumes_1d(y, 0.0, 1.0)?;
                let odd = [Parity::Odd, Parity::Odd];
                let lap_v = ops.operator(Derivative::D2(0, 0), &odd)?.matrix;
                let lap_s = ops.operator(Derivative::D2(0, 0), &even)?.matrix;
                Some(Self {
                    v: hyperviscosity(&lap_v, &m, h, order, strength)?,
                    s: hyperviscosity(&lap_s, &m, h, order, strength)?,
                })
            }
        })
    }

    /// The order-4 hyperviscosity of strength `strength` on the velocity points of
    /// [`Scheme::Staggered`], `Q_v = -eps_0 M_v^-1 L_v^T M_v H_v^3 L_v` with `L_v` the MSPH
    /// second derivative `lap_v` on the velocity points (`v - z` odd at both planes), `M_v`
    /// their `cells` and `H_v` their smoothing lengths `h` (its weights below `1e-12` of their
    /// row dropped first: the round-off of the neighbours at the kernel's edge); no term on
    /// the stress. The rows and
    /// columns of the `held` points are left out: `v - z` is zero there, so this changes
    /// nothing that is computed, and leaves `Q_v` negative semidefinite in `M_v` on the
    /// free points (`<f, Q_v f> = -eps_0 |H_v^{3/2} L_v f|^2` for `f` zero at the held
    /// points). `None` for `strength = 0`.
    ///
    /// # Errors
    /// Sizes that do not match, or a negative strength.
    pub fn staggered(
        lap_v: &CsrMatrix,
        cells: &[f64],
        h: &[f64],
        held: &[bool],
        strength: f64,
    ) -> Result<Option<Self>, ShearBandError> {
        if strength == 0.0 {
            return Ok(None);
        }
        let n = lap_v.nrows();
        if held.len() != n {
            return Err(ShearBandError::BadParameter {
                name: "held velocity points",
                value: held.len() as f64,
                why: "one flag per velocity point (a row of the second derivative)",
            });
        }
        // The stencil's neighbours at the edge of the support carry round-off weights only;
        // kept, they would double the reach of Q_v (and the Jacobian's bandwidth) for nothing.
        let lap_v = lap_v.pruned(PRUNE);
        let q = hyperviscosity(&lap_v, cells, h, 4, strength)?;
        let none =
            SparsityPattern::from_rows(n, vec![Vec::new(); n]).expect("empty rows are sorted");
        Ok(Some(Self {
            v: q.retain(|i, j, _| !held[i] && !held[j]),
            s: CsrMatrix::new(Arc::new(none), Vec::new()),
        }))
    }
}
