//! Checks before a run that catch configurations known to go wrong, cheaply enough to run by
//! default ([`preflight`]): a smoothing length whose support spans the slab, and a growing
//! mode of the linearised elastic part ([`fast_elastic_spectrum`]).

use super::{Method, RunConfig};
use crate::model::{ElasticSpectrum, ShearOperators};
use crate::{Material, ShearBandError};
use msph::audit::{eigenvalues, rightmost_eigenvalues, RightmostOptions};
use msph::cloud::smoothing_lengths_1d;
use msph::kernel::kernel_by_name;
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// A warning from [`preflight`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// The kernel's support (`support * h`) at some particle spans more than
    /// [`SUPPORT_LIMIT`] of the slab `0 <= y <= 1`: the particles there see a large part of
    /// the slab, the operators are no longer local, and the band (about 0.004 wide) cannot be
    /// resolved.
    SupportSpansSlab {
        /// The option that sets it: `--h-factor` (collocated and dissipative schemes) or
        /// `--staggered-h-factor` (the staggered scheme).
        option: &'static str,
        /// The `h` factor `c` of `h = c Delta` of the scheme's operators.
        h_factor: f64,
        /// The particle with the widest support.
        particle: usize,
        /// Its support radius, in units of the slab half-height (the fraction of the slab).
        radius: f64,
    },
    /// The linearised elastic part has an eigenvalue with a growing real part
    /// ([`ElasticSpectrum::is_stable`]).
    GrowingMode {
        /// The spectrum.
        spectrum: ElasticSpectrum,
        /// The amplification of the worst mode over the run, `e^(max_re t_end)`.
        growth: f64,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SupportSpansSlab {
                option,
                h_factor,
                particle,
                radius,
            } => write!(
                f,
                "{option} {h_factor}: the kernel's support at particle {particle} spans {:.0} % of the slab (0 <= y <= 1): the operators are not local and cannot resolve a band; the paper uses --h-factor 1.5 (collocated), the staggered scheme --staggered-h-factor {}", 100.0 * radius, crate::scheme::STAGGERED_H_FACTOR
            ),
            Self::GrowingMode { spectrum, growth } => write!(
                f,
                "the linearised elastic part has a growing mode (largest real part {:.3e}, {:.1e} of the spectral radius): it grows by a factor {growth:.3e} over the run; try --elastic-pair adjoint (skew-adjoint in the energy norm)",
                spectrum.max_re,
                spectrum.max_re / spectrum.radius
            ),
        }
    }
}

/// The spectrum of the linearised elastic part `v' = P D_s s / rho`, `s' = mu D_v v` (velocity
/// held at both ends, `P` zeroing those rows), as [`ShearOperators::elastic_spectrum`] gives
/// it, from an `n x n` eigenvalue problem instead of `2n x 2n`: for `A = [0, B; C, 0]` with
/// `B = P D_s / rho`, `C = mu D_v`, `A (p, q) = lambda (p, q)` gives `B C p = lambda^2 p`, so
/// the eigenvalues of `A` are the square roots `+-sqrt(mu_k)` of those of `B C`. The spectral
/// abscissa is `max |Re sqrt(mu_k)|`, the radius `sqrt(max |mu_k|)`. About 8 times fewer flops
/// (0.3 s at 442 particles); `tests/shear_band/preflight.rs` checks it against the full solve.
/// The eigenvalues come from [`msph::audit::eigenvalues`].
/// It is the spectrum of the elastic pair alone: a dissipative scheme's hyperviscosity is left
/// out, so the check speaks for the pair the dissipation is added to.
pub fn fast_elastic_spectrum(
    ops: &ShearOperators,
    material: &Material,
) -> Result<ElasticSpectrum, ShearBandError> {
    let n = ops.ds.matrix.nrows();
    // B C row by row (B's rows of the held velocities are zero), accumulated densely.
    let mut acc = vec![0.0; n];
    let mut seen = vec![usize::MAX; n];
    let mut rows = Vec::with_capacity(n);
    let mut values = Vec::new();
    let held = ops.held_velocities();
    for i in 0..n {
        let mut cols = Vec::new();
        if !held.contains(&i) {
            let (bc, bw) = ops.ds.matrix.row(i);
            for (&k, &b) in bc.iter().zip(bw) {
                let (cc, cw) = ops.dv.matrix.row(k);
                for (&j, &c) in cc.iter().zip(cw) {
                    if seen[j] != i {
                        seen[j] = i;
                        cols.push(j);
                    }
                    acc[j] += b / material.rho * material.mu * c;
                }
            }
        }
        cols.sort_unstable();
        values.extend(cols.iter().map(|&j| std::mem::take(&mut acc[j])));
        rows.push(cols);
    }
    let pattern = SparsityPattern::from_rows(n, rows).expect("sorted rows within 0..n");
    let bc = CsrMatrix::new(Arc::new(pattern), values);
    let ev = eigenvalues(&bc).map_err(ShearBandError::Operators)?;
    // lambda = +-sqrt(mu_k): |Re sqrt(z)| = sqrt((|z| + Re z) / 2).
    let modulus = |&(re, im): &(f64, f64)| re.hypot(im);
    Ok(ElasticSpectrum {
        max_re: ev
            .iter()
            .map(|z| (0.5 * (modulus(z) + z.0)).max(0.0).sqrt())
            .fold(f64::NEG_INFINITY, f64::max),
        radius: ev.iter().map(modulus).fold(0.0, f64::max).sqrt(),
    })
}

/// The most particles [`preflight`] checks by the dense [`fast_elastic_spectrum`] (`O(n^3)`:
/// 0.3 s at 442 particles, 22 s at 4000); above, by [`sparse_elastic_spectrum`].
pub const DENSE_CHECK_PARTICLES: usize = 1000;

/// The spectrum of the same linearised elastic pair as [`fast_elastic_spectrum`] (the
/// dissipation left out) at any size: the `2n x 2n` operator of
/// [`ShearOperators::elastic_operator`] in the energy coordinates `W^(1/2) A W^(-1/2)`,
/// `W` the energy's weights `rho M_v` (velocities) and `M / mu` (stresses), `M_v` the
/// velocity's cells and `M` the particles': the spectral abscissa by shift-invert Arnoldi on
/// faer's sparse LU ([`msph::audit::rightmost_eigenvalues`], without left vectors: the
/// energy coordinates make the pair nearly normal, `kappa ~ 1`), returned as the rightmost
/// eigenvalue found plus its residual bound; the radius bounded above by `max_i sum_j |B_ij|`
/// (so [`ElasticSpectrum::is_stable`]'s `1e-8` of it is at most as strict as the dense
/// check's). `O(n)` per iteration on the banded LU (0.13 s at 4000 particles). Its limit: a
/// real shift finds the eigenvalues nearest it, the slow modes of the pair; a growing mode far
/// up the imaginary axis is not among them (the exponential kernel's, Re 188 on the 442
/// layout, which the dense check finds, is missed: `tests/shear_band/preflight.rs`), and the
/// Bendixson certificate does not reach across the pair's imaginary axis. On the stable pairs
/// both checks agree.
///
/// # Errors
/// Operators or cells that do not match, or an LU that fails.
pub fn sparse_elastic_spectrum(
    ops: &ShearOperators,
    material: &Material,
    velocity_cells: &[f64],
    cells: &[f64],
) -> Result<ElasticSpectrum, ShearBandError> {
    let mut pair = ops.clone();
    pair.dissipation = None;
    let mut b = pair.elastic_operator(material);
    let w: Vec<f64> = velocity_cells
        .iter()
        .map(|&m| material.rho * m)
        .chain(cells.iter().map(|&m| m / material.mu))
        .collect();
    // B = W^(1/2) A W^(-1/2): the energy coordinates, where the pair is nearly skew.
    for i in 0..b.nrows() {
        let range = b.pattern().row_range(i);
        let cols: Vec<usize> = b.pattern().row(i).to_vec();
        for (v, j) in b.values_mut()[range].iter_mut().zip(cols) {
            *v *= (w[i] / w[j]).sqrt();
        }
    }
    // One pass at a shift of the slowest mode's order (`pi c / 2` for the slab): the
    // eigenvalues nearest it are the slow ones of the pair.
    let mut opts = RightmostOptions::default()
        .count(CHECK_EIGENVALUES)
        .shift(material.wave_speed());
    opts.condition = false;
    opts.tol = CHECK_TOL;
    let right = rightmost_eigenvalues(&b, &opts)?;
    // The radius bounded by the largest row sum of |B| (the energy coordinates make B nearly
    // skew, so it is close to the radius): no Arnoldi on B for it.
    let norm = (0..b.nrows())
        .map(|i| b.row(i).1.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    Ok(ElasticSpectrum {
        max_re: right.spectral_abscissa + right.abscissa_bound,
        radius: norm,
    })
}

/// The eigenvalues [`sparse_elastic_spectrum`] asks of the shift-invert Arnoldi.
const CHECK_EIGENVALUES: usize = 6;
/// Their Ritz residual tolerance, relative to the largest Ritz value (far below the `1e-8`
/// of the radius that [`ElasticSpectrum::is_stable`] allows the abscissa).
const CHECK_TOL: f64 = 1e-9;

/// The elastic spectrum of `model` by the check that suits its size:
/// [`fast_elastic_spectrum`] up to [`DENSE_CHECK_PARTICLES`], [`sparse_elastic_spectrum`] above.
///
/// # Errors
/// As those.
pub fn elastic_spectrum_of(
    model: &crate::model::ShearBand,
) -> Result<ElasticSpectrum, ShearBandError> {
    if model.particles() <= DENSE_CHECK_PARTICLES {
        return fast_elastic_spectrum(model.operators(), model.material());
    }
    let cells = msph::cloud::volumes_1d(model.positions(), 0.0, 1.0)?;
    sparse_elastic_spectrum(
        model.operators(),
        model.material(),
        model.velocity_cells(),
        &cells,
    )
}

/// The largest support radius (in units of the slab half-height) [`support_check`] accepts:
/// a quarter of the slab, four times the widest support of the paper's runs (`h = 1.5 Delta`
/// on the coarse spacing 0.02 of the 198-particle layout: radius 0.06; 0.015 at 442).
pub const SUPPORT_LIMIT: f64 = 0.25;

/// The support check alone (no operators built): the widest support radius
/// `kernel.support() * h_i` against [`SUPPORT_LIMIT`], for an MSPH configuration, with the
/// smoothing length of the scheme's operators (`h_factor`, or the staggered scheme's own).
///
/// # Errors
/// An unknown kernel or a layout the smoothing lengths refuse.
pub fn support_check(config: &RunConfig) -> Result<Option<Warning>, ShearBandError> {
    let Method::Msph(d) = &config.method else {
        return Ok(None);
    };
    let kernel = kernel_by_name(&d.kernel).ok_or_else(|| ShearBandError::UnknownKernel {
        name: d.kernel.clone(),
    })?;
    let (option, h_factor) = match d.scheme {
        crate::model::Scheme::Staggered { h_factor, .. } => ("--staggered-h-factor", h_factor),
        _ => ("--h-factor", d.h_factor),
    };
    let h = smoothing_lengths_1d(&config.layout, h_factor)?;
    let (particle, h_max) =
        h.iter()
            .copied()
            .enumerate()
            .fold((0, 0.0), |a, (i, h)| if h > a.1 { (i, h) } else { a });
    let radius = kernel.support() * h_max;
    Ok(
        (radius > SUPPORT_LIMIT).then_some(Warning::SupportSpansSlab {
            option,
            h_factor,
            particle,
            radius,
        }),
    )
}

/// The checks before a run: [`support_check`], and with `audit` the elastic spectrum
/// ([`elastic_spectrum_of`]: dense up to [`DENSE_CHECK_PARTICLES`], sparse above; MSPH only:
/// the finite elements' pair is skew-adjoint by construction).
///
/// # Errors
/// A configuration whose operators cannot be built.
pub fn preflight(config: &RunConfig, audit: bool) -> Result<Vec<Warning>, ShearBandError> {
    let mut warnings: Vec<Warning> = support_check(config)?.into_iter().collect();
    if audit && matches!(config.method, Method::Msph(_)) && warnings.is_empty() {
        let model = config.model()?;
        let spectrum = elastic_spectrum_of(&model)?;
        if !spectrum.is_stable() {
            warnings.push(Warning::GrowingMode {
                spectrum,
                growth: spectrum.growth_over(config.scales.t_from_us(config.t_end_us)),
            });
        }
    }
    Ok(warnings)
}
