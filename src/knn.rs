//! The distance from each particle to its `k`-th nearest other particle, by a k-d tree
//! (`kiddo`): the spacing behind the k-nearest smoothing lengths and volumes of [`crate::cloud`]
//! and the `k`-th-neighbour support rules of [`crate::support`]. Below both, so that the cloud
//! needs neither the neighbour search nor the support stage.

use crate::error::{MsphError, Result};
use crate::monomorphic::cast_points;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// The distance from each particle to its `k`-th nearest other particle, with the typed errors
/// of a cloud that cannot give `k` neighbours.
pub(crate) fn knn_distances<const D: usize>(positions: &[[f64; D]], k: usize) -> Result<Vec<f64>> {
    let n = positions.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    if n <= k {
        return Err(MsphError::Unservable {
            particle: n - 1,
            why: format!(
                "{n} particles in all, a support needs {} (k = {k} neighbours and the particle)",
                k + 1
            ),
            fix: "add particles, lower the Taylor order, or use a rule with a smaller k",
        });
    }
    let d = kth_nearest_distance(positions, k.max(1));
    if let Some(i) = d.iter().position(|&x| x.is_nan() || x <= 0.0) {
        return Err(MsphError::Unservable {
            particle: i,
            why: format!("its {k} nearest neighbours all coincide with it"),
            fix: "remove coincident particles or merge their volumes",
        });
    }
    Ok(d)
}

/// The distance from each point to its `k`-th nearest *other* point, compiled once per
/// dimension (`crate::monomorphic`; the callers have checked that `D` is 1, 2 or 3).
pub(crate) fn kth_nearest_distance<const D: usize>(positions: &[[f64; D]], k: usize) -> Vec<f64> {
    match D {
        1 => kth_nearest_1d(cast_points(positions), k),
        2 => kth_nearest_2d(cast_points(positions), k),
        3 => kth_nearest_3d(cast_points(positions), k),
        d => unreachable!("kth_nearest_distance in {d} dimensions"),
    }
}

fn kth_nearest_1d(x: &[[f64; 1]], k: usize) -> Vec<f64> {
    kth_nearest_concrete(x, k)
}

fn kth_nearest_2d(x: &[[f64; 2]], k: usize) -> Vec<f64> {
    kth_nearest_concrete(x, k)
}

fn kth_nearest_3d(x: &[[f64; 3]], k: usize) -> Vec<f64> {
    kth_nearest_concrete(x, k)
}

fn kth_nearest_concrete<const D: usize>(positions: &[[f64; D]], k: usize) -> Vec<f64> {
    // The particle itself is its own nearest source: the k-th other is the (k + 1)-th.
    kth_nearest_source(positions, positions, k + 1)
}

/// The distance from each query point to its `k`-th nearest source point (`k >= 1`; a source at
/// the query point counts).
pub(crate) fn kth_nearest_source<const D: usize>(
    sources: &[[f64; D]],
    queries: &[[f64; D]],
    k: usize,
) -> Vec<f64> {
    let tree: ImmutableKdTree<f64, D> =
        ImmutableKdTree::new_from_slice(sources).expect("fewer than u32::MAX points");
    let kk = std::num::NonZero::new(k.max(1)).expect("k > 0");
    queries
        .par_iter()
        .map(|p| {
            let found = tree
                .query(p)
                .nearest_n::<SquaredEuclidean<f64>>(kk)
                .execute();
            found.last().map_or(0.0, |r| r.distance.sqrt())
        })
        .collect()
}
