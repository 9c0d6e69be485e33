//! MSPH operators as sparse weight matrices.
//!
//! [`OperatorBuilder`] solves the moment system (Eqs. 2.5-2.10, see [`crate::moments`]) at every
//! particle for the outputs the problem asks for and nothing else, and stores each as the values
//! of a CSR matrix on the neighbour pattern: applying an operator is a sparse mat-vec.
//!
//! ```
//! use msph::prelude::*;
//!
//! // 41 equally spaced particles on [0, 1], h = 1.5 Delta, order 2 (MSPH).
//! let x: Vec<f64> = (0..41).map(|i| i as f64 / 40.0).collect();
//! let h = smoothing_lengths_1d(&x, 1.5)?;
//! let v = volumes_1d(&x, 0.0, 1.0)?;
//! let cloud = Cloud::new(x.iter().map(|&xi| [xi]).collect(), v, h)?;
//! let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
//!     .request(Derivative::D(0))
//!     .request(Derivative::Laplacian)
//!     .build()?;
//! // A quadratic is differentiated exactly, up to round-off, boundary particles included.
//! let f: Vec<f64> = x.iter().map(|&x| 1.0 + 2.0 * x + 3.0 * x * x).collect();
//! let fxx = ops.matrix(Derivative::Laplacian)?.mul_vec(&f);
//! assert!(fxx.iter().all(|&v| (v - 6.0).abs() < 1e-8));
//! # Ok::<(), msph::MsphError>(())
//! ```
//!
//! With mirror planes, ask for an operator *for a field of given parity*
//! ([`Operators::operator`]): the ghosts' weights are folded back onto their sources, and a field
//! held at a value `b` on a plane ([`Parity::OddAbout`]) gives an affine operator `W f + c`.

use crate::cloud::Cloud;
use crate::error::{MsphError, Result};
use crate::kernel::Kernel;
use crate::moments::{
    dot_prefix, kernel_row, norm1, rank1_update, system_size, taylor_row, SmallLu, NMAX,
};
use crate::neighbours::{
    find_neighbours_in_order, spatial_order, ExtendedCloud, Ghost, MirrorPlane, PairSmoothing,
    Parity,
};
use crate::sparse::{CsrMatrix, SparsityPattern};
use rayon::prelude::*;
use std::sync::Arc;

/// A derivative estimate the operators can give.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Derivative {
    /// The kernel estimate of the value, `F_1` of Eq. 2.9.
    Value,
    /// The first derivative along an axis.
    D(usize),
    /// The second derivative `d^2/dx_a dx_b` (symmetric in `a`, `b`).
    D2(usize, usize),
    /// The Laplacian, the trace of the Hessian (one solve, not the whole Hessian).
    Laplacian,
}

impl Derivative {
    /// The Taylor order needed: 0, 1 or 2.
    pub fn degree(self) -> usize {
        match self {
            Self::Value => 0,
            Self::D(_) => 1,
            Self::D2(..) | Self::Laplacian => 2,
        }
    }

    fn canonical(self) -> Self {
        match self {
            Self::D2(a, b) if a > b => Self::D2(b, a),
            d => d,
        }
    }

    fn check(self, dim: usize) -> Result<()> {
        let bad = match self {
            Self::D(a) => (a >= dim).then_some(a),
            Self::D2(a, b) => (a.max(b) >= dim).then_some(a.max(b)),
            _ => None,
        };
        bad.map_or(Ok(()), |axis| Err(MsphError::BadAxis { axis, dim }))
    }

    /// The coefficient vector `c` over the basis of [`crate::moments::multi_indices`] such that
    /// the output is `c . F`.
    fn coefficients(self, dim: usize) -> [f64; NMAX] {
        let mut c = [0.0; NMAX];
        match self.canonical() {
            Self::Value => c[0] = 1.0,
            Self::D(a) => c[1 + a] = 1.0,
            Self::D2(a, b) if a == b => c[1 + dim + a] = 1.0,
            Self::D2(a, b) => {
                let pairs: Vec<(usize, usize)> = [(0, 1), (1, 2), (0, 2)]
                    .into_iter()
                    .filter(|&(_, q)| q < dim)
                    .collect();
                let k = pairs
                    .iter()
                    .position(|&p| p == (a, b))
                    .expect("checked axes");
                c[1 + 2 * dim + k] = 1.0;
            }
            Self::Laplacian => {
                for a in 0..dim {
                    c[1 + dim + a] = 1.0;
                }
            }
        }
        c
    }
}

impl std::fmt::Display for Derivative {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Value => write!(f, "value"),
            Self::D(a) => write!(f, "first derivative along axis {a}"),
            Self::D2(a, b) => write!(f, "second derivative d2/dx{a}dx{b}"),
            Self::Laplacian => write!(f, "Laplacian"),
        }
    }
}

/// What to do with a particle whose moment matrix is singular, ill-conditioned, or short of
/// neighbours.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum IllConditioned {
    /// Fail with [`MsphError::IllConditioned`] or [`MsphError::TooFewNeighbours`].
    #[default]
    Error,
    /// Drop the Taylor order at that particle (2, then 1, then 0) until the moment matrix
    /// passes; outputs above the order reached take the decoupled (CSPM) estimate of their own
    /// row of Eq. 2.5, `F_beta = sum_j Phi_beta(j) (f_j - f_i) V_j / B_{beta beta}` (Chen et
    /// al. 1999), exact for linear fields on symmetric stencils only. Reported per particle in
    /// [`Operators::reports`]; fails only if a decoupled diagonal `B_{beta beta}` vanishes.
    FallBack,
}

/// What the build found at one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleReport {
    /// Neighbours in its support (itself and ghosts included).
    pub neighbours: usize,
    /// The Taylor order of the moment system actually solved (below the requested order only
    /// under [`IllConditioned::FallBack`]).
    pub order: usize,
    /// The 1-norm condition estimate of the (row-equilibrated, scaled) moment matrix solved.
    pub condition: f64,
}

/// Configures and builds [`Operators`].
pub struct OperatorBuilder<'a, K: Kernel + ?Sized, const D: usize> {
    cloud: &'a Cloud<D>,
    kernel: &'a K,
    order: usize,
    planes: Vec<MirrorPlane>,
    pair: PairSmoothing,
    requests: Vec<Derivative>,
    policy: IllConditioned,
    condition_limit: f64,
}

impl<'a, K: Kernel + ?Sized, const D: usize> OperatorBuilder<'a, K, D> {
    /// A builder at order 2 (MSPH), gather smoothing lengths, no mirror planes, no outputs yet,
    /// erroring on ill-conditioned particles with a condition limit of `1e10`.
    pub fn new(cloud: &'a Cloud<D>, kernel: &'a K) -> Self {
        Self {
            cloud,
            kernel,
            order: 2,
            planes: Vec::new(),
            pair: PairSmoothing::Gather,
            requests: Vec::new(),
            policy: IllConditioned::Error,
            condition_limit: 1e10,
        }
    }
    /// The Taylor order: 0 (SPH, Shepard-normalised value), 1 (CSPM), 2 (MSPH).
    pub fn order(mut self, order: usize) -> Self {
        self.order = order;
        self
    }
    /// Adds a mirror plane (ghost particles across it).
    pub fn mirror(mut self, plane: MirrorPlane) -> Self {
        self.planes.push(plane);
        self
    }
    /// How a pair's smoothing length is taken (default [`PairSmoothing::Gather`]).
    pub fn pair_smoothing(mut self, pair: PairSmoothing) -> Self {
        self.pair = pair;
        self
    }
    /// Asks for an output. Only what is asked for is solved and stored.
    pub fn request(mut self, d: Derivative) -> Self {
        let d = d.canonical();
        if !self.requests.contains(&d) {
            self.requests.push(d);
        }
        self
    }
    /// Asks for several outputs.
    pub fn requests(mut self, ds: impl IntoIterator<Item = Derivative>) -> Self {
        for d in ds {
            self = self.request(d);
        }
        self
    }
    /// The policy for ill-conditioned particles (default [`IllConditioned::Error`]).
    pub fn on_ill_conditioned(mut self, policy: IllConditioned) -> Self {
        self.policy = policy;
        self
    }
    /// The largest acceptable 1-norm condition estimate of a moment matrix (default `1e10`).
    pub fn condition_limit(mut self, limit: f64) -> Self {
        self.condition_limit = limit;
        self
    }

    /// Finds the neighbours and solves the moment systems, in parallel over particles (rayon's
    /// current pool). The result does not depend on the number of threads: each particle's
    /// arithmetic is the same.
    ///
    /// # Errors
    /// Bad requests ([`MsphError::OrderTooLow`], [`MsphError::BadAxis`]), bad planes, coincident
    /// particles, and, under [`IllConditioned::Error`], the first particle (lowest index) that
    /// has too few neighbours or an ill-conditioned moment matrix.
    pub fn build(self) -> Result<Operators<D>> {
        if self.order > 2 {
            return Err(MsphError::BadParameter {
                name: "order",
                value: self.order as f64,
                why: "the Taylor order must be 0, 1 or 2",
            });
        }
        if self.condition_limit.is_nan() || self.condition_limit <= 1.0 {
            return Err(MsphError::BadParameter {
                name: "condition limit",
                value: self.condition_limit,
                why: "must exceed 1",
            });
        }
        for &d in &self.requests {
            d.check(D)?;
            if d.degree() > self.order {
                return Err(MsphError::OrderTooLow {
                    requested: d.to_string(),
                    needed: d.degree(),
                    order: self.order,
                });
            }
        }
        let support = self.kernel.support();
        let reach = support * self.cloud.h_max();
        let ext = ExtendedCloud::new(self.cloud, &self.planes, reach)?;
        let n = self.cloud.len();
        // Particles are visited in a spatial order, so that consecutive particles share most
        // of their neighbours in cache whatever the numbering of the cloud; each row is still
        // written to its own place, and its arithmetic does not depend on the order.
        let visit = spatial_order(self.cloud.positions());
        let pattern = Arc::new(find_neighbours_in_order(&ext, support, self.pair, &visit)?);
        let nnz = pattern.nnz();
        let nout = self.requests.len();
        // Position and volume side by side: one cache line per neighbour in the solves.
        let packed: Vec<Packed<D>> = ext
            .positions()
            .par_iter()
            .zip(ext.volumes().par_iter())
            .map(|(&x, &v)| Packed { x, v })
            .collect();
        // Each output is one zeroed array on the pattern (lazily committed pages), filled in
        // place, row by row.
        let mut values: Vec<Vec<f64>> = (0..nout).map(|_| vec![0.0; nnz]).collect();
        let placeholder = ParticleReport {
            neighbours: 0,
            order: 0,
            condition: 0.0,
        };
        let mut reports = vec![placeholder; n];
        let value_ptrs: Vec<Disjoint<f64>> = values
            .iter_mut()
            .map(|v| Disjoint(v.as_mut_ptr()))
            .collect();
        let report_ptr = Disjoint(reports.as_mut_ptr());
        const BLOCK: usize = 256;
        let failures: Vec<MsphError> = visit
            .par_chunks(BLOCK)
            .filter_map(|ids| {
                let mut phi_v = Vec::new();
                let mut w = Vec::new();
                let mut failure: Option<MsphError> = None;
                for &i in ids {
                    match self.particle(&ext, &packed, &pattern, i, &mut phi_v, &mut w) {
                        Ok(report) => {
                            let r = pattern.row_range(i);
                            for (k, ptr) in value_ptrs.iter().enumerate() {
                                // SAFETY: `visit` is a permutation of the rows, so row `i` is
                                // visited by this worker only, and its range of the value
                                // arrays (within `0..nnz`) is written by no one else; the
                                // arrays outlive the parallel loop.
                                let dst = unsafe { ptr.range(r.clone()) };
                                dst.copy_from_slice(&w[k * r.len()..(k + 1) * r.len()]);
                            }
                            // SAFETY: as above, entry `i < n` is written by this worker only.
                            unsafe { report_ptr.range(i..i + 1)[0] = report };
                        }
                        Err(e) => {
                            if failure
                                .as_ref()
                                .map_or(true, |f| error_particle(&e) < error_particle(f))
                            {
                                failure = Some(e);
                            }
                        }
                    }
                }
                failure
            })
            .collect();
        if let Some(e) = failures.into_iter().min_by_key(error_particle) {
            return Err(e);
        }
        Ok(Operators {
            n_real: n,
            ghosts: ext.ghosts().to_vec(),
            planes: self.planes,
            pattern,
            weights: self.requests.into_iter().zip(values).collect(),
            reports,
            order: self.order,
        })
    }

    /// Solves particle `i`: the weights of output `k` on its neighbours go to
    /// `w[k * neighbours..(k + 1) * neighbours]`.
    fn particle(
        &self,
        ext: &ExtendedCloud<D>,
        packed: &[Packed<D>],
        pattern: &SparsityPattern,
        i: usize,
        phi_v: &mut Vec<[f64; NMAX]>,
        w: &mut Vec<f64>,
    ) -> Result<ParticleReport> {
        let xi0 = ext.positions()[i];
        let hi = ext.smoothing_lengths()[i];
        let inv_h = 1.0 / hi;
        let inv_hd = inv_h.powi(D as i32);
        let cols = pattern.row(i);
        let order = self.order;
        let n = system_size(D, order);
        // Assemble B = sum_j Phi(j) Theta(j)^T V_j in scaled coordinates, keeping Phi(j) V_j.
        let mut b = [0.0; NMAX * NMAX];
        phi_v.clear();
        let mut phi = [0.0; NMAX];
        let mut theta = [0.0; NMAX];
        let h = ext.smoothing_lengths();
        for &j in cols {
            let pj = &packed[j];
            let mut xi = [0.0; D];
            for a in 0..D {
                xi[a] = (pj.x[a] - xi0[a]) * inv_h;
            }
            let lambda = match self.pair {
                PairSmoothing::Gather => 1.0,
                pair => hi / pair.pair(hi, h[j]),
            };
            kernel_row(self.kernel, &xi, lambda, order, &mut phi);
            taylor_row(&xi, order, &mut theta);
            let v = pj.v * inv_hd;
            for p in phi[..n].iter_mut() {
                *p *= v;
            }
            rank1_update(&mut b, &phi, &theta, n);
            phi_v.push(phi);
        }
        // Equilibrate rows: row scale factors also apply to Phi.
        let mut rs = [1.0; NMAX];
        for r in 0..n {
            let m = (0..n).map(|c| b[r * NMAX + c].abs()).fold(0.0, f64::max);
            if m > 0.0 && m.is_finite() {
                rs[r] = 1.0 / m;
                for c in 0..n {
                    b[r * NMAX + c] *= rs[r];
                }
            }
        }
        // Factorise at the requested order, or lower under FallBack.
        let mut p = order;
        let (lu, condition) = loop {
            let m = system_size(D, p);
            let attempt = if cols.len() < m {
                Err(MsphError::TooFewNeighbours {
                    particle: i,
                    neighbours: cols.len(),
                    needed: m,
                    order: p,
                })
            } else {
                match SmallLu::new(&b, m) {
                    None => Err(MsphError::IllConditioned {
                        particle: i,
                        order: p,
                        neighbours: cols.len(),
                        condition: f64::INFINITY,
                        limit: self.condition_limit,
                    }),
                    Some(lu) => {
                        let k = norm1(&b, m) * lu.inverse_norm1_estimate();
                        if k.is_finite() && k <= self.condition_limit {
                            Ok((lu, k))
                        } else {
                            Err(MsphError::IllConditioned {
                                particle: i,
                                order: p,
                                neighbours: cols.len(),
                                condition: k,
                                limit: self.condition_limit,
                            })
                        }
                    }
                }
            };
            match attempt {
                Ok(r) => break r,
                Err(e) if self.policy == IllConditioned::Error || p == 0 => return Err(e),
                Err(_) => p -= 1,
            }
        };
        let m = system_size(D, p);
        let self_pos = cols.binary_search(&i).ok();
        let nc = cols.len();
        w.clear();
        w.resize(self.requests.len() * nc, 0.0);
        for (k, &d) in self.requests.iter().enumerate() {
            let scale = 1.0 / hi.powi(d.degree() as i32);
            let c = d.coefficients(D);
            let o = &mut w[k * nc..(k + 1) * nc];
            if d.degree() <= p {
                let mut z = c;
                lu.solve_transposed(&mut z[..m]);
                for (r, zr) in z[..m].iter_mut().enumerate() {
                    *zr *= rs[r] * scale;
                }
                for (ow, pv) in o.iter_mut().zip(phi_v.iter()) {
                    *ow = dot_prefix(&z, pv, m);
                }
            } else {
                // Decoupled estimate of each basis output in c: sum_j Phi_beta V (f_j - f_i) / B_bb.
                for (beta, &cb) in c.iter().enumerate().take(system_size(D, order)) {
                    if cb == 0.0 {
                        continue;
                    }
                    let bbb = b[beta * NMAX + beta] / rs[beta];
                    if bbb == 0.0 || !bbb.is_finite() {
                        return Err(MsphError::IllConditioned {
                            particle: i,
                            order: 0,
                            neighbours: cols.len(),
                            condition: f64::INFINITY,
                            limit: self.condition_limit,
                        });
                    }
                    let mut sum = 0.0;
                    for (ow, pv) in o.iter_mut().zip(phi_v.iter()) {
                        let w = cb * pv[beta] / bbb * scale;
                        *ow += w;
                        sum += w;
                    }
                    // The -f_i term: on the particle itself (always in its own support).
                    let s = self_pos.expect("a particle is its own neighbour");
                    o[s] -= sum;
                }
            }
        }
        // Weights that overflow (a decoupled diagonal B_bb tiny but not zero, volumes near the
        // smallest normal number whose equilibration factors overflow): refuse them rather
        // than return infinities or NaNs.
        if !w.iter().all(|x| x.is_finite()) {
            return Err(MsphError::IllConditioned {
                particle: i,
                order: p,
                neighbours: cols.len(),
                condition: f64::INFINITY,
                limit: self.condition_limit,
            });
        }
        Ok(ParticleReport {
            neighbours: cols.len(),
            order: p,
            condition,
        })
    }
}

/// The particle an error names (`usize::MAX` for errors that name none), to report the lowest.
fn error_particle(e: &MsphError) -> usize {
    match e {
        MsphError::NonFinitePosition { particle, .. }
        | MsphError::BadSmoothingLength { particle, .. }
        | MsphError::BadVolume { particle, .. }
        | MsphError::CoincidentParticles { particle, .. }
        | MsphError::TooFewNeighbours { particle, .. }
        | MsphError::IllConditioned { particle, .. } => *particle,
        _ => usize::MAX,
    }
}

/// A particle's position and volume, stored together for the solves.
#[derive(Clone, Copy)]
struct Packed<const D: usize> {
    x: [f64; D],
    v: f64,
}

/// A raw pointer to an array that parallel workers fill at disjoint positions.
#[derive(Clone, Copy)]
struct Disjoint<T>(*mut T);

// SAFETY: the pointer is only dereferenced through `range`, whose callers guarantee that no
// two threads touch the same elements.
unsafe impl<T: Send> Send for Disjoint<T> {}
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    /// The elements `r` of the array as a mutable slice.
    ///
    /// # Safety
    /// `r` lies within the array, the array outlives the slice, and no other reference to these
    /// elements exists while the slice lives.
    #[allow(clippy::mut_from_ref)]
    unsafe fn range(&self, r: std::ops::Range<usize>) -> &mut [T] {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(r.start), r.len()) }
    }
}

/// Operator weights on the neighbour pattern of the real particles over the extended cloud.
#[derive(Clone, Debug)]
pub struct Operators<const D: usize> {
    n_real: usize,
    ghosts: Vec<Ghost>,
    planes: Vec<MirrorPlane>,
    pattern: Arc<SparsityPattern>,
    weights: Vec<(Derivative, Vec<f64>)>,
    reports: Vec<ParticleReport>,
    order: usize,
}

/// An operator on the real particles: `apply(f) = matrix f + offset`. The offset is zero unless a
/// field is held at a nonzero value on a mirror plane ([`Parity::OddAbout`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Operator {
    /// The weights, `n x n` over the real particles.
    pub matrix: CsrMatrix,
    /// The affine part, one entry per particle (all zero when no field value is held).
    pub offset: Vec<f64>,
}

impl Operator {
    /// `out = matrix f + offset`.
    pub fn apply_into(&self, f: &[f64], out: &mut [f64]) {
        self.matrix.mul_vec_into(f, out);
        for (o, c) in out.iter_mut().zip(&self.offset) {
            *o += c;
        }
    }
    /// `matrix f + offset` as a new vector.
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.matrix.nrows()];
        self.apply_into(f, &mut out);
        out
    }
}

impl<const D: usize> Operators<D> {
    /// Number of real particles.
    pub fn len(&self) -> usize {
        self.n_real
    }
    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.n_real == 0
    }
    /// The Taylor order requested.
    pub fn order(&self) -> usize {
        self.order
    }
    /// The neighbour pattern: real particles by extended cloud (real then ghosts).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    /// The ghosts, in the order of the extended cloud's columns after the real particles.
    pub fn ghosts(&self) -> &[Ghost] {
        &self.ghosts
    }
    /// What the build found at each particle.
    pub fn reports(&self) -> &[ParticleReport] {
        &self.reports
    }
    /// The outputs built.
    pub fn derivatives(&self) -> impl Iterator<Item = Derivative> + '_ {
        self.weights.iter().map(|(d, _)| *d)
    }

    /// The raw weights of `d` over the extended cloud, on [`Self::pattern`].
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] if `d` was not requested.
    pub fn raw(&self, d: Derivative) -> Result<CsrMatrix> {
        Ok(CsrMatrix::new(
            self.pattern.clone(),
            self.values(d)?.to_vec(),
        ))
    }

    fn values(&self, d: Derivative) -> Result<&[f64]> {
        let d = d.canonical();
        self.weights
            .iter()
            .find(|(k, _)| *k == d)
            .map(|(_, v)| v.as_slice())
            .ok_or(MsphError::BadParameter {
                name: "derivative not requested at build",
                value: d.degree() as f64,
                why: "request it from the OperatorBuilder",
            })
    }

    /// The operator for a field whose parity across mirror plane `k` is `parity[k]`: each
    /// ghost's weight is added to its source (times -1 for odd parity), and `2 b` times it to the
    /// offset for [`Parity::OddAbout`]`(b)`.
    ///
    /// # Errors
    /// `d` not requested, or `parity.len()` not the number of planes.
    pub fn operator(&self, d: Derivative, parity: &[Parity]) -> Result<Operator> {
        if parity.len() != self.planes.len() {
            return Err(MsphError::LengthMismatch {
                what: "parities (one per mirror plane)",
                expected: self.planes.len(),
                found: parity.len(),
            });
        }
        let w = self.values(d)?;
        let n = self.n_real;
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut col_idx = Vec::with_capacity(self.pattern.nnz());
        let mut values = Vec::with_capacity(self.pattern.nnz());
        let mut offset = vec![0.0; n];
        let mut folded: Vec<(usize, f64)> = Vec::new();
        for (i, off) in offset.iter_mut().enumerate() {
            folded.clear();
            for k in self.pattern.row_range(i) {
                let (c, wk) = (self.pattern.col_idx()[k], w[k]);
                if c < n {
                    folded.push((c, wk));
                } else {
                    let g = self.ghosts[c - n];
                    match parity[g.plane] {
                        Parity::Even => folded.push((g.source, wk)),
                        Parity::Odd => folded.push((g.source, -wk)),
                        Parity::OddAbout(bv) => {
                            folded.push((g.source, -wk));
                            *off += 2.0 * bv * wk;
                        }
                    }
                }
            }
            folded.sort_by_key(|e| e.0);
            for &(c, v) in folded.iter() {
                if col_idx.len() > row_ptr[i] && *col_idx.last().expect("nonempty") == c {
                    *values.last_mut().expect("nonempty") += v;
                } else {
                    col_idx.push(c);
                    values.push(v);
                }
            }
            row_ptr.push(col_idx.len());
        }
        let pattern = SparsityPattern::new(n, n, row_ptr, col_idx)
            .expect("folded rows are sorted and unique");
        Ok(Operator {
            matrix: CsrMatrix::new(Arc::new(pattern), values),
            offset,
        })
    }

    /// The weights of `d`, one per entry of [`Self::pattern`] (row `i` holds the weights of
    /// particle `i` on its neighbours over the extended cloud), without copying them.
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] if `d` was not requested.
    pub fn weights(&self, d: Derivative) -> Result<&[f64]> {
        self.values(d)
    }

    /// `out = W f` for the output `d`, without forming a [`CsrMatrix`] (no copy of the weights),
    /// when the operators were built without mirror planes. `f` and `out` have one entry per
    /// particle.
    ///
    /// # Errors
    /// `d` not requested, mirror planes present (use [`Self::operator`]), or lengths of `f` or
    /// `out` not the number of particles.
    pub fn apply_into(&self, d: Derivative, f: &[f64], out: &mut [f64]) -> Result<()> {
        self.no_planes()?;
        let w = self.values(d)?;
        for (what, len) in [("field values", f.len()), ("output values", out.len())] {
            if len != self.n_real {
                return Err(MsphError::LengthMismatch {
                    what,
                    expected: self.n_real,
                    found: len,
                });
            }
        }
        let p = &*self.pattern;
        let (row_ptr, col_idx) = (p.row_ptr(), p.col_idx());
        const CHUNK: usize = 4096;
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
            let start = c * CHUNK;
            for (k, oi) in o.iter_mut().enumerate() {
                let r = row_ptr[start + k]..row_ptr[start + k + 1];
                *oi = col_idx[r.clone()]
                    .iter()
                    .zip(&w[r])
                    .map(|(&j, &wj)| wj * f[j])
                    .sum();
            }
        });
        Ok(())
    }

    /// All outputs as `n x n` matrices sharing one pattern, consuming the operators so that the
    /// weights are moved, not copied (for operators built without mirror planes).
    ///
    /// # Errors
    /// Mirror planes present (use [`Self::operator`] with parities).
    pub fn into_matrices(self) -> Result<Vec<(Derivative, CsrMatrix)>> {
        self.no_planes()?;
        let pattern = self.pattern;
        Ok(self
            .weights
            .into_iter()
            .map(|(d, w)| (d, CsrMatrix::new(pattern.clone(), w)))
            .collect())
    }

    fn no_planes(&self) -> Result<()> {
        if self.planes.is_empty() {
            Ok(())
        } else {
            Err(MsphError::LengthMismatch {
                what: "parities (use Operators::operator with one per mirror plane)",
                expected: self.planes.len(),
                found: 0,
            })
        }
    }

    /// The `n x n` weight matrix of `d` when the operators were built without mirror planes.
    ///
    /// # Errors
    /// `d` not requested, or mirror planes present (use [`Self::operator`] with parities).
    pub fn matrix(&self, d: Derivative) -> Result<CsrMatrix> {
        self.no_planes()?;
        let w = self.values(d)?;
        Ok(CsrMatrix::new(self.pattern.clone(), w.to_vec()))
    }
}
