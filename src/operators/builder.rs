//! [`OperatorBuilder`]: the single-process build's options and the parallel loop over stencils.

use super::assemble::{merge, Disjoint, OwnRow};
use super::dispatch::{build_1d, build_2d, build_3d};
use super::settings::{Builder, Stage};
use super::stencil::{capacity, lattice_reference, solve, Ctx, Failure, Packed, Scratch};
use super::{
    Adaptive, BuildSummary, IllConditioned, MomentSystem, Operators, ParticleReport, PoorQuality,
    Stability,
};
use crate::cloud::Cloud;
use crate::error::{MsphError, Result};
use crate::kernel::{AsDynKernel, Kernel};
use crate::moments::system_size;
use crate::monomorphic::dispatch;
use crate::neighbours::{gather_row, search_rows, spatial_order, PairSmoothing};
use crate::sparse::SparsityPattern;
use crate::support::{Support, SupportOptions, SupportRule};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The inputs of a single-process build beside the shared [`BuildSettings`]: the cloud, the
/// kernel, and the options of the support stage, the adaptive step, the targets and the pool.
pub struct Serial<'a, K: Kernel + ?Sized, const D: usize> {
    pub(super) cloud: &'a Cloud<D>,
    pub(super) kernel: &'a K,
    pub(super) pair: PairSmoothing,
    pub(super) rule: Option<SupportRule>,
    pub(super) support: Option<&'a Support<D>>,
    pub(super) adaptive: Option<Adaptive>,
    pub(super) poor: PoorQuality,
    /// Whether [`Self::on_poor_quality`] was called (else a build at targets reports).
    pub(super) poor_set: bool,
    pub(super) targets: Option<(&'a [[f64; D]], &'a [f64])>,
    pub(super) threads: Option<usize>,
}

impl<K: Kernel + ?Sized, const D: usize> Stage for Serial<'_, K, D> {
    const DIM: usize = D;
}

/// Configures and builds [`Operators`]: the shared options of [`Builder`] (order, outputs,
/// mirror planes, moment system, stability, policies) and those of a single-process build.
pub type OperatorBuilder<'a, K, const D: usize> = Builder<Serial<'a, K, D>>;

impl<'a, K: Kernel + ?Sized, const D: usize> OperatorBuilder<'a, K, D> {
    /// A builder at order 2 (MSPH), gather smoothing lengths, no mirror planes, no outputs yet,
    /// the default support rule ([`SupportRule::default_for`]: the given h in 1D, at least 9
    /// (2D) or 15 (3D) neighbours), the default adaptive enlargement ([`Adaptive::default_for`]:
    /// off in 1D, `h_i` grown by 1.25 up to 2 times where a stencil fails in 2D and 3D), a
    /// condition limit of `1e10`, a quality limit of 10 at orders 0-2 ([`Builder::quality_limit`]), erroring
    /// on stencils that are still singular, ill-conditioned or short of neighbours, and on those
    /// whose quality still exceeds the limit in 2D and 3D ([`PoorQuality::default_for`]; in 1D
    /// they are reported), and the default moment system ([`MomentSystem::default_for`]: the
    /// paper's Eq. 2.5 in 1D; in 2D and 3D Eq. 2.5 with a least-squares fit one order higher
    /// where a boundary truncates the support or the Laplacian's leading truncation term is
    /// large, [`MomentSystem::TruncationFit`]).
    pub fn new(cloud: &'a Cloud<D>, kernel: &'a K) -> Self {
        Builder::with_stage(Serial {
            cloud,
            kernel,
            pair: PairSmoothing::Gather,
            rule: None,
            support: None,
            adaptive: Adaptive::default_for(D),
            poor: PoorQuality::default_for(D),
            poor_set: false,
            targets: None,
            threads: None,
        })
    }
    /// How a pair's smoothing length is taken (default [`PairSmoothing::Gather`]).
    pub fn pair_smoothing(mut self, pair: PairSmoothing) -> Self {
        self.stage.pair = pair;
        self
    }
    /// The support rule (default [`SupportRule::default_for`] the dimension and order).
    pub fn support_rule(mut self, rule: SupportRule) -> Self {
        self.stage.rule = Some(rule);
        self
    }
    /// Reuses a support stage built once ([`Support::new`]): its smoothing lengths, mirror
    /// planes, pair rule and neighbour lists replace the builder's (the planes and pair rule
    /// given to the builder are ignored).
    pub fn support(mut self, support: &'a Support<D>) -> Self {
        self.stage.support = Some(support);
        self
    }
    /// The adaptive enlargement of failing stencils (`None`: off).
    pub fn adaptive(mut self, adaptive: Option<Adaptive>) -> Self {
        self.stage.adaptive = adaptive;
        self
    }
    /// What to do with a stencil whose quality still exceeds the limit after enlargement
    /// (default [`PoorQuality::default_for`] the dimension; at target points
    /// ([`Self::targets`]) [`PoorQuality::Report`]: a target outside the sources' convex hull
    /// extrapolates, its stencil's quality above the limit on any support, and is marked
    /// [`ParticleReport::poor`] and counted in [`Operators::summary`]).
    pub fn on_poor_quality(mut self, p: PoorQuality) -> Self {
        self.stage.poor = p;
        self.stage.poor_set = true;
        self
    }
    /// Builds the operators at the given target points (smoothing length `h[t]` at target `t`)
    /// from the cloud's particles, the sources: `n_targets x n_sources` matrices. The support
    /// rule applies to the targets too (with [`SupportRule::AtLeast`] a target's h is raised to
    /// reach its `k` nearest sources).
    pub fn targets(mut self, positions: &'a [[f64; D]], h: &'a [f64]) -> Self {
        self.stage.targets = Some((positions, h));
        self
    }
    /// Runs the build on a pool of its own with this many threads (default: rayon's current
    /// pool).
    pub fn threads(mut self, threads: usize) -> Self {
        self.stage.threads = Some(threads);
        self
    }
    fn check(&self) -> Result<()> {
        self.settings.check(D)?;
        let (order, max) = (self.settings.order, self.stage.kernel.max_order());
        if order > max && self.settings.system != MomentSystem::LeastSquares {
            return Err(MsphError::KernelOrder {
                kernel: self.stage.kernel.name(),
                order,
                max_order: max,
            });
        }
        if let Some(a) = self.stage.adaptive {
            a.check()?;
        }
        let needed = system_size(D, self.settings.order);
        if !self.stage.cloud.is_empty() && self.stage.cloud.len() < needed {
            return Err(MsphError::Unservable {
                particle: self.stage.cloud.len().saturating_sub(1),
                why: format!(
                    "{} particles in all, the order-{} moment system has {needed} unknowns",
                    self.stage.cloud.len(),
                    self.settings.order
                ),
                fix: "add particles or lower the Taylor order",
            });
        }
        Ok(())
    }

    /// Finds the supports and solves the moment systems, in parallel over stencils. The result
    /// does not depend on the number of threads: each stencil's arithmetic is the same.
    ///
    /// What happened at each stencil is in [`Operators::reports`], and the counts a user must
    /// not miss (stencils enlarged, fallen back, of poor quality; the worst quality and where)
    /// in [`Operators::summary`].
    ///
    /// # Errors
    /// Bad requests ([`MsphError::OrderTooLow`], [`MsphError::BadAxis`]), bad planes (one inside
    /// the cloud: [`MsphError::MirrorInsideCloud`]), coincident particles, a cloud with fewer
    /// particles than the basis ([`MsphError::Unservable`]), and the first stencil (lowest
    /// index) that still fails after enlargement under the policies: too few neighbours,
    /// ill-conditioned, a fallback that cannot estimate an output, or under
    /// [`PoorQuality::Error`] a poor stencil. Errors at target points are
    /// [`MsphError::AtTarget`].
    ///
    /// The pipeline runs as one copy compiled in this crate for each dimension, with the
    /// kernel behind `&dyn Kernel` (see [`AsDynKernel`]).
    pub fn build(self) -> Result<Operators<D>>
    where
        K: AsDynKernel,
    {
        dispatch!(D, build_1d, build_2d, build_3d, (self.erased_at_dim()))
    }

    /// [`Self::build`] at the concrete dimension and kernel type.
    pub(super) fn build_concrete(self) -> Result<Operators<D>> {
        self.check()?;
        match self.stage.threads {
            Some(t) => rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|_| MsphError::BadParameter {
                    name: "threads",
                    value: t as f64,
                    why: "a thread pool of this size could not be started",
                })?
                .install(|| self.build_here()),
            None => self.build_here(),
        }
    }

    fn build_here(self) -> Result<Operators<D>> {
        let t0 = Instant::now();
        let support = self.stage.kernel.support();
        let (owned, own_pattern) = self.own_support(support)?;
        let sup: &Support<D> = match self.stage.support {
            Some(s) => s,
            None => owned.as_ref().expect("built above"),
        };
        let ext = sup.extended();
        let pair = sup.pair();
        // Ghosts exist within the support's reach only: no growth beyond it.
        let adaptive = self.stage.adaptive.map(|mut a| {
            a.max_growth = a.max_growth.min(sup.reach_growth());
            a
        });
        // Target rows, or the particles' own.
        let (pattern, centres, centre_h, visit): (Arc<SparsityPattern>, _, Vec<f64>, Vec<usize>) =
            match self.stage.targets {
                None => (
                    own_pattern.unwrap_or_else(|| sup.pattern_arc().clone()),
                    &ext.positions()[..ext.n_real()],
                    sup.smoothing_lengths().to_vec(),
                    sup.visit_order().to_vec(),
                ),
                Some((x, h)) => {
                    let h = self.target_h(sup, x, h)?;
                    let visit = spatial_order(x);
                    let p = search_rows(sup.tree(), ext, x, &h, false, support, pair, &visit)?;
                    (Arc::new(p), x, h, visit)
                }
            };
        let search_seconds = t0.elapsed().as_secs_f64();
        let packed: Vec<Packed<D>> = ext
            .positions()
            .par_iter()
            .zip(ext.volumes().par_iter())
            .map(|(&x, &v)| Packed { x, v })
            .collect();
        let reference = lattice_reference::<K, D>(
            self.stage.kernel,
            self.settings.order,
            &self.settings.requests,
        );
        let ctx = Ctx {
            kernel: self.stage.kernel,
            pair,
            requests: &self.settings.requests,
            packed: &packed,
            h: ext.smoothing_lengths(),
            condition_limit: self.settings.condition_limit,
            reference: &reference,
            system: self.settings.system,
        };
        let h_max = ext.smoothing_lengths().iter().copied().fold(0.0, f64::max);
        let rows = Rows {
            ctx: &ctx,
            order: self.settings.order,
            policy: self.settings.policy,
            poor: if self.stage.targets.is_some() && !self.stage.poor_set {
                PoorQuality::Report
            } else {
                self.stage.poor
            },
            adaptive,
            quality_limit: self.settings.quality_limit_for(),
            support,
            h_max,
            tree: sup.tree(),
            pattern: &pattern,
            centres,
            centre_h: &centre_h,
            rows_are_particles: self.stage.targets.is_none(),
            stability: self.settings.stability_for(D),
        };
        // `rows` borrows the pattern; its last use is here, so the pattern can move on.
        let run = rows.run(&visit);
        let (pattern, weights, reports) = run
            .map(|(v, r, own)| {
                let (p, v) = merge(pattern, v, own);
                (p, v, r)
            })
            .map_err(|e| {
                if self.stage.targets.is_some() {
                    MsphError::AtTarget {
                        target: super::error_particle(&e),
                        source: Box::new(e),
                    }
                } else {
                    e
                }
            })?;
        let summary = BuildSummary::from_reports(
            &reports,
            search_seconds,
            t0.elapsed().as_secs_f64() - search_seconds,
            self.settings.order,
            self.settings.system,
        );
        Ok(Operators {
            n_rows: centres.len(),
            n_real: ext.n_real(),
            ghosts: ext.ghosts().to_vec(),
            planes: ext.planes().to_vec(),
            pattern,
            weights: self.settings.requests.into_iter().zip(weights).collect(),
            reports,
            order: self.settings.order,
            summary,
        })
    }

    /// The support stage of a build: checks a given [`Support`] against the kernel's radius
    /// `support`, or gathers one (`None` when one was given). A support built here for the
    /// particles' own rows gives its neighbour lists away (the second value), so that enlarged
    /// rows are spliced into them in place.
    fn own_support(
        &self,
        support: f64,
    ) -> Result<(Option<Support<D>>, Option<Arc<SparsityPattern>>)> {
        if let Some(s) = self.stage.support {
            if s.kernel_support() != support {
                return Err(MsphError::BadParameter {
                    name: "support kernel radius",
                    value: s.kernel_support(),
                    why: "the Support was gathered for a kernel of another support radius",
                });
            }
            return Ok((None, None));
        }
        let opts = SupportOptions {
            rule: Some(
                self.stage
                    .rule
                    .unwrap_or(SupportRule::default_for(D, self.settings.order)),
            ),
            planes: self.settings.planes.clone(),
            pair: self.stage.pair,
            reach_growth: self.stage.adaptive.map_or(1.0, |a| a.max_growth),
        };
        let mut s = Support::new_concrete(self.stage.cloud, support, &opts)?;
        let own_pattern = self.stage.targets.is_none().then(|| s.take_pattern());
        Ok((Some(s), own_pattern))
    }

    /// The targets' smoothing lengths after the support rule.
    fn target_h(&self, sup: &Support<D>, x: &[[f64; D]], h: &[f64]) -> Result<Vec<f64>> {
        if h.len() != x.len() {
            return Err(MsphError::LengthMismatch {
                what: "target smoothing lengths",
                expected: x.len(),
                found: h.len(),
            });
        }
        for (t, p) in x.iter().enumerate() {
            crate::cloud::check_position(t, p).map_err(|e| MsphError::AtTarget {
                target: t,
                source: Box::new(e),
            })?;
            if !(h[t].is_finite() && h[t] > 0.0) {
                return Err(MsphError::AtTarget {
                    target: t,
                    source: Box::new(MsphError::BadSmoothingLength {
                        particle: t,
                        value: h[t],
                    }),
                });
            }
        }
        match sup.rule() {
            SupportRule::AtLeast { k, margin } | SupportRule::NeighbourCount { k, margin } => {
                let n = sup.extended().n_real();
                let src = &sup.extended().positions()[..n];
                let d = crate::knn::kth_nearest_source(src, x, k);
                let keep = matches!(sup.rule(), SupportRule::AtLeast { .. });
                let r = self.stage.kernel.support();
                Ok(h.iter()
                    .zip(d)
                    .map(|(&ht, dk)| {
                        let need = margin * dk / r;
                        if keep {
                            ht.max(need)
                        } else {
                            need
                        }
                    })
                    .collect())
            }
            _ => Ok(h.to_vec()),
        }
    }
}

/// The parallel loop over the rows of a build.
pub(super) struct Rows<'a, 'c, K: Kernel + ?Sized, const D: usize> {
    pub(super) ctx: &'a Ctx<'c, K, D>,
    pub(super) order: usize,
    policy: IllConditioned,
    poor: PoorQuality,
    pub(super) adaptive: Option<Adaptive>,
    pub(super) quality_limit: f64,
    pub(super) support: f64,
    pub(super) h_max: f64,
    pub(super) tree: &'a kiddo::ImmutableKdTree<f64, D>,
    pub(super) pattern: &'a Arc<SparsityPattern>,
    pub(super) centres: &'a [[f64; D]],
    pub(super) centre_h: &'a [f64],
    /// Whether the rows are the particles themselves (not target points): the boundary layer
    /// of [`MomentSystem::TruncationFit`] needs their first moments.
    pub(super) rows_are_particles: bool,
    /// The stability policy of the Laplacian rows.
    pub(super) stability: Stability,
}

/// An acceptable but poor attempt at a stencil: (predicted bound, growth, own columns, weights,
/// solve).
type Attempt = (
    f64,
    f64,
    Option<Vec<usize>>,
    Vec<f64>,
    super::stencil::Solved,
);

/// A row's result: its report, and its own columns when enlarged.
pub(super) type RowOut = (ParticleReport, Option<Vec<usize>>);

/// The weights per output on the given pattern, the reports, and the enlarged rows (row, own
/// columns, weights of every output) of a build.
type Built = (Vec<Vec<f64>>, Vec<ParticleReport>, Vec<OwnRow>);

impl<K: Kernel + ?Sized, const D: usize> Rows<'_, '_, K, D> {
    fn run(&self, visit: &[usize]) -> Result<Built> {
        // The stencils' buffers sized for the order's basis (the orders 0-2 in ten unknowns).
        match capacity(system_size(D, self.order)) {
            10 => self.run_with::<10>(visit),
            20 => self.run_with::<20>(visit),
            35 => self.run_with::<35>(visit),
            _ => self.run_with::<84>(visit),
        }
    }

    fn run_with<const N: usize>(&self, visit: &[usize]) -> Result<Built> {
        let nrows = self.centres.len();
        let nout = self.ctx.requests.len();
        let base = self.pattern;
        // Each output is one zeroed array on the given pattern (lazily committed pages), filled
        // in place, row by row; enlarged rows, which have columns of their own, are kept aside
        // and merged after the loop.
        let mut values: Vec<Vec<f64>> = (0..nout).map(|_| vec![0.0; base.nnz()]).collect();
        let mut reports = vec![ParticleReport::placeholder(); nrows];
        let value_ptrs: Vec<Disjoint<f64>> = values
            .iter_mut()
            .map(|v| Disjoint(v.as_mut_ptr()))
            .collect();
        let report_ptr = Disjoint(reports.as_mut_ptr());
        const BLOCK: usize = 256;
        type Block = std::result::Result<Vec<(usize, Vec<usize>, Vec<f64>)>, MsphError>;
        let blocks: Vec<Block> = visit
            .par_chunks(BLOCK)
            .map(|ids| {
                let mut s = Scratch::<N>::default();
                let mut w = Vec::new();
                let mut own_rows = Vec::new();
                let mut failure: Option<MsphError> = None;
                for &i in ids {
                    match self.row(i, &mut s, &mut w) {
                        Ok((report, None)) => {
                            let r = base.row_range(i);
                            for (k, ptr) in value_ptrs.iter().enumerate() {
                                // SAFETY: `visit` is a permutation of the rows, so row `i` is
                                // visited by this worker only, and its range of the value
                                // arrays (within `0..nnz`) is written by no one else; the
                                // arrays outlive the parallel loop.
                                let dst = unsafe { ptr.range(r.clone()) };
                                dst.copy_from_slice(&w[k * r.len()..(k + 1) * r.len()]);
                            }
                            // SAFETY: as above, entry `i < nrows` is written by this worker only.
                            unsafe { report_ptr.range(i..i + 1)[0] = report };
                        }
                        Ok((report, Some(cols))) => {
                            // SAFETY: as above.
                            unsafe { report_ptr.range(i..i + 1)[0] = report };
                            own_rows.push((i, cols, w.clone()));
                        }
                        Err(e) => {
                            if failure.as_ref().is_none_or(|f| {
                                super::error_particle(&e) < super::error_particle(f)
                            }) {
                                failure = Some(e);
                            }
                        }
                    }
                }
                failure.map_or(Ok(own_rows), Err)
            })
            .collect();
        if let Some(e) = blocks
            .iter()
            .filter_map(|b| b.as_ref().err())
            .min_by_key(|e| super::error_particle(e))
        {
            return Err(e.clone());
        }
        let mut own_rows: Vec<OwnRow> = blocks
            .into_iter()
            .flat_map(|b| b.expect("errors returned above"))
            .collect();
        own_rows.sort_unstable_by_key(|r| r.0);
        self.layer(&mut values, &mut reports, &mut own_rows);
        self.stabilise(self.stability, &mut values, &mut reports, &mut own_rows)?;
        Ok((values, reports, own_rows))
    }

    /// Row `i`: solve, enlarge while it fails (and the adaptive step allows), then apply the
    /// policies to what still fails.
    fn row<const N: usize>(
        &self,
        i: usize,
        s: &mut Scratch<N>,
        w: &mut Vec<f64>,
    ) -> Result<RowOut> {
        let ctx = self.ctx;
        let x = &self.centres[i];
        let h0 = self.centre_h[i];
        let nout = ctx.requests.len();
        let p = self.order;
        let d_max = ctx.requests.iter().map(|d| d.degree()).max().unwrap_or(0);
        let mut g = 1.0;
        let mut own: Option<Vec<usize>> = None;
        // The best acceptable attempt so far: (bound, growth, columns, weights, solved).
        let mut best: Option<Attempt> = None;
        let mut last_failure = None;
        loop {
            let cols: &[usize] = own.as_deref().unwrap_or(self.pattern.row(i));
            w.clear();
            w.resize(nout * cols.len(), 0.0);
            match solve(ctx, x, h0 * g, cols, p, |_| true, s, w) {
                Ok(sv) => {
                    let q = if sv.quality.is_nan() { 1.0 } else { sv.quality };
                    // The predicted truncation bound scales as q h^{p + 1 - d}.
                    let bound = q * g.powi((p + 1 - d_max.min(p + 1)) as i32);
                    if q <= self.quality_limit {
                        if let Some(out) =
                            self.boundary_fit(i, g, (sv.first_moment, sv.third_moment), w)?
                        {
                            return Ok(out);
                        }
                        // Passes: taken as it is (the weights are in `w`).
                        let report = ParticleReport::solved(&sv, cols.len(), p, h0, g, false);
                        return Ok((report, own));
                    }
                    if best.as_ref().is_none_or(|b| bound < b.0) {
                        best = Some((bound, g, own.clone(), w.clone(), sv));
                    }
                }
                Err(f) => last_failure = Some(f),
            }
            match self.adaptive {
                Some(a) if g * a.growth <= a.max_growth * (1.0 + 1e-12) => {
                    g *= a.growth;
                    let mut c = Vec::new();
                    gather_row(
                        self.tree,
                        ctx.h,
                        self.h_max,
                        x,
                        h0 * g,
                        self.support,
                        ctx.pair,
                        None,
                        &mut c,
                    );
                    own = Some(c);
                }
                _ => break,
            }
        }
        if let Some((_, g, cols, wb, sv)) = best {
            let cols_len = cols.as_ref().map_or(self.pattern.row(i).len(), |c| c.len());
            let poor = !sv.quality.is_nan() && sv.quality > self.quality_limit;
            if poor && self.poor == PoorQuality::Error {
                return Err(MsphError::PoorStencil {
                    particle: i,
                    output: ctx.requests[0].to_string(),
                    quality: sv.quality,
                    limit: self.quality_limit,
                    growth: g,
                });
            }
            *w = wb;
            if !poor
                && let Some(out) = self.boundary_fit(i, g, (sv.first_moment, sv.third_moment), w)?
            {
                return Ok(out);
            }
            let report = ParticleReport::solved(&sv, cols_len, p, h0, g, poor);
            return Ok((report, cols));
        }
        // No order-p solve at any size: the policies.
        let failure = last_failure.expect("a failed solve");
        let report = self.fall_back(i, g, own.as_deref(), failure, s, w)?;
        Ok((report, own))
    }

    /// Row `i` failed at the requested order with its support grown `g` times (its own
    /// columns, if enlarged): the error, or under [`IllConditioned::FallBack`] each output at
    /// the highest lower order that passes and can estimate it.
    fn fall_back<const N: usize>(
        &self,
        i: usize,
        g: f64,
        own: Option<&[usize]>,
        failure: Failure,
        s: &mut Scratch<N>,
        w: &mut Vec<f64>,
    ) -> Result<ParticleReport> {
        let ctx = self.ctx;
        let (x, h0, p) = (&self.centres[i], self.centre_h[i], self.order);
        let cols: &[usize] = own.unwrap_or(self.pattern.row(i));
        let err = |f: Failure, order: usize| match f {
            Failure::TooFew { needed } => MsphError::TooFewNeighbours {
                particle: i,
                neighbours: cols.len(),
                needed,
                order,
            },
            Failure::IllConditioned { condition } => MsphError::IllConditioned {
                particle: i,
                order,
                neighbours: cols.len(),
                condition,
                limit: ctx.condition_limit,
            },
        };
        if self.policy == IllConditioned::Error {
            return Err(err(failure, p));
        }
        w.clear();
        w.resize(ctx.requests.len() * cols.len(), 0.0);
        let mut lowest = p;
        let (mut cond, mut res) = (0.0f64, 0.0f64);
        let mut ls = false;
        for (k, d) in ctx.requests.iter().enumerate() {
            let mut done = false;
            for q in (d.degree()..p).rev() {
                if let Ok(sv) = solve(ctx, x, h0 * g, cols, q, |m| m == k, s, w) {
                    lowest = lowest.min(q);
                    cond = cond.max(sv.condition);
                    res = res.max(sv.residual);
                    ls |= sv.least_squares;
                    done = true;
                    break;
                }
            }
            if !done {
                return Err(MsphError::FallBackImpossible {
                    particle: i,
                    output: d.to_string(),
                    needed: d.degree(),
                    reason: Box::new(err(failure, p)),
                });
            }
        }
        Ok(ParticleReport {
            neighbours: cols.len(),
            order: lowest,
            condition: cond,
            quality: f64::NAN,
            moment_residual: res,
            growth: g,
            h: h0 * g,
            poor: false,
            first_moment: f64::NAN,
            third_moment: f64::NAN,
            least_squares: ls,
            gershgorin: f64::NAN,
            positive: false,
            one_sided: false,
        })
    }
}
