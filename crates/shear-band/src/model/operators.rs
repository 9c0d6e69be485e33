//! The MSPH operators of the model ([`ShearOperators`]): `s_y`, `v_y` by the elastic pair,
//! `theta_yy` where the problem conducts heat, and the dissipative scheme's hyperviscosity;
//! for the staggered scheme `s_y` and `v_y` between the particles and the velocity points
//! ([`Staggering`]).

use super::{BoundaryVolume, Discretisation, Dissipation, ElasticPair, Face, Physics, Scheme};
use crate::{Material, ShearBandError};
use msph::audit::{assemble_blocks, audit, AuditMode, AuditOptions, AuditReport, Block};
use msph::cloud::{smoothing_lengths_1d, volumes_1d, Cloud};
use msph::derived::{affine_offset, negative_adjoint, negative_adjoint_between, Consistency};
use msph::kernel::{kernel_by_name, Kernel};
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, Operator, OperatorBuilder};
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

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
    /// The dissipation of [`Scheme::Dissipative`], or of [`Scheme::Staggered`] with a strength
    /// (`None` for the other schemes).
    pub dissipation: Option<Dissipation>,
    /// The velocity points of [`Scheme::Staggered`] (`None`: the velocity sits on the
    /// particles). With them `ds` maps `s` on the particles to `s_y` on the velocity points
    /// (row `i`: velocity point `i`) and `dv` maps `v` on the velocity points to `v_y` on the
    /// particles.
    pub staggering: Option<Staggering>,
}

/// The velocity points of the staggered scheme ([`Scheme::Staggered`], module docs of
/// [`crate::scheme`], "Stress points"): `z_i = (y_i + y_{i+1}) / 2` for `i < n - 1`, and
/// `z_{n-1} = 1`, the loaded face, where the velocity is held.
#[derive(Clone, Debug, PartialEq)]
pub struct Staggering {
    /// The velocity points `z`, sorted, one per particle.
    pub positions: Vec<f64>,
    /// Their cells in `[0, 1]` (the quadrature `M_v` of the kinetic energy: `z_0`'s cell starts
    /// at the plane `y = 0`, `z_{n-1}` has the half cell at `y = 1`).
    pub cells: Vec<f64>,
    /// Their smoothing lengths as sources of `v_y` and targets of `s_y`.
    pub h: Vec<f64>,
}

impl Staggering {
    /// The velocity points of the sorted layout `y` (checked by [`crate::layout::validate`])
    /// with `h = h_factor Delta`: [`smoothing_lengths_1d`] of the points themselves (the larger
    /// distance to the two adjacent velocity points), except at `z_{n-1} = 1`, which is squeezed
    /// between `z_{n-2}` and its mirror image at half the spacing and takes the particle's
    /// smoothing length there instead.
    ///
    /// # Errors
    /// A bad layout or `h_factor <= 0`.
    pub fn new(y: &[f64], h_factor: f64) -> Result<Self, ShearBandError> {
        crate::layout::validate(y)?;
        let n = y.len();
        let mut positions: Vec<f64> = y.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        positions.push(1.0);
        let mut h = smoothing_lengths_1d(&positions, h_factor)?;
        h[n - 1] = smoothing_lengths_1d(y, h_factor)?[n - 1];
        let cells = volumes_1d(&positions, 0.0, 1.0)?;
        Ok(Self {
            positions,
            cells,
            h,
        })
    }

    /// The held velocity points: the last, on `y = 1`.
    pub fn held(&self) -> Vec<bool> {
        let n = self.positions.len();
        (0..n).map(|i| i == n - 1).collect()
    }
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

    /// The finite element reference's operators on the sorted mesh `y` (first node at 0, last at
    /// 1): the Galerkin linear-element `s_y`, `v_y` and `theta_yy` of [`crate::fe`]
    /// ([`crate::fe::fe_operators`]), no dissipation, collocated.
    ///
    /// # Errors
    /// A mesh that is not sorted, strictly increasing, from 0 to 1 ([`crate::layout::validate`]).
    pub fn finite_element(y: &[f64]) -> Result<Self, ShearBandError> {
        let (ds, dv, lap) = crate::fe::fe_operators(y)?;
        Ok(Self {
            ds,
            dv,
            lap: Some(lap),
            dissipation: None,
            staggering: None,
        })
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
        let cloud = Cloud::new(y.iter().map(|&yi| [yi]).collect(), vol, h.clone())?;
        if let Scheme::Staggered { h_factor, strength } = disc.scheme {
            return staggered(&cloud, y, disc, (h_factor, strength), physics, &*kernel);
        }
        let second = conduction || disc.scheme != Scheme::Collocated;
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
            staggering: None,
        })
    }

    /// The names of the operators built, in the order they are applied: `s_y`, `v_y` (staggered: between the two sets),
    /// `theta_yy` (conduction), and for the dissipative scheme the two second derivatives it
    /// is built from, `v_yy` (odd parities, for `Q_v`) and `s_yy` (even, for `Q_s`), then
    /// `Q_v` and `Q_s` (only the last two are kept); for the staggered scheme with a strength
    /// `v_yy` on the velocity points and `Q_v`.
    pub fn names(&self) -> Vec<&'static str> {
        let mut names = match self.staggering {
            None => vec!["s_y", "v_y"],
            Some(_) => vec![
                "s_y (particles -> velocity points)",
                "v_y (velocity points -> particles)",
            ],
        };
        if self.lap.is_some() {
            names.push("theta_yy");
        }
        match (&self.dissipation, &self.staggering) {
            (Some(_), None) => names.extend(["v_yy (for Q_v)", "s_yy (for Q_s)", "Q_v", "Q_s"]),
            (Some(_), Some(_)) => names.extend(["v_yy on the velocity points (for Q_v)", "Q_v"]),
            (None, _) => {}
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

/// The theta Laplacian of `physics` on the particles' `ops` (`None` without conduction).
fn laplacian(
    ops: Option<&msph::operators::Operators<1>>,
    physics: &Physics,
) -> Result<Option<Operator>, ShearBandError> {
    let Some(ops) = ops else {
        return Ok(None);
    };
    let face = match physics.face {
        Face::Insulated => Parity::Even,
        Face::Held(theta) => Parity::OddAbout(theta),
    };
    Ok(Some(
        ops.operator(Derivative::D2(0, 0), &[Parity::Even, face])?,
    ))
}

/// The operators of [`Scheme::Staggered`] on the particles' `cloud` (module docs of
/// [`crate::scheme`], "Stress points"): `s_y` from the particles to the velocity points (`s`
/// even at both planes); `v_y` from the velocity points to the particles, by the rectangular
/// MSPH operator (`v` odd at `y = 0`, odd about 1 at `y = 1`) or the negative adjoint of `s_y`
/// between the two sets' cells; `theta_yy` on the particles as for the other schemes; with a
/// `strength`, the hyperviscosity [`Dissipation::staggered`] on the velocity points from their
/// own MSPH second derivative (`v - z` odd at both planes). All with `h = h_factor Delta` (the
/// scheme's, not [`Discretisation::h_factor`]).
fn staggered(
    cloud: &Cloud<1>,
    y: &[f64],
    disc: &Discretisation,
    (h_factor, strength): (f64, f64),
    physics: &Physics,
    kernel: &(dyn Kernel + '_),
) -> Result<ShearOperators, ShearBandError> {
    let n = y.len();
    let st = Staggering::new(y, h_factor)?;
    let h_y = smoothing_lengths_1d(y, h_factor)?;
    // The particles with the scheme's smoothing length (the same cells): the sources of s_y
    // and the cloud of theta_yy.
    let sources = Cloud::new(
        y.iter().map(|&x| [x]).collect(),
        cloud.volumes().to_vec(),
        h_y.clone(),
    )?;
    let conduction = physics.plasticity && physics.conduction;
    let on_particles = if conduction {
        Some(
            planes(OperatorBuilder::new(&sources, kernel), disc)
                .request(Derivative::D2(0, 0))
                .build()?,
        )
    } else {
        None
    };
    let lap = laplacian(on_particles.as_ref(), physics)?;
    let z: Vec<[f64; 1]> = st.positions.iter().map(|&x| [x]).collect();
    let to_z = planes(OperatorBuilder::new(&sources, kernel), disc)
        .targets(&z, &st.h)
        .request(Derivative::D(0))
        .build()?;
    let even = [Parity::Even, Parity::Even];
    let ds = to_z.operator(Derivative::D(0), &even)?;
    let mut vol_v = st.cells.clone();
    if disc.boundary_volume == BoundaryVolume::Mirrored {
        vol_v[n - 1] *= 2.0;
    }
    let dissipation = if strength > 0.0 {
        // The nearest neighbours only (module docs of `crate::scheme`, "Stress points with
        // dissipation"): the smoothing length of `NEAREST_H_FACTOR`.
        let h_near = Staggering::new(y, crate::scheme::NEAREST_H_FACTOR)?.h;
        let near = Cloud::new(z.clone(), vol_v.clone(), h_near)?;
        let lap_v = planes(OperatorBuilder::new(&near, kernel), disc)
            .request(Derivative::D2(0, 0))
            .build()?
            .operator(Derivative::D2(0, 0), &[Parity::Odd, Parity::Odd])?;
        Dissipation::staggered(&lap_v.matrix, &st.cells, &st.h, &st.held(), strength)?
    } else {
        None
    };
    let dv = match disc.elastic_pair {
        ElasticPair::Msph => {
            let cloud_v = Cloud::new(z.clone(), vol_v, st.h.clone())?;
            let yt: Vec<[f64; 1]> = y.iter().map(|&x| [x]).collect();
            planes(OperatorBuilder::new(&cloud_v, kernel), disc)
                .targets(&yt, &h_y)
                .request(Derivative::D(0))
                .build()?
                .operator(Derivative::D(0), &[Parity::Odd, Parity::OddAbout(1.0)])?
        }
        ElasticPair::Adjoint | ElasticPair::AdjointConsistent => {
            let m_s = volumes_1d(y, 0.0, 1.0)?;
            let interp = if disc.elastic_pair == ElasticPair::AdjointConsistent {
                // The rows of s_y that reach across y = 0 (they change with the parity there):
                // v is odd at y = 0, so a constant is not a velocity field next to it.
                let odd0 = to_z.operator(Derivative::D(0), &[Parity::Odd, Parity::Even])?;
                let near0: Vec<bool> = (0..n)
                    .map(|j| ds.matrix.row(j) != odd0.matrix.row(j))
                    .collect();
                Some(interpolation(&ds.matrix, y, &st.positions, &near0))
            } else {
                None
            };
            let matrix =
                negative_adjoint_between(&ds.matrix, &m_s, &st.cells, &st.held(), interp.as_ref())?;
            let offset = affine_offset(&matrix, &st.positions, &vec![1.0; n])?;
            Operator { matrix, offset }
        }
    };
    Ok(ShearOperators {
        ds,
        dv,
        lap,
        dissipation,
        staggering: Some(st),
    })
}

/// The builder with the slab's mirror planes and the pair rule of `disc`.
fn planes<'a>(
    b: OperatorBuilder<'a, dyn Kernel + 'a, 1>,
    disc: &Discretisation,
) -> OperatorBuilder<'a, dyn Kernel + 'a, 1> {
    b.mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(0, 1.0))
        .pair_smoothing(disc.pair)
}

/// The linear interpolation of the velocity points `z` to the particles `y` (particle `i`
/// lies between `z_{i-1}` and `z_i`) for the consistency correction of
/// [`negative_adjoint_between`], with empty rows for the particles on the planes and for those
/// reached by a row of `ds` marked in `near0` (next to `y = 0`, where `v` is odd).
fn interpolation(ds: &CsrMatrix, y: &[f64], z: &[f64], near0: &[bool]) -> CsrMatrix {
    let n = y.len();
    let mut skip = vec![false; n];
    skip[0] = true;
    skip[n - 1] = true;
    for j in (0..n).filter(|&j| near0[j]) {
        for &i in ds.pattern().row(j) {
            skip[i] = true;
        }
    }
    let mut rows = Vec::with_capacity(n);
    let mut values = Vec::new();
    for i in 0..n {
        if skip[i] {
            rows.push(Vec::new());
            continue;
        }
        let w = (y[i] - z[i - 1]) / (z[i] - z[i - 1]);
        rows.push(vec![i - 1, i]);
        values.extend([1.0 - w, w]);
    }
    let pattern = SparsityPattern::from_rows(n, rows).expect("two sorted columns a row");
    CsrMatrix::new(Arc::new(pattern), values)
}

/// The spectrum of the linearised elastic part ([`ShearOperators::elastic_spectrum`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticSpectrum {
    /// The largest real part of an eigenvalue (the spectral abscissa), nondimensional 1/time.
    pub max_re: f64,
    /// The spectral radius.
    pub radius: f64,
}

impl ElasticSpectrum {
    /// Whether no eigenvalue has a real part above `1e-8` times the spectral radius: the
    /// round-off of a dense eigenvalue solve of this non-normal matrix (about `eps ||A||
    /// kappa_V`, with room for an eigenvector condition of `~1e7`). An instability that matters
    /// over a run (growth `e^(Re t)`, `t ~ 0.03`) has `Re > ~100`, i.e. `> 1e-6` of the radius
    /// on the Eq. 3.25 layouts (`rho(A) ~ 1e8`).
    pub fn is_stable(&self) -> bool {
        self.max_re <= 1e-8 * self.radius
    }

    /// The amplification `e^(max_re t)` of the worst mode over the nondimensional time `t`.
    pub fn growth_over(&self, t: f64) -> f64 {
        (self.max_re.max(0.0) * t).exp()
    }
}

impl ShearOperators {
    /// The eigenvalues of the linearised elastic part `v' = s_y / rho`, `s' = mu v_y` with the
    /// velocity held at both ends (the affine offsets do not enter), by a dense eigenvalue solve
    /// of the `2 n x 2 n` matrix: `O(n^3)`, about a second for the 442 particles of Eq. 3.25.
    /// Which pair rule, kernel and `h` give a stable semi-discretisation on a graded layout is
    /// not obvious (module docs); this is the check.
    pub fn elastic_spectrum(&self, material: &Material) -> ElasticSpectrum {
        let report = self
            .elastic_audit(material, AuditOptions::default().mode(AuditMode::Dense))
            .expect("the elastic operator's blocks have matching sizes");
        ElasticSpectrum {
            max_re: report.spectral_abscissa,
            radius: report.spectral_radius,
        }
    }

    /// The linearised elastic part `v' = s_y / rho`, `s' = mu v_y` (velocity held at both
    /// ends, affine offsets left out) as one CSR matrix over `(v, s)`, velocities first.
    /// With a dissipation ([`Scheme::Dissipative`], [`Scheme::Staggered`] with a strength) its
    /// blocks are included.
    pub fn elastic_operator(&self, material: &Material) -> CsrMatrix {
        let n = self.ds.matrix.nrows();
        let ds_free = zero_rows(&self.ds.matrix, &self.held_velocities());
        let c = material.wave_speed();
        let diss = self
            .dissipation
            .as_ref()
            .map(|d| (zero_rows(&d.v, &self.held_velocities()), d.s.clone()));
        let mut blocks = vec![
            Block {
                row: 0,
                col: 1,
                scale: 1.0 / material.rho,
                matrix: &ds_free,
            },
            Block {
                row: 1,
                col: 0,
                scale: material.mu,
                matrix: &self.dv.matrix,
            },
        ];
        if let Some((qv, qs)) = &diss {
            blocks.push(Block {
                row: 0,
                col: 0,
                scale: c,
                matrix: qv,
            });
            blocks.push(Block {
                row: 1,
                col: 1,
                scale: c,
                matrix: qs,
            });
        }
        assemble_blocks(&[n, n], &blocks).expect("square blocks of one size")
    }

    /// The held velocities: the particles on both planes, or with [`Scheme::Staggered`] the
    /// velocity point on `y = 1`.
    pub fn held_velocities(&self) -> Vec<usize> {
        let n = self.ds.matrix.nrows();
        match &self.staggering {
            None => vec![0, n - 1],
            Some(_) => vec![n - 1],
        }
    }

    /// The energy weights of the elastic energy over `(v, s)` on the layout `y` of these
    /// operators: [`Self::elastic_energy_weights`], with the velocity points' cells `M_v` for
    /// `v` when the scheme is staggered (`sum M_v rho v^2 / 2 + sum M_s s^2 / (2 mu)`).
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn energy_weights(
        &self,
        y: &[f64],
        material: &Material,
    ) -> Result<Vec<f64>, ShearBandError> {
        let mut w = Self::elastic_energy_weights(y, material)?;
        if let Some(st) = &self.staggering {
            for (wi, &m) in w.iter_mut().zip(&st.cells) {
                *wi = m * material.rho;
            }
        }
        Ok(w)
    }

    /// The energy weights of the elastic energy `sum V_i (rho v_i^2 + s_i^2 / mu) / 2` over
    /// `(v, s)`, with `V` the cells of `[0, 1]` (half cells at the planes), `v` and `s`
    /// collocated (see [`Self::energy_weights`] for the staggered scheme).
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn elastic_energy_weights(
        y: &[f64],
        material: &Material,
    ) -> Result<Vec<f64>, ShearBandError> {
        let v = volumes_1d(y, 0.0, 1.0)?;
        Ok(v.iter()
            .map(|&m| m * material.rho)
            .chain(v.iter().map(|&m| m / material.mu))
            .collect())
    }

    /// [`Self::elastic_operator`] in the energy coordinates, `W^{1/2} A W^{-1/2}` with `W` the
    /// energy weights of [`Self::energy_weights`] on the layout `y`: the same eigenvalues, and
    /// the energy norm becomes the Euclidean one. For an energy-conserving pair it is
    /// skew-symmetric, so a dense eigenvalue solve of it is accurate to `eps |A|`, while one of
    /// `A` itself carries the conditioning of `W^{1/2}` (cells from `1e-6` to `1e-2`, `rho` and
    /// `1 / mu` apart by orders of magnitude): on the refined layouts that round-off shows as
    /// a spurious spectral abscissa of `~1e-2` of the radius.
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn elastic_operator_in_energy_coordinates(
        &self,
        y: &[f64],
        material: &Material,
    ) -> Result<CsrMatrix, ShearBandError> {
        let w = self.energy_weights(y, material)?;
        let mut a = self.elastic_operator(material);
        for i in 0..a.nrows() {
            let range = a.pattern().row_range(i);
            let cols = a.pattern().row(i).to_vec();
            for (v, &j) in a.values_mut()[range].iter_mut().zip(&cols) {
                *v *= (w[i] / w[j]).sqrt();
            }
        }
        Ok(a)
    }

    /// The stability audit ([`msph::audit`]) of [`Self::elastic_operator`] with `opts` (give
    /// [`Self::energy_weights`] for the numerical abscissa in the energy norm).
    ///
    /// # Errors
    /// Bad weights in `opts`, or a dense eigenvalue solve that failed.
    pub fn elastic_audit(
        &self,
        material: &Material,
        opts: AuditOptions,
    ) -> Result<AuditReport, ShearBandError> {
        Ok(audit(&self.elastic_operator(material), &opts)?)
    }
}

/// `a` with the rows `rows` emptied (their entries set to zero).
pub(crate) fn zero_rows(a: &CsrMatrix, rows: &[usize]) -> CsrMatrix {
    let mut out = a.clone();
    for &i in rows {
        let r = out.pattern().row_range(i);
        out.values_mut()[r].iter_mut().for_each(|v| *v = 0.0);
    }
    out
}
