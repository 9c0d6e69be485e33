//! The boundary layer of [`MomentSystem::TruncationFit`]: after every stencil is solved, the
//! fit also at the stencils whose support holds a particle of a wall.
//!
//! Why a second pass. One row in from a lattice wall the support is truncated only mildly
//! (first moment about 0.1, third moment about 0.9, values that the interior of a random cloud
//! reaches everywhere), so no threshold on the row's own moments tells it apart; but its
//! interior neighbours are `O(h^2)` by symmetry while its Eq. 2.5 Laplacian is `O(h)`, and as
//! the cloud is refined its error grows without bound against the RMS. What tells it apart is
//! topological: its support holds a wall particle, known by its own large first moment (0.54
//! on a lattice wall, above 0.45 in fewer than 5 in 10^4 interior stencils of a random cloud,
//! whose neighbours the layer then also fits, at a bounded cost). The first moments of all
//! rows are known only after the main loop, hence the second pass.

use super::assemble::OwnRow;
use super::builder::Rows;
#[cfg(doc)]
use super::MomentSystem;
use super::ParticleReport;
use crate::kernel::Kernel;
use rayon::prelude::*;

/// A layer row fitted: its index, report, own columns (if enlarged) and weights.
type Fitted = (usize, ParticleReport, Option<Vec<usize>>, Vec<f64>);

/// The least third moment of a layer stencil fitted: below it the truncation is too mild to
/// matter (two rows in from a lattice wall, 0.2-0.3; one row in, 0.75-1).
const LAYER_THIRD_MOMENT: f64 = 0.5;

impl<K: Kernel + ?Sized, const D: usize> Rows<'_, '_, K, D> {
    /// The layer pass over the built rows: the values on the given pattern, the reports and the
    /// enlarged rows (by increasing row) are updated where the fit replaces Eq. 2.5.
    pub(super) fn layer(
        &self,
        values: &mut [Vec<f64>],
        reports: &mut [ParticleReport],
        own_rows: &mut Vec<OwnRow>,
    ) {
        let Some(seed) = self.ctx.system.layer_threshold() else {
            return;
        };
        if !self.rows_are_particles {
            return;
        }
        let n = reports.len();
        let t3 = self
            .ctx
            .system
            .fit_thresholds()
            .map_or(f64::INFINITY, |t| t.1);
        let is_seed: Vec<bool> = reports
            .iter()
            .map(|r| r.first_moment > seed && r.third_moment > t3)
            .collect();
        let p = self.order;
        let candidates: Vec<usize> = (0..n)
            .into_par_iter()
            .filter(|&i| {
                let r = &reports[i];
                !r.least_squares
                    && r.third_moment > LAYER_THIRD_MOMENT
                    && !r.poor
                    && r.order == p
                    && self
                        .pattern
                        .row(i)
                        .iter()
                        .any(|&j| j < n && j != i && is_seed[j])
            })
            .collect();
        if candidates.is_empty() {
            return;
        }
        let fitted: Vec<Fitted> = candidates
            .par_iter()
            .filter_map(|&i| {
                let r = &reports[i];
                let mut w = Vec::new();
                self.fit_row(i, r.growth, (r.first_moment, r.third_moment), &mut w)
                    .map(|(report, own)| (i, report, own, w))
            })
            .collect();
        let nout = values.len();
        let mut replaced: Vec<OwnRow> = Vec::new();
        for (i, report, own, w) in fitted {
            reports[i] = report;
            match own {
                None => {
                    let r = self.pattern.row_range(i);
                    for (k, v) in values.iter_mut().enumerate().take(nout) {
                        v[r.clone()].copy_from_slice(&w[k * r.len()..(k + 1) * r.len()]);
                    }
                }
                Some(cols) => replaced.push((i, cols, w)),
            }
        }
        if !replaced.is_empty() {
            // A row enlarged in the main loop and fitted here keeps the fit's columns.
            own_rows.retain(|o| replaced.binary_search_by_key(&o.0, |r| r.0).is_err());
            own_rows.extend(replaced);
            own_rows.sort_unstable_by_key(|r| r.0);
        }
    }
}
