//! The stability pass of a build: the Gershgorin indicator of every Laplacian row, and the
//! positive refit ([`super::positive`]) of the rows whose disc reaches into the right
//! half-plane.
//!
//! The indicator. For a row `w_i` of the Laplacian (particles to particles) the right edge of
//! its Gershgorin disc over the magnitude of its centre,
//! `g_i = (w_ii + sum_{j != i} |w_ij|) / |w_ii|` ([`ParticleReport::gershgorin`]), is at most 0
//! exactly when no neighbour weight is negative (the row is then diagonally dominant, as a
//! consistent row must be to have its disc in the closed left half-plane), and equals twice the
//! negative neighbour weight over the diagonal otherwise; infinite if the diagonal is not
//! negative. A cloud all of whose interior rows have `g_i <= 0` has a Dirichlet Laplacian with
//! no growing mode; one row with `g_i > 0` may not.
//!
//! The refit. Under [`Stability::Positive`] (the 2D and 3D default) every row with `g_i > 0` is
//! replaced by the positive least-norm stencil on its support, which reproduces the quadratics
//! as the moment system does; where its support has none (the neighbours do not surround the
//! particle), the support is enlarged by the adaptive step's factors up to its largest growth,
//! and where none exists even then (a particle on a wall, whose neighbours all lie on one side)
//! the row keeps its moment-system weights and is counted in
//! [`BuildSummary::not_positive`](super::BuildSummary::not_positive): such rows are the
//! boundary rows a Dirichlet or Neumann condition replaces. A row on a face of the sources'
//! bounding box is such a row on any support (every source on one side of it) and gets no fit.

use super::assemble::OwnRow;
use super::builder::Rows;
use super::positive::{NoPositive, PositiveFit};
use super::{Derivative, ParticleReport};
use crate::error::{MsphError, Result};
use crate::kernel::Kernel;
use crate::neighbours::gather_row;
use rayon::prelude::*;

/// What a build does with Laplacian rows that have negative neighbour weights (rows whose
/// Gershgorin disc reaches into the right half-plane, [`ParticleReport::gershgorin`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Stability {
    /// Keep the moment system's weights and report the indicator per row and the count in
    /// [`super::BuildSummary::not_positive`] (the 1D default: the paper's scheme).
    Report,
    /// Replace each such row by the positive least-norm stencil that reproduces the quadratics
    /// (enlarging its support where needed, up to the adaptive step's largest growth); rows
    /// where none exists keep their weights and are counted (the 2D and 3D default; see the
    /// module [`crate::operators`] documentation and `docs/VALIDATION.md`).
    Positive,
    /// As [`Self::Positive`], and an error ([`MsphError::NotPositive`]) at the first row
    /// (lowest index) left with no positive stencil whose support is not one-sided
    /// ([`ParticleReport::one_sided`]: wall rows are kept and counted).
    Strict,
}

impl Stability {
    /// The default of a `dim`-dimensional build: [`Self::Report`] in 1D, [`Self::Positive`] in
    /// 2D and 3D.
    pub fn default_for(dim: usize) -> Self {
        if dim == 1 {
            Self::Report
        } else {
            Self::Positive
        }
    }
}

/// The Gershgorin indicator of a row: `(w_ii + sum_{j != i} |w_ij|) / |w_ii|`, infinite if
/// `w_ii >= 0` (no diagonal entry counts as 0).
pub(crate) fn gershgorin(i: usize, cols: &[usize], w: &[f64]) -> f64 {
    let mut diag = 0.0;
    let mut off = 0.0;
    for (&j, &v) in cols.iter().zip(w) {
        if j == i {
            diag += v;
        } else {
            off += v.abs();
        }
    }
    if diag < 0.0 {
        (diag + off) / -diag
    } else {
        f64::INFINITY
    }
}

/// The first moment above which a row whose support has no positive stencil is not enlarged
/// for one: a particle on a flat lattice wall has 0.54-0.56 (Gaussian), the interior of a
/// uniformly random cloud exceeds 0.45 at fewer than 5 stencils in 10^4.
const WALL_FIRST_MOMENT: f64 = 0.45;

/// A refitted row: index, columns if they changed, the Laplacian's weights on them.
type Refit = (usize, Option<Vec<usize>>, Vec<f64>);

/// The row's tolerance: a disc that reaches past 0 by less than this (relative) counts as in
/// the left half-plane (round-off of weights that are zero by symmetry on a lattice).
const ROUND_OFF: f64 = 1e-12;

impl<K: Kernel + ?Sized, const D: usize> Rows<'_, '_, K, D> {
    /// The stability pass over the built rows (see the module's documentation): the indicator
    /// of every Laplacian row in its report, and the refit under the policy.
    pub(super) fn stabilise(
        &self,
        policy: Stability,
        values: &mut [Vec<f64>],
        reports: &mut [ParticleReport],
        own_rows: &mut Vec<OwnRow>,
    ) -> Result<()> {
        let Some(kl) = self
            .ctx
            .requests
            .iter()
            .position(|d| *d == Derivative::Laplacian)
        else {
            return Ok(());
        };
        if !self.rows_are_particles {
            return Ok(());
        }
        let n = reports.len();
        let nout = values.len();
        // Row i's columns and Laplacian weights, wherever they are.
        let row_of = |i: usize| -> (&[usize], &[f64]) {
            match own_rows.binary_search_by_key(&i, |r| r.0) {
                Ok(k) => {
                    let (_, c, w) = &own_rows[k];
                    (c.as_slice(), &w[kl * c.len()..(kl + 1) * c.len()])
                }
                Err(_) => (self.pattern.row(i), &values[kl][self.pattern.row_range(i)]),
            }
        };
        let indicator: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let (c, w) = row_of(i);
                gershgorin(i, c, w)
            })
            .collect();
        for (r, &g) in reports.iter_mut().zip(&indicator) {
            r.gershgorin = g;
        }
        if policy == Stability::Report {
            return Ok(());
        }
        // A row on a face of the sources' bounding box has every source on one side of it, on
        // any support: no positive stencil (a Farkas certificate), no fit tried.
        let (mut lo, mut hi) = ([f64::INFINITY; D], [f64::NEG_INFINITY; D]);
        for p in self.ctx.packed {
            for a in 0..D {
                lo[a] = lo[a].min(p.x[a]);
                hi[a] = hi[a].max(p.x[a]);
            }
        }
        let on_face = |x: &[f64; D]| (0..D).any(|a| x[a] <= lo[a] || x[a] >= hi[a]);
        let refits: Vec<(usize, std::result::Result<Refit, NoPositive>)> = (0..n)
            .into_par_iter()
            .filter(|&i| indicator[i] > ROUND_OFF)
            .map_init(PositiveFit::default, |pf, i| {
                if on_face(&self.centres[i]) {
                    return (i, Err(NoPositive::OneSided));
                }
                let r = &reports[i];
                let wall = r.first_moment > WALL_FIRST_MOMENT;
                (i, self.positive_row(i, row_of(i).0, r.growth, wall, pf))
            })
            .collect();
        if policy == Stability::Strict
            && let Some(&(i, _)) = refits
                .iter()
                .find(|(_, r)| matches!(r, Err(NoPositive::NotFound)))
        {
            return Err(MsphError::NotPositive {
                particle: i,
                gershgorin: indicator[i],
                neighbours: row_of(i).0.len(),
            });
        }
        let mut spliced: Vec<OwnRow> = Vec::new();
        for (i, refit) in refits {
            let (_, cols, wl) = match refit {
                Ok(r) => r,
                Err(e) => {
                    reports[i].one_sided = e == NoPositive::OneSided;
                    continue;
                }
            };
            reports[i].positive = true;
            let at = own_rows.binary_search_by_key(&i, |r| r.0);
            match (cols, at) {
                (None, Ok(k)) => {
                    let (_, c, w) = &mut own_rows[k];
                    reports[i].gershgorin = gershgorin(i, c, &wl);
                    let l = c.len();
                    w[kl * l..(kl + 1) * l].copy_from_slice(&wl);
                }
                (None, Err(_)) => {
                    reports[i].gershgorin = gershgorin(i, self.pattern.row(i), &wl);
                    values[kl][self.pattern.row_range(i)].copy_from_slice(&wl);
                }
                (Some(c), at) => {
                    // New, larger columns: every other output keeps its weights on the old
                    // columns (zero at the new ones).
                    reports[i].gershgorin = gershgorin(i, &c, &wl);
                    let l = c.len();
                    let mut w = vec![0.0; nout * l];
                    for k in 0..nout {
                        let dst = &mut w[k * l..(k + 1) * l];
                        if k == kl {
                            dst.copy_from_slice(&wl);
                            continue;
                        }
                        match at {
                            Ok(o) => {
                                let (_, src, old) = &own_rows[o];
                                let ls = src.len();
                                scatter(src, &old[k * ls..(k + 1) * ls], &c, dst);
                            }
                            Err(_) => scatter(
                                self.pattern.row(i),
                                &values[k][self.pattern.row_range(i)],
                                &c,
                                dst,
                            ),
                        }
                    }
                    if let Ok(o) = at {
                        own_rows.remove(o);
                    }
                    reports[i].neighbours = l;
                    spliced.push((i, c, w));
                }
            }
        }
        if !spliced.is_empty() {
            own_rows.extend(spliced);
            own_rows.sort_unstable_by_key(|r| r.0);
        }
        Ok(())
    }

    /// The positive stencil of row `i` (its columns `cols0`, its support grown `g` times so far):
    /// on its columns, else on supports enlarged by the adaptive step's factors unless it is a
    /// `wall` row (first moment above [`WALL_FIRST_MOMENT`]); why not where none exists within
    /// the largest growth (on the last support tried).
    fn positive_row(
        &self,
        i: usize,
        cols0: &[usize],
        g: f64,
        wall: bool,
        pf: &mut PositiveFit,
    ) -> std::result::Result<Refit, NoPositive> {
        let x = &self.centres[i];
        let h0 = self.centre_h[i];
        let mut xi = Vec::new();
        let mut omega = Vec::new();
        // The cubics reproduced too where a positive stencil does (second order on a scattered
        // support), else the quadratics, on the same loaded support.
        let mut fit = |cols: &[usize], h: f64| -> std::result::Result<Vec<f64>, NoPositive> {
            xi.clear();
            omega.clear();
            let inv_h = 1.0 / h;
            for &j in cols {
                let (o, lambda) = self.ctx.scaled_offset(j, x, h, inv_h);
                let q = lambda * o.iter().map(|v| v * v).sum::<f64>().sqrt();
                let wk = self.ctx.kernel.w(q);
                xi.push(o);
                // The centre (and any point at its position) carries no constraint.
                omega.push(if j == i || wk.is_nan() || wk <= 0.0 {
                    0.0
                } else {
                    wk * self.ctx.packed[j].v
                });
            }
            let vmax = omega.iter().copied().fold(0.0, f64::max);
            if vmax.is_nan() || vmax <= 0.0 {
                return Err(NoPositive::NotFound);
            }
            for o in omega.iter_mut() {
                *o /= vmax;
            }
            pf.load(&xi, &omega);
            pf.solve(&xi, 3).or_else(|_| pf.solve(&xi, 2))?;
            let inv_h2 = inv_h * inv_h;
            let mut w: Vec<f64> = cols
                .iter()
                .zip(&pf.u)
                .map(|(&j, &uj)| if j == i { 0.0 } else { uj * inv_h2 })
                .collect();
            let sum: f64 = w.iter().sum();
            let c = cols
                .iter()
                .position(|&j| j == i)
                .ok_or(NoPositive::NotFound)?;
            w[c] = -sum;
            Ok(w)
        };
        let mut last = match fit(cols0, h0 * g) {
            Ok(w) => return Ok((i, None, w)),
            // A wall row's support stays one-sided however large: no enlargement there (an
            // interior row whose support is lopsided gets it).
            Err(e) if wall => return Err(e),
            Err(e) => e,
        };
        let (step, max) = self
            .adaptive
            .map_or((1.25, 1.0), |a| (a.growth, a.max_growth));
        let mut gf = g;
        let mut cols = Vec::new();
        while gf * step <= max * (1.0 + 1e-12) {
            gf *= step;
            cols.clear();
            gather_row(
                self.tree,
                self.ctx.h,
                self.h_max,
                x,
                h0 * gf,
                self.support,
                self.ctx.pair,
                None,
                &mut cols,
            );
            // The row's own columns stay in (the other outputs keep their weights on them).
            cols.extend_from_slice(cols0);
            cols.sort_unstable();
            cols.dedup();
            match fit(&cols, h0 * gf) {
                Ok(w) => return Ok((i, Some(cols), w)),
                Err(e) => last = e,
            }
        }
        Err(last)
    }
}

/// Copies the weights `w` on the sorted columns `src` to their places in the sorted superset
/// `dst`, zero elsewhere (`out` has `dst`'s length and is zero on entry).
fn scatter(src: &[usize], w: &[f64], dst: &[usize], out: &mut [f64]) {
    let mut k = 0;
    for (&j, &v) in src.iter().zip(w) {
        while k < dst.len() && dst[k] < j {
            k += 1;
        }
        if k < dst.len() && dst[k] == j {
            out[k] = v;
        }
    }
}
