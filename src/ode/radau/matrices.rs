//! The two iteration matrices of the Radau IIA simplified Newton iteration, the real
//! `γ̂/h I - J` and the complex `(α̂ + i β̂)/h I - J`, with the condensation of the local
//! unknowns: their factorisation and their solves.
//!
//! The two systems are independent, so with [`RadauOptions::concurrent_min_unknowns`] or
//! more unknowns in them (after condensation) each factorisation pair, and each Newton
//! iteration's pair of solves, may run on two threads of rayon's pool (`rayon::join`). The
//! complex system costs about twice the real one, so at best the real one is hidden behind
//! it. Whether that pays depends on the machine's other core, so [`Mode`] times both ways as
//! the run goes and takes the faster. Every operation is the same as in the sequential order,
//! so are the results, bit for bit. The default threshold, 400 unknowns, leaves out small
//! systems, whose solves take a few microseconds, where even the timing would cost.
//! Sequential against concurrent on the benchmark problems (Brusselator, shear band):
//!
//! ```text
//! cargo bench -p msph-bench --bench radau
//! ```
//!
//! [`RadauOptions::concurrent_min_unknowns`]: super::RadauOptions::concurrent_min_unknowns

use super::complex::ComplexMatrix;
use super::condense::{Condensed, Partition};
use crate::ode::linsolve::{IterationMatrix, SolveTimings};
use faer::c64;
use std::time::Instant;

/// Both iteration matrices, with the condensation of the local unknowns.
pub(super) struct Matrices {
    /// `γ̂/h I - J`, as `I - (h/γ̂) J`.
    pub(super) real: IterationMatrix,
    /// `(α̂ + i β̂)/h I - J`.
    pub(super) complex: ComplexMatrix,
    /// With [`RadauOptions::condense_max_entries`](super::RadauOptions::condense_max_entries):
    /// the local unknowns eliminated, `real` and `complex` then hold the Schur complements on
    /// the kept ones.
    cond: Option<Box<Condensation>>,
    /// Wall-clock time of the factorisations and solves, condensation included (kept only
    /// with condensation or concurrency: on small systems the clock reads would cost as much
    /// as the solves; [`Self::timings`]).
    wall: SolveTimings,
    /// Whether the two systems may be handled concurrently (large enough).
    concurrent: bool,
    /// The choice between sequential and concurrent, for factorisations and for solves.
    factor_mode: Mode,
    solve_mode: Mode,
}

impl Matrices {
    /// The matrices of dimension `m` (after the condensation `part`, if any), handled
    /// concurrently from `concurrent_min` unknowns.
    pub(super) fn new(
        real: IterationMatrix,
        complex: ComplexMatrix,
        part: Option<Partition>,
        m: usize,
        concurrent_min: usize,
    ) -> Self {
        Self {
            real,
            complex,
            cond: part.map(|p| Box::new(Condensation::new(p))),
            wall: SolveTimings::default(),
            concurrent: m >= concurrent_min,
            factor_mode: Mode::default(),
            solve_mode: Mode::default(),
        }
    }

    /// Whether the wall clock is read around the factorisations and solves.
    fn timed(&self) -> bool {
        self.concurrent || self.cond.is_some()
    }

    /// Wall-clock time of the factorisations and solves with the condensation's work (the
    /// sum of the two matrices' own times where neither condensation nor concurrency is on).
    pub(super) fn timings(&self) -> SolveTimings {
        if self.timed() {
            return self.wall;
        }
        let (a, b) = (self.real.timings(), self.complex.timings());
        let mut t = self.wall;
        t.factor = a.factor + b.factor;
        t.solve = a.solve + b.solve;
        t
    }

    /// Whether the two systems may go to two threads now (the pool may have been resized).
    fn may_overlap(&self) -> bool {
        self.concurrent && rayon::current_num_threads() > 1
    }

    /// How often each way was taken, factorisations and solves: `[[sequential, concurrent]; 2]`.
    pub(super) fn concurrency_counts(&self) -> [[usize; 2]; 2] {
        [self.factor_mode.taken, self.solve_mode.taken]
    }

    /// Number of eliminated unknowns (0 without condensation).
    pub(super) fn condensed_unknowns(&self) -> usize {
        self.cond.as_ref().map_or(0, |c| c.part.eliminated())
    }

    /// Factorises both matrices for the step size `h` and the Jacobian values `jac`, with
    /// `eig = (γ̂, α̂, β̂)`.
    pub(super) fn factor(
        &mut self,
        eig: (f64, f64, f64),
        h: f64,
        jac: &[f64],
    ) -> Result<(), String> {
        let start = self.timed().then(Instant::now);
        let (g, a, b) = eig;
        let concurrent = self.may_overlap() && self.factor_mode.choose();
        let (real, complex) = (&mut self.real, &mut self.complex);
        let (r, c) = match self.cond.as_deref_mut() {
            None => join_if(
                concurrent,
                move || real.factor(h / g, jac),
                move || complex.factor(a / h, b / h, jac),
            ),
            Some(cd) => {
                let Condensation {
                    part,
                    real: rc,
                    real_eff,
                    complex: cc,
                    complex_eff,
                    ..
                } = cd;
                let part = &*part;
                join_if(
                    concurrent,
                    move || {
                        rc.factor(part, 1.0, h / g, jac, real_eff)?;
                        real.factor(h / g, real_eff)
                    },
                    move || {
                        cc.factor(part, c64::new(a / h, b / h), 1.0, jac, complex_eff)?;
                        complex.factor_complex(a / h, b / h, complex_eff)
                    },
                )
            }
        };
        if let Some(start) = start {
            let took = start.elapsed();
            self.wall.factor += took;
            if self.may_overlap() {
                self.factor_mode.record(concurrent, took);
            }
        }
        r.and(c)
    }

    /// Solves `(γ̂/h_f I - J) x = r` in the scaled form `(I - (h_f/γ̂) J) x = (h_f/γ̂) r`
    /// (`b` holds the scaled right-hand side).
    pub(super) fn solve_real(&mut self, b: &mut [f64]) {
        let start = self.timed().then(Instant::now);
        let real = &self.real;
        match self.cond.as_deref_mut() {
            None => real.solve(b),
            Some(c) => c.real.solve(&c.part, b, &mut [], |bg, _| real.solve(bg)),
        }
        if let Some(start) = start {
            self.wall.solve += start.elapsed();
        }
        self.wall.solves += 1;
    }

    /// Solves the two systems of a Newton iteration: the real one on `z1` as
    /// [`Self::solve_real`], and `((α̂ + i β̂)/h_f I - J)(u + i v) = r + i s` with
    /// `(re, im) = (r, s) -> (u, v)`.
    pub(super) fn solve_newton(&mut self, z1: &mut [f64], re: &mut [f64], im: &mut [f64]) {
        let start = self.timed().then(Instant::now);
        let concurrent = self.may_overlap() && self.solve_mode.choose();
        let (real, complex) = (&mut self.real, &mut self.complex);
        match self.cond.as_deref_mut() {
            None => {
                join_if(
                    concurrent,
                    move || real.solve(z1),
                    move || complex.solve(re, im),
                );
            }
            Some(c) => {
                let Condensation {
                    part,
                    real: rc,
                    complex: cx,
                    ..
                } = c;
                let part = &*part;
                join_if(
                    concurrent,
                    move || rc.solve(part, z1, &mut [], |bg, _| real.solve(bg)),
                    move || cx.solve(part, re, im, |gr, gi| complex.solve(gr, gi)),
                );
            }
        }
        self.wall.solves += 2;
        if let Some(start) = start {
            let took = start.elapsed();
            self.wall.solve += took;
            if self.may_overlap() {
                self.solve_mode.record(concurrent, took);
            }
        }
    }
}

/// The choice between handling the two systems one after the other or concurrently, by the
/// wall time each way has taken (a moving average over its last few uses): the faster way is
/// taken, the other every [`Mode::PROBE`]th time, so that a change in what the machine's
/// other core is doing is noticed. Where the sequential way takes less than
/// [`Mode::MIN_SECONDS`], concurrency is not tried: a `rayon::join` called from outside the
/// pool hands the job to one worker and the second half to another, waking both, which on
/// the project's 2-core machine costs tens of microseconds. Measured on the shear band's
/// default scheme (442 particles, 1325 unknowns after condensation, bandwidths 11; `cargo run
/// --release -p shear-band --example shear_band_integrators -- --radau-only --repeat 5`, idle
/// machine): the 653 Newton solve pairs (about 90 us each) took 0.110-0.126 s forced
/// concurrent against 0.073 s sequential, and the 149 factorisation pairs (about 0.4 ms) the
/// same either way (0.056-0.064 s); with a threshold of 40 us the probes made the run
/// 0.256-0.263 s against 0.230-0.240 s sequential, with 150 us (factorisations still probed)
/// 0.213-0.222 s against 0.205-0.210 s, and with the threshold of 1 ms 0.205-0.210 s, the
/// sequential time (three rounds each, alternated). Both ways compute the same, bit for bit.
#[derive(Clone, Copy, Debug, Default)]
struct Mode {
    /// Average seconds a use, sequential and concurrent (0: not yet measured).
    avg: [f64; 2],
    /// Uses so far, each way.
    taken: [usize; 2],
}

impl Mode {
    /// One use in this many takes the slower way.
    const PROBE: usize = 16;
    /// The weight of the newest time in the average.
    const WEIGHT: f64 = 0.25;
    /// Sequential uses shorter than this stay sequential (see the type's docs).
    const MIN_SECONDS: f64 = 1e-3;

    /// Whether to go concurrent this time.
    fn choose(&self) -> bool {
        let [s, c] = self.avg;
        if s < Self::MIN_SECONDS {
            // Not yet measured, or too short to pay.
            return false;
        }
        if c == 0.0 {
            return true;
        }
        let faster = c < s;
        if (self.taken[0] + self.taken[1]).is_multiple_of(Self::PROBE) {
            !faster
        } else {
            faster
        }
    }

    /// A use of `took`, concurrent or not.
    fn record(&mut self, concurrent: bool, took: std::time::Duration) {
        let k = usize::from(concurrent);
        let t = took.as_secs_f64().max(1e-9);
        self.avg[k] = if self.avg[k] == 0.0 {
            t
        } else {
            (1.0 - Self::WEIGHT) * self.avg[k] + Self::WEIGHT * t
        };
        self.taken[k] += 1;
    }
}

/// `(a(), b())`, on two threads of rayon's pool when `concurrent`.
fn join_if<A, B, RA, RB>(concurrent: bool, a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if concurrent {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

/// The condensation of the local unknowns ([`super::condense`]) for both iteration matrices.
struct Condensation {
    part: Partition,
    real: Condensed<f64>,
    real_eff: Vec<f64>,
    complex: Condensed<c64>,
    complex_eff: Vec<c64>,
}

impl Condensation {
    fn new(part: Partition) -> Self {
        let nnz = part.s_pattern.nnz();
        Self {
            real: Condensed::new(&part),
            real_eff: vec![0.0; nnz],
            complex: Condensed::new(&part),
            complex_eff: vec![c64::new(0.0, 0.0); nnz],
            part,
        }
    }
}
