//! Distributed operators: each rank builds the rows of its owned particles.
//!
//! The local build is the single-process [`OperatorBuilder`] on the rank's owned and halo
//! particles ([`DistributedCloud::local`]). The rows of the owned particles are bit for bit
//! those of the single-process build on the whole cloud, because
//! - a row's neighbours are all in the local cloud (the halo holds every particle within any
//!   owned particle's support, and the source of every ghost in it);
//! - the builder sums the moment matrix over a row's neighbours in increasing column index, and
//!   the local numbering keeps the global order: real particles in increasing global index,
//!   then ghosts by plane and source, as the single-process extended cloud numbers them;
//! - each row's arithmetic uses only the positions, volumes and smoothing lengths of the row's
//!   particle and its neighbours, copied exactly.
//!
//! The halo particles' own rows are built too (their supports are truncated at the halo's
//! edge), under [`IllConditioned::FallBack`] so that their truncation cannot fail the build;
//! they are never exported, and the user's policy is applied to the owned rows afterwards.

use super::matrix::GlobalRows;
use super::{agree, DistMatrix, DistributedCloud, Result};
use crate::error::MsphError;
use crate::kernel::{AsDynKernel, Kernel};
use crate::moments::system_size;
use crate::neighbours::Parity;
use crate::operators::{
    BuildSettings, Builder, Derivative, IllConditioned, OperatorBuilder, Operators, ParticleReport,
    PoorQuality, Stage,
};
use crate::support::SupportRule;
use mpi::traits::*;

/// A column of an owned row before ghosts are folded: a particle, or the mirror image of one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GlobalColumn {
    /// The particle of this global index.
    Particle(usize),
    /// The ghost of particle `source` (global index) across mirror plane `plane`.
    Ghost {
        /// The index of the plane in the builder's list.
        plane: usize,
        /// The global index of the mirrored particle.
        source: usize,
    },
}

/// The inputs of a distributed build beside the shared [`BuildSettings`]: the partitioned
/// cloud and the kernel (the pair smoothing is the cloud's [`super::Halo`]'s).
pub struct Distributed<'a, K: Kernel + ?Sized, const D: usize> {
    cloud: &'a DistributedCloud<D>,
    kernel: &'a K,
}

impl<K: Kernel + ?Sized, const D: usize> Stage for Distributed<'_, K, D> {
    const DIM: usize = D;
}

/// Configures and builds [`DistributedOperators`]: the shared options of [`Builder`] (those of
/// [`OperatorBuilder`] that do not depend on a rank's neighbours: order, outputs, mirror
/// planes, moment system, stability, policies).
pub type DistributedOperatorBuilder<'a, K, const D: usize> = Builder<Distributed<'a, K, D>>;

impl<'a, K: Kernel + ?Sized, const D: usize> DistributedOperatorBuilder<'a, K, D> {
    /// The defaults of [`OperatorBuilder::new`] ([`BuildSettings::new`]).
    pub fn new(cloud: &'a DistributedCloud<D>, kernel: &'a K) -> Self {
        Builder::with_stage(Distributed { cloud, kernel })
    }

    /// Builds the owned rows on every rank. Collective.
    ///
    /// # Errors
    /// The errors of [`OperatorBuilder::build`], particles named by global index (under
    /// [`IllConditioned::Error`], an owned particle whose moment system fails is reported as
    /// [`MsphError::TooFewNeighbours`], or [`MsphError::IllConditioned`] with the condition
    /// estimate `NaN`: the local build continued at a lower order and the failing estimate is
    /// not kept); [`MsphError::BadParameter`] if the kernel's support exceeds the halo's.
    pub fn build<C: Communicator>(self, comm: &C) -> Result<DistributedOperators<D>>
    where
        K: AsDynKernel,
    {
        let Distributed { cloud, kernel } = self.stage;
        let settings = self.settings;
        let halo = cloud.halo();
        let ids = cloud.global_ids();
        let built = if kernel.support() > halo.support {
            Err(MsphError::BadParameter {
                name: "kernel support (in units of h)",
                value: kernel.support(),
                why: "exceeds the halo's support; partition the cloud with Halo::for_kernel",
            })
        } else {
            let mut b = OperatorBuilder::new(cloud.local(), kernel);
            // The halo particles' rows under the fallback policy (the user's applies to the
            // owned rows below); no boundary layer of the fit, no adaptive enlargement and the
            // smoothing lengths as given: a halo particle's first moment and enlargement would
            // depend on particles beyond the halo.
            b.settings = BuildSettings {
                policy: IllConditioned::FallBack,
                system: settings.system.without_layer(),
                ..settings.clone()
            };
            let b = b
                .pair_smoothing(halo.pair)
                .support_rule(SupportRule::Given)
                .adaptive(None)
                .on_poor_quality(PoorQuality::Report);
            b.build().map_err(|e| to_global(e, ids))
        };
        let ops = agree(comm, "the local operator build", built)?;
        let failed = (settings.policy == IllConditioned::Error)
            .then(|| {
                cloud.owned().iter().find_map(|&k| {
                    let r = ops.reports()[k];
                    (r.order < settings.order).then(|| failure::<D>(&settings, ids[k], r))
                })
            })
            .flatten();
        agree(
            comm,
            "the owned rows' moment systems",
            failed.map_or(Ok(()), Err),
        )?;
        Ok(DistributedOperators {
            ops,
            global: ids.to_vec(),
            owner: cloud.owners().to_vec(),
            owned: cloud.owned().to_vec(),
            n_planes: settings.planes.len(),
        })
    }
}

/// The error the single-process build gives for particle `id` that fell back.
fn failure<const D: usize>(s: &BuildSettings, id: usize, r: ParticleReport) -> MsphError {
    let needed = system_size(D, s.order);
    if r.neighbours < needed {
        MsphError::TooFewNeighbours {
            particle: id,
            neighbours: r.neighbours,
            needed,
            order: s.order,
        }
    } else {
        MsphError::IllConditioned {
            particle: id,
            order: s.order,
            neighbours: r.neighbours,
            condition: f64::NAN,
            limit: s.condition_limit,
        }
    }
}

/// An error of the local build with its particles named by global index.
fn to_global(e: MsphError, ids: &[usize]) -> MsphError {
    let g = |i: usize| ids.get(i).copied().unwrap_or(i);
    match e {
        MsphError::CoincidentParticles {
            particle,
            other,
            distance,
            h,
        } => MsphError::CoincidentParticles {
            particle: g(particle),
            other: g(other),
            distance,
            h,
        },
        MsphError::TooFewNeighbours {
            particle,
            neighbours,
            needed,
            order,
        } => MsphError::TooFewNeighbours {
            particle: g(particle),
            neighbours,
            needed,
            order,
        },
        MsphError::IllConditioned {
            particle,
            order,
            neighbours,
            condition,
            limit,
        } => MsphError::IllConditioned {
            particle: g(particle),
            order,
            neighbours,
            condition,
            limit,
        },
        MsphError::PoorStencil {
            particle,
            output,
            quality,
            limit,
            growth,
        } => MsphError::PoorStencil {
            particle: g(particle),
            output,
            quality,
            limit,
            growth,
        },
        MsphError::FallBackImpossible {
            particle,
            output,
            needed,
            reason,
        } => MsphError::FallBackImpossible {
            particle: g(particle),
            output,
            needed,
            reason: Box::new(to_global(*reason, ids)),
        },
        MsphError::Unservable { particle, why, fix } => MsphError::Unservable {
            particle: g(particle),
            why,
            fix,
        },
        e => e,
    }
}

/// The owned rows of the operators on one rank.
#[derive(Clone, Debug)]
pub struct DistributedOperators<const D: usize> {
    ops: Operators<D>,
    global: Vec<usize>,
    owner: Vec<usize>,
    owned: Vec<usize>,
    n_planes: usize,
}

impl<const D: usize> DistributedOperators<D> {
    /// The local build over owned and halo particles (local numbering; the rows of halo
    /// particles are truncated and not part of the distributed operator).
    pub fn local(&self) -> &Operators<D> {
        &self.ops
    }
    /// The local indices of the owned particles.
    pub fn owned(&self) -> &[usize] {
        &self.owned
    }
    /// What the build found at the `k`-th owned particle.
    pub fn report(&self, k: usize) -> ParticleReport {
        self.ops.reports()[self.owned[k]]
    }

    fn column(&self, c: usize) -> GlobalColumn {
        let n = self.ops.len();
        if c < n {
            GlobalColumn::Particle(self.global[c])
        } else {
            let g = self.ops.ghosts()[c - n];
            GlobalColumn::Ghost {
                plane: g.plane,
                source: self.global[g.source],
            }
        }
    }

    /// The raw weights of `d` in the row of the `k`-th owned particle, ghosts not folded, in
    /// the order of the single-process row.
    ///
    /// # Errors
    /// `d` not requested.
    pub fn raw_row(&self, d: Derivative, k: usize) -> Result<Vec<(GlobalColumn, f64)>> {
        let w = self.ops.weights(d)?;
        let p = self.ops.pattern();
        let i = self.owned[k];
        Ok(p.row_range(i)
            .map(|q| (self.column(p.col_idx()[q]), w[q]))
            .collect())
    }

    /// The owned rows of the operator for a field of the given parities (ghosts folded onto
    /// their sources, as [`Operators::operator`]), with global indices, and the affine offset of
    /// each owned row.
    ///
    /// # Errors
    /// `d` not requested, or not one parity per mirror plane.
    pub fn rows(&self, d: Derivative, parity: &[Parity]) -> Result<(GlobalRows, Vec<f64>)> {
        let op = self.ops.operator(d, parity)?;
        let mut row_ptr = vec![0];
        let (mut cols, mut vals) = (Vec::new(), Vec::new());
        for &i in &self.owned {
            let (c, v) = op.matrix.row(i);
            cols.extend(c.iter().map(|&j| self.global[j]));
            vals.extend_from_slice(v);
            row_ptr.push(cols.len());
        }
        let rows = self.owned.iter().map(|&i| self.global[i]).collect();
        let offset = self.owned.iter().map(|&i| op.offset[i]).collect();
        Ok((GlobalRows::new(rows, row_ptr, cols, vals)?, offset))
    }

    /// The operator as a distributed matrix over the particles, and the offset of each owned
    /// row. Collective.
    ///
    /// # Errors
    /// As [`Self::rows`], on any rank.
    pub fn matrix<C: Communicator>(
        &self,
        comm: &C,
        d: Derivative,
        parity: &[Parity],
    ) -> Result<(DistMatrix, Vec<f64>)> {
        let (rows, offset) = agree(comm, "the operator's rows", self.rows(d, parity))?;
        let m = DistMatrix::new(comm, rows, |j| self.owner_of(j))?;
        Ok((m, offset))
    }

    /// The rank owning the local particle of global index `j`, if it is local.
    pub fn owner_of(&self, j: usize) -> Option<usize> {
        self.global.binary_search(&j).ok().map(|k| self.owner[k])
    }

    /// Number of mirror planes.
    pub fn planes(&self) -> usize {
        self.n_planes
    }
}
