//! The MSPH semi-discretisation of Eqs. 3.13-3.17 (Sec. 3.2).
//!
//! ## Unknowns
//! Up to five per particle, interleaved: the fields [`V`], [`S`], [`THETA`], [`PSI`],
//! [`GAMMA_P`] (velocity, shear stress, temperature rise, work-hardening variable, plastic
//! strain) that the problem's [`Physics`] needs, placed by [`Fields`]
//! ([`ShearBand::fields`]): five for the paper's problem, four without strain hardening
//! (`psi` dropped), two for the elastic wave pair. With particles sorted along `y`, the
//! Jacobian is banded.
//!
//! ## Equations at particle `i`
//! - `v_i' = (D s)_i / rho`, except `v_i' = 0` at the particles at `y = 0` and `y = 1`
//!   (Eq. 3.21 by the paper's device, Sec. 3.2);
//! - `s_i' = mu ((D v)_i - phi_i)`;
//! - `theta_i' = kappa (L theta)_i + s_i phi_i`;
//! - `psi_i' = s_i phi_i / (1 + psi_i/psi0)^n`;
//! - `gamma_p_i' = phi_i`,
//!
//! with `phi_i = phi(s_i, Y(theta_i, psi_i))` the odd flow rule of the [parent
//! module](super). Only `s_y`, `v_y` and `theta_yy` are MSPH estimates ([`Derivative::D`](msph::operators::Derivative::D)`(0)`
//! and [`Derivative::D2`](msph::operators::Derivative::D2)`(0, 0)` at Taylor order 2, Eq. 2.12); the local terms use the
//! particle values (the paper does not say which; only the derivatives need MSPH estimates).
//!
//! ## Symmetry and boundary conditions
//! Mirror planes at `y = 0` and `y = 1` (ghosts as in Sec. 3.2): `v` odd at `y = 0` (Eq. 3.20)
//! and odd about 1 at `y = 1` (`v(1) = 1`, Eq. 3.21); `s` and `theta` even at both (symmetry at
//! 0; at `y = 1` even `theta` is the insulated face, `theta_y = 0`, and even `s` is the
//! continuation consistent with a rigid loading platen, `v` held). The ghost weights are
//! folded onto their sources by [`msph::operators::Operators::operator`].
//!
//! ## Volumes
//! `V_j` are the 1D Voronoi cells ([`volumes_1d`](msph::cloud::volumes_1d)); the particles on the planes `y = 0` and
//! `y = 1` have no ghost of their own, so with [`BoundaryVolume::Mirrored`] (default) they get
//! the full cell, their half cell plus its mirror image, which makes the extended cloud a
//! Voronoi partition of the line. [`BoundaryVolume::Half`] keeps the half cells.
//!
//! ## Pair smoothing
//! The default is [`PairSmoothing::Mean`](msph::neighbours::PairSmoothing::Mean), `h_ij = (h_i + h_j) / 2`, chosen by the spectrum of
//! the linearised elastic part (`v' = s_y / rho`, `s' = mu v_y`) on the graded layouts
//! (`tests/shear_band/spectrum.rs`): with `Mean` no eigenvalue has a real part above
//! round-off, while the paper's reading [`PairSmoothing::Gather`](msph::neighbours::PairSmoothing::Gather) (`W(x_i - xi_j, h_i)`) and
//! [`PairSmoothing::Scatter`](msph::neighbours::PairSmoothing::Scatter) have growing modes where the spacing grades. The operator is far
//! from normal: in the energy norm `rho V v^2 + V s^2 / mu` its numerical abscissa is positive
//! (MSPH first derivatives on a graded cloud are not skew-adjoint), so short waves can grow
//! transiently; the [`ElasticPair`] below removes that. The measurements are in the crate's
//! `docs/model.md`.
//!
//! ## Elastic pair
//! [`Discretisation::elastic_pair`] chooses how `v_y` is built from the same MSPH `s_y`
//! ([`ElasticPair`]). With `M = diag(V)` (the cells of `[0, 1]`, half cells at the planes) the
//! discrete elastic energy `E = sum V_i (rho v_i^2 + s_i^2 / mu) / 2` changes under the elastic
//! part at the rate `v^T M P D_s s + s^T M D_v v` (`P` the free velocities). Summation by
//! parts, `M D_v = -(M P D_s)^T` on the free velocities, makes that zero: the operator is
//! skew-adjoint in the energy inner product, hence normal, without transient growth
//! ([`ElasticPair::Adjoint`]; `tests/shear_band/elastic_pair.rs`: `|A + A^T| / |A|` = 1.5e-16
//! in the energy coordinates against 3.5e-2 for [`ElasticPair::Msph`], numerical abscissa
//! round-off against 5.2e6). The held velocities enter through the offset that makes `v = y`
//! exact, so the homogeneous solution stays exact. The transpose of an MSPH operator is not a
//! consistent derivative where the grading of the spacing changes (the Eq. 3.25 layouts switch
//! from uniform to geometric at `y ~ 0.003` and back at `y ~ 0.1`): there the plain adjoint errs
//! by order 1 (max 1.0 on `v = y + 0.1 sin 2 pi y`, whose derivative reaches 1.63), against
//! 1.8e-4 for MSPH. [`ElasticPair::AdjointConsistent`] (default) adds to each row clear of
//! the planes the diagonal term that makes `v_y` of a constant vanish: max error 1.8e-2, a
//! non-skew part that is diagonal and local (`|A + A^T| / |A|` = 2.2e-3, numerical abscissa
//! 6.8e5 at `y ~ 0.003`, eigenvalues stable to round-off).
//! The measured runs of the three pairs are in the crate's `docs/model.md`.
//!
//! ## Schemes
//! What is done about the odd-even velocity mode after the collapse, and what it measures:
//! [`super::scheme`]. The default is [`Scheme::Staggered`]: particle `i`'s velocity unknown is the
//! velocity at the point `z_i` between particles `i` and `i + 1` (the last at `y = 1`,
//! [`ShearBand::velocity_positions`]), `D s` maps the particles' stresses to those points and
//! `D v` the points' velocities to the particles; only the velocity at `y = 1` is held.
//!
//! ## Jacobian
//! The operators are linear and the local terms are closed-form, so the Jacobian is analytic
//! ([`ShearBand::jacobian_values`]), on the pattern [`ShearBand::pattern`]: the union of the
//! operators' patterns placed in the interleaved layout plus the local 5x5 couplings, the
//! diagonal always present.

use super::{FlowRate, InitialConditions, Material, ShearBandError};
pub use crate::scheme::{Dissipation, Scheme, DEFAULT_STRENGTH};
use crate::units::Scales;
use msph::ode::{OdeSystem, RhsError};
use msph::sparse::{CsrMatrix, SparsityPattern};

pub use super::physics::{Face, Fields, Physics, GAMMA_P, PSI, S, THETA, V};

mod discretisation;
mod jacobian;
mod operators;
mod pattern;
pub use discretisation::{BoundaryVolume, Discretisation, ElasticPair};
pub use operators::{ElasticSpectrum, ShearOperators, Staggering};
use pattern::{jacobian_pattern, local_couplings, local_positions, operator_positions};

/// Which event functions [`ShearBand`] evaluates: `g_k = ds/dt(y = 0) + beta_k mu`, one per
/// `beta_k`, falling through zero when the stress at the band centre drops faster than `beta_k`
/// times the elastic loading rate `mu` (nondimensional strain rate 1). See
/// [`super::measure::t_asb`].
pub const DEFAULT_BETAS: [f64; 5] = [3.0, 10.0, 30.0, 100.0, 300.0];

/// The MSPH semi-discretisation of the ASB problem: an ODE system `y' = f(y)` of
/// [`Fields::per_particle`] `x particles` unknowns (module docs).
#[derive(Clone, Debug)]
pub struct ShearBand {
    y: Vec<f64>,
    /// The velocity's positions: the particles, or the staggered scheme's velocity points.
    y_v: Vec<f64>,
    /// The velocity's quadrature cells in `[0, 1]`.
    cells_v: Vec<f64>,
    material: Material,
    physics: Physics,
    fields: Fields,
    scales: Scales,
    ops: ShearOperators,
    pinned: Vec<bool>,
    /// The particle whose temperature is held (the one on `y = 1` with a held face).
    held_theta: Option<usize>,
    pattern: SparsityPattern,
    pos_ds: Vec<usize>,
    pos_dv: Vec<usize>,
    pos_lap: Vec<usize>,
    /// Positions of the dissipation's entries in the (v, v) and (s, s) blocks.
    pos_qv: Vec<usize>,
    pos_qs: Vec<usize>,
    /// `eps Q_v y_v`, subtracted so that the dissipation acts on `v - y_v` (`y_v` the
    /// velocity's positions).
    qv_y: Vec<f64>,
    /// The indices into [`LOCAL`] of the couplings between fields that are unknowns.
    local: Vec<usize>,
    /// Per particle, `local.len()` positions in the pattern, in the order of `local`.
    pos_local: Vec<usize>,
    betas: Vec<f64>,
    scratch: [Vec<f64>; 8],
    last_error: Option<ShearBandError>,
}

/// The local couplings (row field, column field) of one particle; those between fields
/// that are unknowns of the model enter its pattern.
const LOCAL: [(usize, usize); 16] = [
    (V, V),
    (S, S),
    (S, THETA),
    (S, PSI),
    (THETA, S),
    (THETA, THETA),
    (THETA, PSI),
    (PSI, S),
    (PSI, THETA),
    (PSI, PSI),
    (GAMMA_P, S),
    (GAMMA_P, THETA),
    (GAMMA_P, PSI),
    (GAMMA_P, GAMMA_P),
    (S, V),
    (V, S),
];

impl ShearBand {
    /// The model of the paper's problem (every term) on the sorted layout `y` (first
    /// particle at 0, last at 1).
    ///
    /// # Errors
    /// Bad material parameters, bad layout, unknown kernel, or an operator build failure.
    pub fn new(
        y: &[f64],
        material: Material,
        disc: &Discretisation,
    ) -> Result<Self, ShearBandError> {
        Self::with_physics(y, material, disc, Physics::full())
    }

    /// The model holding what `physics` needs (its fields, terms and operators) on the sorted
    /// layout `y`.
    ///
    /// # Errors
    /// As [`Self::new`], and a material that needs a term `physics` leaves out
    /// ([`Physics::check`]).
    pub fn with_physics(
        y: &[f64],
        material: Material,
        disc: &Discretisation,
        physics: Physics,
    ) -> Result<Self, ShearBandError> {
        material.validate()?;
        physics.check(&material)?;
        let ops = ShearOperators::for_physics(y, disc, &physics)?;
        Self::from_parts(y, material, ops, physics)
    }

    /// The model on the sorted points `y` with given spatial operators: the MSPH ones of
    /// [`ShearOperators::new`], or another discretisation's, such as the finite element
    /// reference of [`ShearOperators::finite_element`](super::fe); every term
    /// ([`Physics::full`]).
    ///
    /// # Errors
    /// Bad material parameters, a bad layout, or operators whose size is not `y.len()`.
    pub fn from_operators(
        y: &[f64],
        material: Material,
        ops: ShearOperators,
    ) -> Result<Self, ShearBandError> {
        Self::from_parts(y, material, ops, Physics::full())
    }

    /// [`Self::from_operators`] holding what `physics` needs: a Laplacian in `ops` is dropped
    /// without conduction.
    ///
    /// # Errors
    /// As [`Self::from_operators`]; conduction without a Laplacian in `ops`; a material that
    /// needs a term `physics` leaves out ([`Physics::check`]).
    pub fn from_parts(
        y: &[f64],
        material: Material,
        mut ops: ShearOperators,
        physics: Physics,
    ) -> Result<Self, ShearBandError> {
        material.validate()?;
        physics.check(&material)?;
        super::layout::validate(y)?;
        let n = y.len();
        let fields = physics.fields();
        check_operators(&mut ops, &material, &physics, n)?;
        // The held velocities: the particles on both planes, or the staggered scheme's point
        // on y = 1 (its velocity at y = 0 is the mirror image's, not a point).
        let (pinned, y_v, cells_v) = match &ops.staggering {
            None => (
                (0..n).map(|i| i == 0 || i == n - 1).collect(),
                y.to_vec(),
                msph::cloud::volumes_1d(y, 0.0, 1.0)?,
            ),
            Some(st) => (st.held(), st.positions.clone(), st.cells.clone()),
        };
        let held_theta = match physics.face {
            Face::Held(_) if fields.has(THETA) => Some(n - 1),
            _ => None,
        };
        let local = local_couplings(fields);
        let pattern = jacobian_pattern(&ops, fields, &local, n);
        let positions =
            |op: &CsrMatrix, rc: usize, cc: usize| operator_positions(&pattern, fields, op, rc, cc);
        let pos_ds = positions(&ops.ds.matrix, V, S);
        let pos_dv = positions(&ops.dv.matrix, S, V);
        let pos_lap = ops
            .lap
            .as_ref()
            .map_or(Vec::new(), |l| positions(&l.matrix, THETA, THETA));
        let (pos_qv, pos_qs, qv_y) = match &ops.dissipation {
            Some(d) => {
                let c = material.wave_speed();
                let qv_y = d.v.mul_vec(&y_v).iter().map(|x| c * x).collect();
                (positions(&d.v, V, V), positions(&d.s, S, S), qv_y)
            }
            None => (Vec::new(), Vec::new(), vec![0.0; n]),
        };
        let pos_local = local_positions(&pattern, fields, &local, n);
        Ok(Self {
            y: y.to_vec(),
            y_v,
            cells_v,
            material,
            physics,
            fields,
            scales: Scales::paper(),
            ops,
            pinned,
            held_theta,
            pattern,
            pos_ds,
            pos_dv,
            pos_lap,
            pos_qv,
            pos_qs,
            qv_y,
            local,
            pos_local,
            betas: DEFAULT_BETAS.to_vec(),
            scratch: Default::default(),
            last_error: None,
        })
    }

    /// Replaces the event thresholds `beta_k` (see [`DEFAULT_BETAS`]).
    pub fn with_event_thresholds(mut self, betas: &[f64]) -> Self {
        self.betas = betas.to_vec();
        self
    }

    /// Replaces the scales that turn the model's variables into physical units (default
    /// [`Scales::paper`]); they do not enter the equations.
    pub fn with_scales(mut self, scales: Scales) -> Self {
        self.scales = scales;
        self
    }

    /// The scales of the model's variables (Eq. 3.12).
    pub fn scales(&self) -> &Scales {
        &self.scales
    }

    /// The event thresholds `beta_k`.
    pub fn event_thresholds(&self) -> &[f64] {
        &self.betas
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.y.len()
    }
    /// Number of unknowns, [`Fields::per_particle`] `x particles`.
    pub fn unknowns(&self) -> usize {
        self.fields.per_particle() * self.y.len()
    }
    /// The fields and terms the model holds.
    pub fn physics(&self) -> &Physics {
        &self.physics
    }
    /// Where each field sits in the state.
    pub fn fields(&self) -> &Fields {
        &self.fields
    }
    /// The particle positions: where `s`, `theta`, `psi` and `gamma_p` sit (and `v`, except
    /// with [`Scheme::Staggered`]).
    pub fn positions(&self) -> &[f64] {
        &self.y
    }
    /// The velocity's positions: particle `i`'s `v` is the velocity at `velocity_positions()[i]`
    /// (the particles, except with [`Scheme::Staggered`]: its velocity points).
    pub fn velocity_positions(&self) -> &[f64] {
        &self.y_v
    }
    /// The velocity's quadrature cells in `[0, 1]` (half cells on the planes): the weights of
    /// the kinetic energy.
    pub fn velocity_cells(&self) -> &[f64] {
        &self.cells_v
    }
    /// Whether the velocity at `i` is held (the loaded face; with the collocated schemes also
    /// the particle at `y = 0`): its rate is zero.
    pub fn velocity_held(&self, i: usize) -> bool {
        self.pinned[i]
    }
    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }
    /// The folded operators.
    pub fn operators(&self) -> &ShearOperators {
        &self.ops
    }
    /// The Jacobian's sparsity pattern (module docs).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The last error the right-hand side refused a state with (the integrator only sees its
    /// message).
    pub fn last_error(&self) -> Option<&ShearBandError> {
        self.last_error.as_ref()
    }

    /// The initial state of Eq. 3.19, interleaved; `gamma_p = 0`. Fields that are not
    /// unknowns are left out.
    pub fn initial_state(&self, ic: &InitialConditions) -> Vec<f64> {
        let mut u = vec![0.0; self.unknowns()];
        let f = &self.fields;
        for (i, (&yi, &zi)) in self.y.iter().zip(&self.y_v).enumerate() {
            let values = [
                ic.v(zi),
                ic.s(&self.material, yi),
                ic.theta(yi),
                ic.psi,
                0.0,
            ];
            for (c, x) in values.into_iter().enumerate() {
                if let Some(k) = f.index(i, c) {
                    u[k] = x;
                }
            }
        }
        u
    }

    /// Field `c` at every particle of the state `u` (`None`: not an unknown of this model).
    pub fn field(&self, u: &[f64], c: usize) -> Option<Vec<f64>> {
        self.fields.field(u, c)
    }

    /// The plastic strain rate `phi` at every particle of state `u` (zero without plasticity).
    ///
    /// # Errors
    /// As [`Material::flow_rate`].
    pub fn plastic_rates(&self, u: &[f64]) -> Result<Vec<f64>, ShearBandError> {
        (0..self.particles())
            .map(|i| self.flow(i, u).map(|f| f.phi))
            .collect()
    }

    /// The flow rate at particle `i` of state `u`: zero without plasticity; without hardening
    /// `psi` does not enter (`n = 0`), and `psi = 0` is passed.
    #[inline]
    fn flow(&self, i: usize, u: &[f64]) -> Result<FlowRate, ShearBandError> {
        let f = &self.fields;
        match f.index(i, THETA) {
            None => Ok(FlowRate {
                hardening: 1.0,
                ..FlowRate::default()
            }),
            Some(t) => {
                let psi = f.index(i, PSI).map_or(0.0, |k| u[k]);
                self.material.flow_rate(i, u[f.at(i, S)], u[t], psi)
            }
        }
    }

    /// `dudt = f(u)`.
    ///
    /// # Errors
    /// The first particle (lowest index) whose flow rule refuses its state.
    pub fn rhs_into(&mut self, u: &[f64], dudt: &mut [f64]) -> Result<(), ShearBandError> {
        let n = self.particles();
        let fl = self.fields;
        let nc = fl.per_particle();
        let [v, s, th, sy, vy, thyy, qv, qs] = &mut self.scratch;
        for buf in [
            &mut *v, &mut *s, &mut *th, &mut *sy, &mut *vy, &mut *thyy, &mut *qv, &mut *qs,
        ] {
            buf.resize(n, 0.0);
        }
        for i in 0..n {
            v[i] = u[fl.at(i, V)];
            s[i] = u[fl.at(i, S)];
        }
        self.ops.ds.apply_into(s, sy);
        self.ops.dv.apply_into(v, vy);
        if let Some(lap) = &self.ops.lap {
            for (i, t) in th.iter_mut().enumerate() {
                *t = u[fl.at(i, THETA)];
            }
            lap.apply_into(th, thyy);
        }
        let m = &self.material;
        if let Some(d) = &self.ops.dissipation {
            let c = m.wave_speed();
            d.v.mul_vec_into(v, qv);
            d.s.mul_vec_into(s, qs);
            for i in 0..n {
                qv[i] = c * qv[i] - self.qv_y[i];
                qs[i] *= c;
            }
        } else {
            qv.iter_mut().chain(qs.iter_mut()).for_each(|x| *x = 0.0);
        }
        let conduction = self.ops.lap.is_some();
        let off = |c: usize| fl.offset(c);
        let (o_theta, o_psi, o_gp) = (off(THETA), off(PSI), off(GAMMA_P));
        for i in 0..n {
            // `v` and `s` are always a particle's first two unknowns ([`Fields`]).
            let o = &mut dudt[nc * i..nc * i + nc];
            o[V] = if self.pinned[i] {
                0.0
            } else {
                sy[i] / m.rho + qv[i]
            };
            let Some(ot) = o_theta else {
                // The elastic wave pair.
                o[S] = m.mu * vy[i] + qs[i];
                continue;
            };
            let theta = u[nc * i + ot];
            let psi = o_psi.map_or(0.0, |k| u[nc * i + k]);
            let f = m.flow_rate(i, s[i], theta, psi)?;
            let work = s[i] * f.phi;
            o[S] = m.mu * (vy[i] - f.phi) + qs[i];
            o[ot] = if self.held_theta == Some(i) {
                0.0
            } else if conduction {
                m.kappa * thyy[i] + work
            } else {
                work
            };
            if let Some(k) = o_psi {
                o[k] = work / f.hardening;
            }
            if let Some(k) = o_gp {
                o[k] = f.phi;
            }
        }
        Ok(())
    }

    /// `v_y` at particle `i` of state `u`, `(D v)_i`.
    fn velocity_gradient(&self, i: usize, u: &[f64]) -> f64 {
        let dv = &self.ops.dv;
        let (cols, w) = dv.matrix.row(i);
        cols.iter()
            .zip(w)
            .map(|(&j, &w)| w * u[self.fields.at(j, V)])
            .sum::<f64>()
            + dv.offset[i]
    }

    /// `ds/dt` at every particle, `mu ((D v)_i - phi_i)` (Eq. 3.16), divided by `mu`: the
    /// stress rate in units of the elastic loading rate (see [`super::measure::FrontArrivals`]).
    ///
    /// # Errors
    /// As [`Material::flow_rate`].
    pub fn stress_rates_over_mu(&self, u: &[f64]) -> Result<Vec<f64>, ShearBandError> {
        Ok(self.stress_rates_over_mu_with(u, &self.plastic_rates(u)?))
    }

    /// [`Self::stress_rates_over_mu`] with the plastic strain rates `phi` of `u` already at
    /// hand ([`Self::plastic_rates`], e.g. a [`super::measure::Snapshot`]'s): the same values,
    /// without evaluating the flow rule again.
    ///
    /// # Panics
    /// If `phi` does not hold one rate per particle.
    pub fn stress_rates_over_mu_with(&self, u: &[f64], phi: &[f64]) -> Vec<f64> {
        assert_eq!(phi.len(), self.particles(), "one plastic rate per particle");
        phi.iter()
            .enumerate()
            .map(|(i, &p)| {
                self.velocity_gradient(i, u) - p + self.stress_dissipation(i, u) / self.material.mu
            })
            .collect()
    }

    /// The dissipation's part of `ds/dt` at particle `i` (zero without one).
    fn stress_dissipation(&self, i: usize, u: &[f64]) -> f64 {
        self.ops.dissipation.as_ref().map_or(0.0, |d| {
            let (cols, w) = d.s.row(i);
            let qs: f64 = cols
                .iter()
                .zip(w)
                .map(|(&j, &w)| w * u[self.fields.at(j, S)])
                .sum();
            self.material.wave_speed() * qs
        })
    }

    /// The rate `dE/dt` at which the dissipation ([`Scheme::Dissipative`], [`Scheme::Staggered`]
    /// with a strength) changes the energy `sum_i (m^v_i rho v_i^2 + m_i s_i^2 / mu) / 2` with
    /// the quadrature `weights` `m` of the particles and the velocity's own cells `m^v`
    /// ([`Self::velocity_cells`]): not positive up to the work of `eps Q_v y` (zero for the
    /// continuation `v = y`); zero without dissipation.
    pub fn dissipation_power(&self, weights: &[f64], u: &[f64]) -> f64 {
        let Some(d) = &self.ops.dissipation else {
            return 0.0;
        };
        let (n, m) = (self.particles(), &self.material);
        let c = m.wave_speed();
        let v = self.fields.field(u, V).expect("v is always an unknown");
        let s = self.fields.field(u, S).expect("s is always an unknown");
        let (qv, qs) = (d.v.mul_vec(&v), d.s.mul_vec(&s));
        (0..n)
            .map(|i| {
                let pv = if self.pinned[i] {
                    0.0
                } else {
                    m.rho * v[i] * (c * qv[i] - self.qv_y[i])
                };
                self.cells_v[i] * pv + weights[i] * s[i] * c * qs[i] / m.mu
            })
            .sum()
    }

    /// The heat power through a held face at `y = 1` ([`Face::Held`]) with the quadrature
    /// `weights` `w`: what conduction takes from the particles off the face plus the plastic
    /// work the face particle `h` does not keep (its temperature is held),
    /// `sum_{i != h} w_i kappa (L theta)_i - w_h s_h phi_h`, the discrete `kappa theta_y(1)`
    /// (negative: heat leaves). Zero with an insulated face or without conduction and heat;
    /// `NaN` on a state the flow rule refuses.
    pub fn face_heat_power(&self, weights: &[f64], u: &[f64]) -> f64 {
        let Some(h) = self.held_theta else {
            return 0.0;
        };
        let f = &self.fields;
        let conduction = self.ops.lap.as_ref().map_or(0.0, |lap| {
            let theta = f.field(u, THETA).expect("a held face holds theta");
            let l = lap.apply(&theta);
            (0..self.particles())
                .filter(|&i| i != h)
                .map(|i| weights[i] * self.material.kappa * l[i])
                .sum()
        });
        match self.flow(h, u) {
            Ok(r) => conduction - weights[h] * u[f.at(h, S)] * r.phi,
            Err(_) => f64::NAN,
        }
    }

    /// `ds/dt` at the particle at `y = 0`, `mu ((D v)_0 - phi_0)`.
    ///
    /// # Errors
    /// As [`Material::flow_rate`] at particle 0.
    pub fn stress_rate_at_origin(&self, u: &[f64]) -> Result<f64, ShearBandError> {
        Ok(
            self.material.mu * (self.velocity_gradient(0, u) - self.flow(0, u)?.phi)
                + self.stress_dissipation(0, u),
        )
    }

    /// The event functions `g_k = ds/dt(y = 0) + beta_k mu` (see [`DEFAULT_BETAS`]). On a
    /// state the flow rule refuses at `y = 0`, every `g_k` is `-inf`.
    pub fn event_values(&self, u: &[f64], g: &mut [f64]) {
        let rate = self.stress_rate_at_origin(u).unwrap_or(f64::NEG_INFINITY);
        for (gk, &b) in g.iter_mut().zip(&self.betas) {
            *gk = rate + b * self.material.mu;
        }
    }

    pub(crate) fn set_last_error(&mut self, e: ShearBandError) {
        self.last_error = Some(e);
    }

    /// The index of a refusal's component in the state (the particle's temperature, or its
    /// stress for an overflow).
    fn refused_component(&self, e: &ShearBandError) -> Option<usize> {
        match e {
            ShearBandError::FlowStressVanished { particle, .. } => {
                self.fields.index(*particle, THETA)
            }
            ShearBandError::FlowRateOverflow { particle, .. } => self.fields.index(*particle, S),
            _ => None,
        }
    }
}

fn refusal(e: ShearBandError, component: Option<usize>) -> RhsError {
    let mut r = RhsError::from_source(e);
    r.component = component;
    r
}

impl OdeSystem for ShearBand {
    fn len(&self) -> usize {
        self.unknowns()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        self.rhs_into(y, dydt).map_err(|e| {
            let c = self.refused_component(&e);
            self.set_last_error(e.clone());
            refusal(e, c)
        })
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.pattern.clone())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        match self.jacobian_values(y, values) {
            Ok(()) => Ok(true),
            Err(e) => {
                let c = self.refused_component(&e);
                self.set_last_error(e.clone());
                Err(refusal(e, c))
            }
        }
    }
    fn num_events(&self) -> usize {
        self.betas.len()
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        self.event_values(y, g);
    }
}

/// Fits the operators to the physics and checks their sizes (for [`ShearBand::from_parts`]):
/// the Laplacian is dropped without conduction and required with it; `D_s`, `D_v`, the
/// Laplacian and the dissipation's `Q_v`, `Q_s` must be `n x n` (the operators with `n`
/// offsets), `n` the number of points.
///
/// # Errors
/// [`ShearBandError::BadParameter`] `kappa` for conduction without a Laplacian, `operator
/// size` for an operator of another size.
fn check_operators(
    ops: &mut ShearOperators,
    material: &Material,
    physics: &Physics,
    n: usize,
) -> Result<(), ShearBandError> {
    let conduction = physics.plasticity && physics.conduction;
    if !conduction {
        ops.lap = None;
    } else if ops.lap.is_none() {
        return Err(ShearBandError::BadParameter {
            name: "kappa",
            value: material.kappa,
            why: "conduction needs the operator theta -> theta_yy, which was not built",
        });
    }
    if let Some(st) = ops
        .staggering
        .as_ref()
        .filter(|st| st.positions.len() != n || st.cells.len() != n)
    {
        return Err(ShearBandError::BadParameter {
            name: "velocity points",
            value: st.positions.len() as f64,
            why: "the staggered scheme needs one velocity point per particle",
        });
    }
    let diss = ops.dissipation.as_ref().map(|d| [&d.v, &d.s]);
    let bad_diss = diss
        .iter()
        .flatten()
        .any(|q| q.nrows() != n || q.ncols() != n);
    for op in [Some(&ops.ds), Some(&ops.dv), ops.lap.as_ref()]
        .into_iter()
        .flatten()
    {
        if bad_diss || op.matrix.nrows() != n || op.matrix.ncols() != n || op.offset.len() != n {
            return Err(ShearBandError::BadParameter {
                name: "operator size",
                value: op.matrix.nrows() as f64,
                why: "each operator must be n x n with n offsets, n the number of points",
            });
        }
    }
    Ok(())
}
