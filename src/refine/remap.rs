//! The remap operator from an old cloud to a new one: the MSPH value estimate at the new
//! particles (targets) from the old ones (sources), with identity rows where a new particle
//! is an old one.

use crate::cloud::Cloud;
use crate::error::Result;
use crate::kernel::{AsDynKernel, Kernel};
use crate::neighbours::{MirrorPlane, PairSmoothing, Parity};
use crate::operators::{Derivative, Operator, OperatorBuilder};
use crate::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// Options of [`remap_operator`].
#[derive(Clone, Debug, PartialEq)]
pub struct RemapOptions {
    /// The Taylor order of the value estimate (default 2, MSPH): polynomials of this degree
    /// are remapped exactly.
    pub order: usize,
    /// The mirror planes bounding the cloud (default none).
    pub planes: Vec<MirrorPlane>,
    /// The pair smoothing rule (default [`PairSmoothing::Gather`]).
    pub pair: PairSmoothing,
    /// A new particle within this distance, relative to its smoothing length, of an old one
    /// takes the old value exactly (default `1e-12`: the same point up to round-off).
    pub coincident: f64,
}

impl Default for RemapOptions {
    fn default() -> Self {
        Self {
            order: 2,
            planes: Vec::new(),
            pair: PairSmoothing::Gather,
            coincident: 1e-12,
        }
    }
}

/// The remap `f_new = R f_old + offset` from the particles of `old` to those of `new` for a
/// field with the `parity` at each of [`RemapOptions::planes`] (an affine offset for
/// [`Parity::OddAbout`]): the row of a new particle is the MSPH value estimate at it
/// (Eq. 2.9's `F_1` at Taylor order [`RemapOptions::order`], [`OperatorBuilder::targets`];
/// smoothing length the larger of the new particle's and its nearest old particle's, so that
/// the stencil reaches enough old particles where the new cloud is finer), which reproduces every polynomial of degree up to the order
/// that has the parities; the row of a new particle that coincides with an old one (within
/// [`RemapOptions::coincident`] of its smoothing length) is that old particle's identity row.
///
/// # Errors
/// As [`OperatorBuilder::build`] at the targets (a new particle too far from the old ones for
/// a stencil is named by [`crate::error::MsphError::AtTarget`]).
pub fn remap_operator<K: Kernel + AsDynKernel + ?Sized, const D: usize>(
    old: &Cloud<D>,
    new: &Cloud<D>,
    kernel: &K,
    parity: &[Parity],
    opts: &RemapOptions,
) -> Result<Operator> {
    let (same, nearest_h) = nearest_old(old, new, opts.coincident);
    let h: Vec<f64> = new
        .smoothing_lengths()
        .iter()
        .zip(&nearest_h)
        .map(|(&a, &b)| a.max(b))
        .collect();
    let mut builder = OperatorBuilder::new(old, kernel)
        .order(opts.order)
        .pair_smoothing(opts.pair)
        .targets(new.positions(), &h)
        .request(Derivative::Value);
    for p in &opts.planes {
        builder = builder.mirror(*p);
    }
    let est = builder.build()?.operator(Derivative::Value, parity)?;
    let n = new.len();
    let mut rows = Vec::with_capacity(n);
    let mut values = Vec::new();
    let mut offset = est.offset.clone();
    for (t, s) in same.iter().enumerate() {
        match *s {
            Some(j) => {
                rows.push(vec![j]);
                values.push(1.0);
                offset[t] = 0.0;
            }
            None => {
                let (c, w) = est.matrix.row(t);
                rows.push(c.to_vec());
                values.extend_from_slice(w);
            }
        }
    }
    let pattern =
        SparsityPattern::from_rows(old.len(), rows).expect("sorted columns within the sources");
    Ok(Operator {
        matrix: CsrMatrix::new(Arc::new(pattern), values),
        offset,
    })
}

/// For each new particle, the old particle at its place (within `rel` of its smoothing
/// length), and the smoothing length of its nearest old particle.
fn nearest_old<const D: usize>(
    old: &Cloud<D>,
    new: &Cloud<D>,
    rel: f64,
) -> (Vec<Option<usize>>, Vec<f64>) {
    let tree: kiddo::ImmutableKdTree<f64, D> =
        kiddo::ImmutableKdTree::new_from_slice(old.positions())
            .expect("fewer than u32::MAX points");
    new.positions()
        .iter()
        .zip(new.smoothing_lengths())
        .map(|(p, &h)| {
            let nn = tree
                .query(p)
                .nearest_n::<kiddo::SquaredEuclidean<f64>>(
                    std::num::NonZero::new(1).expect("1 > 0"),
                )
                .execute();
            let m = nn.first().expect("the old cloud has particles");
            let j = m.item as usize;
            (
                (m.distance.sqrt() <= rel * h).then_some(j),
                old.smoothing_lengths()[j],
            )
        })
        .unzip()
}
