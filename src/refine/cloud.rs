//! Refinement of a cloud in any dimension by midpoint insertion (module docs of
//! [`super`]), and the grading of a request.

use crate::cloud::Cloud;
use crate::error::{MsphError, Result};
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Options of [`refine_cloud`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InsertOptions {
    /// A candidate is kept at a distance of at least this times half its particle's spacing
    /// from every particle and every candidate kept before it (default 0.9: on a lattice the
    /// edge midpoints, at half the spacing, and the cell centres are kept, the midpoints of
    /// the same link from its two ends merged).
    pub min_distance: f64,
    /// The most passes (default 4: spacings down to a sixteenth).
    pub max_passes: usize,
    /// The smallest spacing made: a particle whose spacing is below twice this is not refined
    /// (default 0).
    pub min_spacing: f64,
}

impl Default for InsertOptions {
    fn default() -> Self {
        Self {
            min_distance: 0.9,
            max_passes: 4,
            min_spacing: 0.0,
        }
    }
}

/// What [`refine_cloud`] made.
#[derive(Clone, Debug, PartialEq)]
pub struct Refined<const D: usize> {
    /// The new cloud: the old particles first, in their order, then the inserted ones.
    pub cloud: Cloud<D>,
    /// The particles added.
    pub added: usize,
    /// The passes that added particles.
    pub passes: usize,
}

/// The request `target` graded so that it grows by at most `slope` per unit distance:
/// `t'_i = min_j (t_j + slope |x_i - x_j|)` over the particles `j` whose request is finer than
/// `limit[j]` (their spacing; the others cannot lower anyone's). `O(n m)` for `m` such
/// particles.
pub fn grade_request<const D: usize>(
    positions: &[[f64; D]],
    target: &[f64],
    limit: &[f64],
    slope: f64,
) -> Vec<f64> {
    let asking: Vec<usize> = (0..positions.len())
        .filter(|&j| target[j] < limit[j])
        .collect();
    (0..positions.len())
        .map(|i| {
            asking.iter().fold(target[i], |t, &j| {
                t.min(target[j] + slope * distance(&positions[i], &positions[j]))
            })
        })
        .collect()
}

fn distance<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// `cloud` refined where the spacing `target[i]` asked for at particle `i` is finer than its
/// spacing (the distance to its nearest other particle), by passes of midpoint insertion
/// (module docs of [`super`]); the new particles' requests are their inserting particle's.
/// `rules` gives the new cloud's volumes and smoothing lengths from its positions (the
/// cloud's own rules, e.g. [`Cloud::from_positions`]).
///
/// # Errors
/// A `target` of another length or not positive; what `rules` returns.
pub fn refine_cloud<const D: usize>(
    cloud: &Cloud<D>,
    target: &[f64],
    opts: &InsertOptions,
    rules: &dyn Fn(Vec<[f64; D]>) -> Result<Cloud<D>>,
) -> Result<Refined<D>> {
    if target.len() != cloud.len() {
        return Err(MsphError::LengthMismatch {
            what: "refine_cloud: target spacings (one per particle)",
            expected: cloud.len(),
            found: target.len(),
        });
    }
    if let Some(&t) = target.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(MsphError::BadParameter {
            name: "refine_cloud: target spacing",
            value: t,
            why: "must be positive and finite (use a large value where nothing is asked)",
        });
    }
    let mut points = cloud.positions().to_vec();
    let mut want = target.to_vec();
    let mut passes = 0;
    for _ in 0..opts.max_passes {
        let added = insert_pass(&mut points, &mut want, opts);
        if added == 0 {
            break;
        }
        passes += 1;
    }
    let added = points.len() - cloud.len();
    Ok(Refined {
        cloud: rules(points)?,
        added,
        passes,
    })
}

/// One pass: the midpoints of the links of each particle that asks for less than its spacing
/// to its `3^D - 1` nearest neighbours, kept at [`InsertOptions::min_distance`] from the rest.
fn insert_pass<const D: usize>(
    points: &mut Vec<[f64; D]>,
    want: &mut Vec<f64>,
    opts: &InsertOptions,
) -> usize {
    let k = 3usize.pow(D as u32) - 1;
    if points.len() <= k {
        return 0;
    }
    let tree: ImmutableKdTree<f64, D> =
        ImmutableKdTree::new_from_slice(points).expect("fewer than u32::MAX points");
    let nearest = |t: &ImmutableKdTree<f64, D>, p: &[f64; D], k: usize| {
        t.query(p)
            .nearest_n::<SquaredEuclidean<f64>>(std::num::NonZero::new(k).expect("k > 0"))
            .execute()
    };
    // The candidates: (midpoint, its smallest distance to the rest, its request).
    let mut candidates: Vec<([f64; D], f64, f64)> = Vec::new();
    for i in 0..points.len() {
        let near: Vec<_> = nearest(&tree, &points[i], k + 1)
            .into_iter()
            .filter(|m| m.item as usize != i)
            .collect();
        let Some(first) = near.first() else { continue };
        let spacing = first.distance.sqrt();
        if want[i] >= spacing || spacing < 2.0 * opts.min_spacing {
            continue;
        }
        let min_d = opts.min_distance * 0.5 * spacing;
        for m in &near {
            let q = points[m.item as usize];
            let mid: [f64; D] = std::array::from_fn(|a| 0.5 * (points[i][a] + q[a]));
            let existing = nearest(&tree, &mid, 1)[0].distance.sqrt();
            if existing >= min_d {
                candidates.push((mid, min_d, want[i]));
            }
        }
    }
    if candidates.is_empty() {
        return 0;
    }
    // Among the candidates, in order: one is kept unless an earlier kept one lies within its
    // distance (the same midpoint reached from several particles: at most 2 (3^D - 1) near).
    let mids: Vec<[f64; D]> = candidates.iter().map(|c| c.0).collect();
    let ctree: ImmutableKdTree<f64, D> =
        ImmutableKdTree::new_from_slice(&mids).expect("fewer than u32::MAX points");
    let mut keep = vec![false; candidates.len()];
    let mut kept = Vec::new();
    for (c, &(mid, min_d, w)) in candidates.iter().enumerate() {
        let clash = nearest(&ctree, &mid, (2 * k).min(mids.len()))
            .iter()
            .any(|m| {
                let j = m.item as usize;
                j < c && keep[j] && m.distance.sqrt() < min_d
            });
        if !clash {
            keep[c] = true;
            kept.push(mid);
            want.push(w);
        }
    }
    points.extend(kept.iter().copied());
    kept.len()
}
