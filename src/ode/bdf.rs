//! The BDF integrator (see the [module documentation](super) for the method).

use super::jacobian::FdJacobian;
use super::linsolve::IterationMatrix;
use super::{
    worst_components, wrms, Advance, BdfOptions, LinearSolverKind, NewtonKind, OdeError, OdeSystem,
    RhsError, Stats, UROUND,
};

// CVODE's constants (cvode.c).
const ADDON: f64 = 1e-6;
const BIAS1: f64 = 6.0;
const BIAS2: f64 = 6.0;
const BIAS3: f64 = 10.0;
const ETAMIN: f64 = 0.1;
const ETAMXF: f64 = 0.2;
const ETAMX1: f64 = 10000.0;
const ETAMX2: f64 = 10.0;
const ETACF: f64 = 0.25;
const THRESH: f64 = 1.5;
const MXNEF1: usize = 3;
const SMALL_NEF: usize = 2;
const LONG_WAIT: usize = 10;
const CRDOWN: f64 = 0.3;
const RDIV: f64 = 2.0;
const DGMAX: f64 = 0.3;
const DGMAX_J: f64 = 0.2;
const MSBP: usize = 20;
const NLSCOEF: f64 = 0.1;
const HUB_FACTOR: f64 = 0.1;
const STALD_RESID: f64 = 0.1;
const STALD_RRCUT: f64 = 1.0;
const STALD_MIN_ANGLE: f64 = 0.45;

/// Why a corrector attempt failed.
#[derive(Clone, Debug)]
enum Failure {
    /// The iteration did not converge.
    Diverged,
    /// The right-hand side refused the state.
    Refused(RhsError),
    /// The right-hand side returned a non-finite value.
    NonFinite(Option<usize>),
    /// The iteration matrix was singular.
    Singular(String),
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum NFlag {
    FirstCall,
    PrevConvFail,
    PrevErrFail,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum ConvFail {
    None,
    BadJ,
    Other,
}

/// The complete internal state of a [`Bdf`] integrator, in plain vectors and numbers, so that it
/// can be written to disk. [`Bdf::from_snapshot`] with the same options continues bit for bit as
/// the uninterrupted run would.
///
/// Layout: `zn` is the Nordsieck array, `(max_order + 1) * n` values, row `j` (`z_j = h^j y^(j) / j!`)
/// at `zn[j*n..(j+1)*n]`; `tau` the last step sizes (`tau[1]` the latest); `jac` the Jacobian
/// values in use (pattern order, or `n*n` row-major), `factored` whether `I - gammap * jac` was
/// factorised (it is refactorised on restore, which reproduces the same factors).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)]
pub struct BdfSnapshot {
    pub n: usize,
    pub qmax: usize,
    pub t: f64,
    pub h: f64,
    pub hprime: f64,
    pub hu: f64,
    pub eta: f64,
    pub etamax: f64,
    pub q: usize,
    pub qprime: usize,
    pub qwait: usize,
    pub zn: Vec<f64>,
    pub tau: Vec<f64>,
    pub tq: Vec<f64>,
    pub l: Vec<f64>,
    pub saved_tq5: f64,
    pub gamma: f64,
    pub gammap: f64,
    pub gamrat: f64,
    pub rl1: f64,
    pub crate_: f64,
    pub acnrm: f64,
    pub nst: usize,
    pub nscon: usize,
    pub nstlp: usize,
    pub nstlj: usize,
    pub jac: Vec<f64>,
    pub jac_valid: bool,
    pub factored: bool,
    pub ewt: Vec<f64>,
    pub acor: Vec<f64>,
    pub started: bool,
    pub stald: Vec<f64>,
    pub t_g: f64,
    pub g_prev: Vec<f64>,
    pub events_initialized: bool,
    /// Stats in the order of [`Stats`]'s fields: steps, rejected_steps, rhs_calls,
    /// rhs_calls_jacobian, jac_evals, factorizations, newton_iters, newton_conv_failures,
    /// order_counts[0..6], stability_order_reductions, event_evals, jacobian_colors.
    pub stats: Vec<usize>,
}

/// Variable-order, variable-step BDF integrator (orders 1-5, Nordsieck form, CVODE's strategy).
pub struct Bdf<S: OdeSystem> {
    sys: S,
    opts: BdfOptions,
    n: usize,
    qmax: usize,
    atol: Vec<f64>,
    // Step state.
    t: f64,
    h: f64,
    hprime: f64,
    hu: f64,
    eta: f64,
    etamax: f64,
    q: usize,
    qprime: usize,
    qwait: usize,
    zn: Vec<Vec<f64>>,
    tau: Vec<f64>,
    tq: [f64; 6],
    l: Vec<f64>,
    saved_tq5: f64,
    gamma: f64,
    gammap: f64,
    gamrat: f64,
    rl1: f64,
    crate_: f64,
    acnrm: f64,
    nst: usize,
    nscon: usize,
    nstlp: usize,
    nstlj: usize,
    started: bool,
    // Linear algebra.
    jac: Vec<f64>,
    jac_valid: bool,
    factored: bool,
    jcur: bool,
    matrix: Option<IterationMatrix>,
    fd: Option<FdJacobian>,
    // Work vectors.
    ewt: Vec<f64>,
    acor: Vec<f64>,
    ftemp: Vec<f64>,
    ycur: Vec<f64>,
    tempv: Vec<f64>,
    // Stability limit detection: ||z_q|| / h^q of the last steps at the current order.
    stald: Vec<f64>,
    // Events.
    t_g: f64,
    g_prev: Vec<f64>,
    g_tmp: Vec<f64>,
    events_initialized: bool,
    stats: Stats,
}

fn validate(n: usize, y0: &[f64], opts: &BdfOptions) -> Result<Vec<f64>, OdeError> {
    if y0.len() != n {
        return Err(OdeError::bad(format!(
            "y0 has {} components, the system {n}",
            y0.len()
        )));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(OdeError::bad("y0 is not finite"));
    }
    if !(opts.rtol >= 0.0 && opts.rtol.is_finite()) {
        return Err(OdeError::bad(format!(
            "rtol = {} must be finite and >= 0",
            opts.rtol
        )));
    }
    let atol: Vec<f64> = (0..n)
        .map(|i| match &opts.atol {
            super::Tolerance::Scalar(a) => Ok(*a),
            super::Tolerance::PerComponent(v) if v.len() == n => Ok(v[i]),
            super::Tolerance::PerComponent(v) => Err(OdeError::bad(format!(
                "atol has {} components, the system {n}",
                v.len()
            ))),
        })
        .collect::<Result<_, _>>()?;
    if let Some(i) = atol.iter().position(|&a| !(a > 0.0 && a.is_finite())) {
        return Err(OdeError::bad(format!(
            "atol[{i}] = {} must be finite and > 0",
            atol[i]
        )));
    }
    if !(1..=5).contains(&opts.max_order) {
        return Err(OdeError::bad(format!(
            "max_order = {} must be in 1..=5",
            opts.max_order
        )));
    }
    if let Some(q) = opts.fixed_order {
        if !(1..=5).contains(&q) {
            return Err(OdeError::bad(format!("fixed_order = {q} must be in 1..=5")));
        }
    }
    if let Some(h) = opts.fixed_step {
        if !(h > 0.0 && h.is_finite()) {
            return Err(OdeError::bad(format!(
                "fixed_step = {h} must be finite and > 0"
            )));
        }
    }
    if let Some(h) = opts.h0 {
        if !(h > 0.0 && h.is_finite()) {
            return Err(OdeError::bad(format!("h0 = {h} must be finite and > 0")));
        }
    }
    if opts.h_max.is_nan()
        || opts.h_min.is_nan()
        || opts.h_max <= 0.0
        || opts.h_min < 0.0
        || opts.h_min > opts.h_max
    {
        return Err(OdeError::bad(format!(
            "need 0 <= h_min <= h_max, 0 < h_max (h_min = {}, h_max = {})",
            opts.h_min, opts.h_max
        )));
    }
    if opts.max_newton_iters == 0
        || opts.max_error_test_failures == 0
        || opts.max_convergence_failures == 0
    {
        return Err(OdeError::bad(
            "max_newton_iters, max_error_test_failures and max_convergence_failures must be >= 1",
        ));
    }
    Ok(atol)
}

impl<S: OdeSystem> Bdf<S> {
    /// Sets up the integration of `system` from `(t0, y0)`. Queries the Jacobian pattern and
    /// prepares the linear solver (symbolic analysis, colouring); no right-hand side is evaluated
    /// until the first step.
    pub fn new(system: S, t0: f64, y0: &[f64], options: BdfOptions) -> Result<Self, OdeError> {
        let n = system.len();
        let atol = validate(n, y0, &options)?;
        if !t0.is_finite() {
            return Err(OdeError::bad("t0 is not finite"));
        }
        if let Some(ts) = options.t_stop {
            if ts.is_nan() || ts < t0 {
                return Err(OdeError::bad(format!("t_stop = {ts} is before t0 = {t0}")));
            }
        }
        let qmax = options.fixed_order.unwrap_or(options.max_order);
        let q = options.fixed_order.unwrap_or(1);
        let mut zn = vec![vec![0.0; n]; qmax + 1];
        zn[0].copy_from_slice(y0);
        let (matrix, fd, jac) = Self::linear_setup(&system, n, &options)?;
        let ne = system.num_events();
        let mut s = Self {
            sys: system,
            n,
            qmax,
            atol,
            t: t0,
            h: 0.0,
            hprime: 0.0,
            hu: 0.0,
            eta: 1.0,
            etamax: ETAMX1,
            q,
            qprime: q,
            qwait: q + 1,
            zn,
            tau: vec![0.0; qmax + 2],
            tq: [0.0; 6],
            l: vec![0.0; qmax + 1],
            saved_tq5: 0.0,
            gamma: 0.0,
            gammap: 0.0,
            gamrat: 1.0,
            rl1: 1.0,
            crate_: 1.0,
            acnrm: 0.0,
            nst: 0,
            nscon: 0,
            nstlp: 0,
            nstlj: 0,
            started: false,
            jac,
            jac_valid: false,
            factored: false,
            jcur: false,
            matrix,
            fd,
            ewt: vec![0.0; n],
            acor: vec![0.0; n],
            ftemp: vec![0.0; n],
            ycur: vec![0.0; n],
            tempv: vec![0.0; n],
            stald: Vec::new(),
            t_g: t0,
            g_prev: vec![0.0; ne],
            g_tmp: vec![0.0; ne],
            events_initialized: false,
            stats: Stats::default(),
            opts: options,
        };
        if s.opts.fixed_order.is_some() {
            s.qwait = LONG_WAIT;
        }
        s.stats.jacobian_colors = s.fd.as_ref().map_or(0, |f| f.num_colors());
        s.set_ewt();
        Ok(s)
    }

    #[allow(clippy::type_complexity)]
    fn linear_setup(
        system: &S,
        n: usize,
        options: &BdfOptions,
    ) -> Result<(Option<IterationMatrix>, Option<FdJacobian>, Vec<f64>), OdeError> {
        if options.newton == NewtonKind::FixedPoint {
            return Ok((None, None, Vec::new()));
        }
        let pattern = system.jacobian_pattern();
        if let Some(p) = &pattern {
            if p.nrows() != n || p.ncols() != n {
                return Err(OdeError::bad(format!(
                    "Jacobian pattern is {}x{}, the system has {n} unknowns",
                    p.nrows(),
                    p.ncols()
                )));
            }
        }
        if options.linear_solver == LinearSolverKind::Banded && pattern.is_none() && n > 0 {
            return Err(OdeError::bad("the banded solver needs a Jacobian pattern"));
        }
        let m = IterationMatrix::new(options.linear_solver, n, pattern.as_ref())
            .map_err(OdeError::bad)?;
        let fd = FdJacobian::new(n, pattern.as_ref());
        let nv = pattern.as_ref().map_or(n * n, |p| p.nnz());
        Ok((Some(m), Some(fd), vec![0.0; nv]))
    }

    /// The current time (end of the last step).
    pub fn t(&self) -> f64 {
        self.t
    }
    /// The solution at [`Self::t`].
    pub fn y(&self) -> &[f64] {
        &self.zn[0]
    }
    /// The step size to be attempted next (0 before the start).
    pub fn h(&self) -> f64 {
        if self.nst > 0 {
            self.hprime
        } else {
            self.h
        }
    }
    /// The step size of the last successful step (0 before the first).
    pub fn last_step(&self) -> f64 {
        self.hu
    }
    /// The order of the last step (the order to be used next before the first step).
    pub fn order(&self) -> usize {
        self.q
    }
    /// Work counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    /// The system.
    pub fn system(&self) -> &S {
        &self.sys
    }
    /// The system, mutable (changing it between steps changes the problem: if `f` jumps, reset).
    pub fn system_mut(&mut self) -> &mut S {
        &mut self.sys
    }
    /// Gives the system back.
    pub fn into_system(self) -> S {
        self.sys
    }
    /// The options in use.
    pub fn options(&self) -> &BdfOptions {
        &self.opts
    }
    /// The linear solver in use (`None` for fixed-point iteration).
    pub fn linear_solver(&self) -> Option<LinearSolverKind> {
        self.matrix.as_ref().map(|m| m.kind())
    }

    fn set_ewt(&mut self) {
        let rtol = self.opts.rtol;
        for ((w, y), a) in self.ewt.iter_mut().zip(&self.zn[0]).zip(&self.atol) {
            *w = 1.0 / (rtol * y.abs() + a);
        }
    }

    fn worst(&self) -> Vec<usize> {
        worst_components(&self.acor, &self.ewt)
    }

    /// Evaluates the rhs into `out`, checking for non-finite values.
    fn eval_rhs(
        sys: &mut S,
        stats: &mut Stats,
        t: f64,
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), Failure> {
        stats.rhs_calls += 1;
        sys.rhs(t, y, out).map_err(Failure::Refused)?;
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(Failure::NonFinite(Some(i)));
        }
        Ok(())
    }

    /// Initial step and `z_1` (CVODE's `cvHin` with the upper bound of `cvUpperBoundH0`).
    fn ensure_started(&mut self, t_out: Option<f64>) -> Result<(), OdeError> {
        if self.started {
            return Ok(());
        }
        let n = self.n;
        let t0 = self.t;
        let y0 = self.zn[0].clone();
        let mut f0 = vec![0.0; n];
        Self::eval_rhs(&mut self.sys, &mut self.stats, t0, &y0, &mut f0).map_err(|e| {
            OdeError::InitialRhs {
                t: t0,
                message: match e {
                    Failure::Refused(r) => r.to_string(),
                    Failure::NonFinite(c) => format!("non-finite value in component {c:?}"),
                    _ => "failure".into(),
                },
            }
        })?;
        let tend = match (t_out, self.opts.t_stop) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let mut h = if let Some(h) = self.opts.fixed_step {
            h
        } else if let Some(h) = self.opts.h0 {
            h
        } else {
            self.initial_step(t0, &y0, &f0, tend)
        };
        h = h.min(self.opts.h_max);
        if let Some(ts) = self.opts.t_stop {
            if ts > t0 && t0 + h > ts {
                h = ts - t0;
            }
        }
        if h.is_nan() || h <= 0.0 {
            return Err(OdeError::bad("zero initial step: t_stop equals t0"));
        }
        for (z, f) in self.zn[1].iter_mut().zip(&f0) {
            *z = h * f;
        }
        self.h = h;
        self.hprime = h;
        for t in self.tau.iter_mut() {
            *t = h;
        }
        self.started = true;
        Ok(())
    }

    fn initial_step(&mut self, t0: f64, y0: &[f64], f0: &[f64], tend: Option<f64>) -> f64 {
        let tdist = tend.map_or(f64::INFINITY, |te| (te - t0).abs());
        let tround = UROUND * t0.abs().max(tend.map_or(0.0, f64::abs));
        let hlb = 100.0 * tround;
        // Upper bound: no component changes by more than ~10 % of itself (plus atol).
        let mut hub_inv: f64 = 0.0;
        for i in 0..self.n {
            let denom = HUB_FACTOR * y0[i].abs() + self.atol[i];
            hub_inv = hub_inv.max(f0[i].abs() / denom);
        }
        let mut hub = HUB_FACTOR * tdist;
        if !hub.is_finite() || hub * hub_inv > 1.0 {
            hub = if hub_inv > 0.0 { 1.0 / hub_inv } else { hub };
        }
        if !hub.is_finite() {
            hub = 1.0;
        }
        let mut hg = (hlb * hub).sqrt();
        if hub < hlb || hg == 0.0 {
            return if hub < hlb {
                hub.max(hlb * 0.0 + f64::MIN_POSITIVE)
            } else {
                hub * 1e-6
            };
        }
        let mut hnew = hg;
        let mut y = vec![0.0; self.n];
        let mut f1 = vec![0.0; self.n];
        let mut ydd = vec![0.0; self.n];
        let mut count = 0;
        loop {
            count += 1;
            let mut ok = false;
            for _ in 0..4 {
                for i in 0..self.n {
                    y[i] = y0[i] + hg * f0[i];
                }
                if Self::eval_rhs(&mut self.sys, &mut self.stats, t0 + hg, &y, &mut f1).is_ok() {
                    ok = true;
                    break;
                }
                hg *= 0.2;
            }
            if !ok {
                break;
            }
            for i in 0..self.n {
                ydd[i] = (f1[i] - f0[i]) / hg;
            }
            let yddnrm = wrms(&ydd, &self.ewt);
            hnew = if yddnrm * hub * hub > 2.0 {
                (2.0 / yddnrm).sqrt()
            } else {
                (hg * hub).sqrt()
            };
            if count >= 4 {
                break;
            }
            let hrat = hnew / hg;
            if hrat > 0.5 && hrat < 2.0 {
                break;
            }
            if count >= 2 && hrat > 2.0 {
                hnew = hg;
                break;
            }
            hg = hnew;
        }
        (0.5 * hnew).clamp(hlb.max(f64::MIN_POSITIVE), hub)
    }

    /// Initialises the Nordsieck history from known derivatives: `derivs[k]` is `y^(k+1)(t0)`,
    /// so `z_j = h^j derivs[j-1] / j!` for `j = 1..=min(order, derivs.len())`. Only before the
    /// first step. With it, a run at a fixed order starts at full accuracy (order tests).
    pub fn set_history_derivatives(&mut self, derivs: &[Vec<f64>]) -> Result<(), OdeError> {
        if self.nst > 0 {
            return Err(OdeError::bad(
                "set_history_derivatives only before the first step",
            ));
        }
        self.ensure_started(None)?;
        let h = self.h;
        let mut fact = 1.0;
        for j in 1..=self.q.min(derivs.len()) {
            if derivs[j - 1].len() != self.n {
                return Err(OdeError::bad("derivative of the wrong length"));
            }
            fact *= h / j as f64;
            for (z, d) in self.zn[j].iter_mut().zip(&derivs[j - 1]) {
                *z = fact * d;
            }
        }
        Ok(())
    }

    fn rescale(&mut self) {
        let mut factor = self.eta;
        for j in 1..=self.q {
            for z in self.zn[j].iter_mut() {
                *z *= factor;
            }
            factor *= self.eta;
        }
        self.h *= self.eta;
        self.hprime = self.h;
        self.nscon = 0;
    }

    fn predict(&mut self) {
        self.t += self.h;
        let q = self.q;
        for k in 1..=q {
            for j in (k..=q).rev() {
                let (lo, hi) = self.zn.split_at_mut(j);
                for (a, b) in lo[j - 1].iter_mut().zip(&hi[0]) {
                    *a += b;
                }
            }
        }
    }

    fn restore(&mut self, saved_t: f64) {
        self.t = saved_t;
        let q = self.q;
        for k in 1..=q {
            for j in (k..=q).rev() {
                let (lo, hi) = self.zn.split_at_mut(j);
                for (a, b) in lo[j - 1].iter_mut().zip(&hi[0]) {
                    *a -= b;
                }
            }
        }
    }

    /// `l` and `tq` of the fixed-leading-coefficient BDF for the current step history
    /// (CVODE's `cvSetBDF` and `cvSetTqBDF`).
    fn set_coeffs(&mut self) {
        let q = self.q;
        let h = self.h;
        let l = &mut self.l;
        for v in l.iter_mut() {
            *v = 0.0;
        }
        l[0] = 1.0;
        l[1] = 1.0;
        let mut xi_inv = 1.0;
        let mut xistar_inv = 1.0;
        let mut alpha0 = -1.0;
        let mut alpha0_hat = -1.0;
        let mut hsum = h;
        if q > 1 {
            for j in 2..q {
                hsum += self.tau[j - 1];
                xi_inv = h / hsum;
                alpha0 -= 1.0 / j as f64;
                for i in (1..=j).rev() {
                    l[i] += l[i - 1] * xi_inv;
                }
            }
            alpha0 -= 1.0 / q as f64;
            xistar_inv = -l[1] - alpha0;
            hsum += self.tau[q - 1];
            xi_inv = h / hsum;
            alpha0_hat = -l[1] - xi_inv;
            for i in (1..=q).rev() {
                l[i] += l[i - 1] * xistar_inv;
            }
        }
        // Error-test constants.
        let qf = q as f64;
        let a1 = 1.0 - alpha0_hat + alpha0;
        let a2 = 1.0 + qf * a1;
        self.tq[2] = (a1 / (alpha0 * a2)).abs();
        self.tq[5] = (a2 * xistar_inv / (l[q] * xi_inv)).abs();
        if self.qwait == 1 {
            if q > 1 {
                let c = xistar_inv / l[q];
                let a3 = alpha0 + 1.0 / qf;
                let a4 = alpha0_hat + xi_inv;
                let cpinv = (1.0 - a4 + a3) / a3;
                self.tq[1] = (c * cpinv).abs();
            } else {
                self.tq[1] = 1.0;
            }
            hsum += self.tau[q];
            let xi_inv = h / hsum;
            let a5 = alpha0 - 1.0 / (qf + 1.0);
            let a6 = alpha0_hat - xi_inv;
            let cppinv = (1.0 - a6 + a5) / a2;
            self.tq[3] = (cppinv / (xi_inv * (qf + 2.0) * a5)).abs();
        }
        self.tq[4] = NLSCOEF / self.tq[2];
        self.rl1 = 1.0 / self.l[1];
        self.gamma = self.h * self.rl1;
        if self.nst == 0 && !self.factored {
            self.gammap = self.gamma;
        }
        self.gamrat = if self.gammap != 0.0 {
            self.gamma / self.gammap
        } else {
            1.0
        };
    }

    /// Changes the order by `+1` or `-1`, adjusting the Nordsieck array (`cvAdjustOrder`).
    fn adjust_order(&mut self, deltaq: isize) {
        let q = self.q;
        if deltaq == 1 {
            // cvIncreaseBDF
            for v in self.l.iter_mut() {
                *v = 0.0;
            }
            self.l[2] = 1.0;
            let mut alpha1 = 1.0;
            let mut prod = 1.0;
            let mut xiold = 1.0;
            let mut alpha0 = -1.0;
            let mut hsum = self.h;
            if q > 1 {
                for j in 1..q {
                    hsum += self.tau[j + 1];
                    let xi = hsum / self.h;
                    prod *= xi;
                    alpha0 -= 1.0 / (j + 1) as f64;
                    alpha1 += 1.0 / xi;
                    for i in (2..=j + 2).rev() {
                        self.l[i] = self.l[i] * xiold + self.l[i - 1];
                    }
                    xiold = xi;
                }
            }
            let a1 = (-alpha0 - alpha1) / prod;
            let lq = q + 1;
            let qmax = self.qmax;
            if lq != qmax {
                let (lo, hi) = self.zn.split_at_mut(qmax);
                lo[lq].copy_from_slice(&hi[0]);
            }
            for z in self.zn[lq].iter_mut() {
                *z *= a1;
            }
            for j in 2..=q {
                let lj = self.l[j];
                let (lo, hi) = self.zn.split_at_mut(lq);
                for (a, b) in lo[j].iter_mut().zip(&hi[0]) {
                    *a += lj * b;
                }
            }
        } else if deltaq == -1 && q > 2 {
            // cvDecreaseBDF
            for v in self.l.iter_mut() {
                *v = 0.0;
            }
            self.l[2] = 1.0;
            let mut hsum = 0.0;
            for j in 1..=q - 2 {
                hsum += self.tau[j];
                let xi = hsum / self.h;
                for i in (2..=j + 2).rev() {
                    self.l[i] = self.l[i] * xi + self.l[i - 1];
                }
            }
            for j in 2..q {
                let lj = self.l[j];
                let (lo, hi) = self.zn.split_at_mut(q);
                for (a, b) in lo[j].iter_mut().zip(&hi[0]) {
                    *a -= lj * b;
                }
            }
        }
    }

    /// Jacobian evaluation (if needed) and factorisation of `M = I - γ J` (CVODE's `lsetup`).
    fn lsetup(&mut self, convfail: ConvFail) -> Result<(), Failure> {
        let dgamma = if self.gammap != 0.0 {
            (self.gamma / self.gammap - 1.0).abs()
        } else {
            1.0
        };
        let jbad = !self.jac_valid
            || self.nst == 0
            || self.nst >= self.nstlj + self.opts.jacobian_max_age
            || (convfail == ConvFail::BadJ && dgamma < DGMAX_J)
            || convfail == ConvFail::Other;
        if jbad {
            self.stats.jac_evals += 1;
            self.nstlj = self.nst;
            self.jcur = true;
            self.jac_valid = false;
            let analytic = self
                .sys
                .jacobian(self.t, &self.ycur, &mut self.jac)
                .map_err(Failure::Refused)?;
            if !analytic {
                let fd = self
                    .fd
                    .as_mut()
                    .expect("Newton has a finite-difference Jacobian");
                let calls = fd
                    .evaluate(
                        &mut self.sys,
                        self.t,
                        &self.ycur,
                        &self.ftemp,
                        &self.ewt,
                        self.h,
                        &mut self.jac,
                    )
                    .map_err(Failure::Refused)?;
                self.stats.rhs_calls += calls;
                self.stats.rhs_calls_jacobian += calls;
            }
            if let Some(i) = self.jac.iter().position(|v| !v.is_finite()) {
                return Err(Failure::NonFinite(Some(i)));
            }
            self.jac_valid = true;
        } else {
            self.jcur = false;
        }
        self.stats.factorizations += 1;
        self.nstlp = self.nst;
        self.gammap = self.gamma;
        self.gamrat = 1.0;
        self.crate_ = 1.0;
        self.factored = false;
        let m = self
            .matrix
            .as_mut()
            .expect("Newton has an iteration matrix");
        m.factor(self.gamma, &self.jac).map_err(Failure::Singular)?;
        self.factored = true;
        Ok(())
    }

    /// Solves the corrector equation; on success `acor` holds `y_n - y_n^(0)` and `acnrm` its
    /// norm (CVODE's `cvNls` with the Newton or functional iteration).
    fn nls(&mut self, nflag: NFlag) -> Result<(), Failure> {
        let newton = self.opts.newton == NewtonKind::Modified;
        let mut convfail = if matches!(nflag, NFlag::FirstCall | NFlag::PrevErrFail) {
            ConvFail::None
        } else {
            ConvFail::Other
        };
        let mut call_setup = newton
            && (nflag != NFlag::FirstCall
                || self.nst == 0
                || !self.factored
                || self.nst >= self.nstlp + MSBP
                || (self.gamrat - 1.0).abs() > DGMAX);
        if !newton {
            self.crate_ = 1.0;
        }
        loop {
            self.ycur.copy_from_slice(&self.zn[0]);
            Self::eval_rhs(
                &mut self.sys,
                &mut self.stats,
                self.t,
                &self.ycur,
                &mut self.ftemp,
            )?;
            if call_setup {
                self.lsetup(convfail)?;
            }
            self.acor.fill(0.0);
            // The rate estimate of earlier steps is not trusted for a first iterate.
            self.crate_ = 1.0;
            match self.iterate(newton) {
                Ok(()) => return Ok(()),
                Err(Failure::Diverged) if newton && !self.jcur => {
                    convfail = ConvFail::BadJ;
                    call_setup = true;
                }
                Err(Failure::Refused(_)) | Err(Failure::NonFinite(_)) if newton && !self.jcur => {
                    // A stale Jacobian may have sent the iterate out of the domain.
                    convfail = ConvFail::BadJ;
                    call_setup = true;
                }
                Err(e) => return Err(e),
            }
        }
    }

    fn iterate(&mut self, newton: bool) -> Result<(), Failure> {
        let mut delp = 0.0;
        let mut m = 0;
        let maxcor = self.opts.max_newton_iters;
        loop {
            self.stats.newton_iters += 1;
            // tempv = γ f - (rl1 z_1 + acor)  (Newton residual, or new acor for functional).
            let (g, rl1) = (self.gamma, self.rl1);
            let del;
            if newton {
                for i in 0..self.n {
                    self.tempv[i] = g * self.ftemp[i] - (rl1 * self.zn[1][i] + self.acor[i]);
                }
                self.matrix
                    .as_ref()
                    .expect("iteration matrix")
                    .solve(&mut self.tempv);
                if self.gamrat != 1.0 {
                    let s = 2.0 / (1.0 + self.gamrat);
                    for v in self.tempv.iter_mut() {
                        *v *= s;
                    }
                }
                if self.tempv.iter().any(|v| !v.is_finite()) {
                    return Err(Failure::Diverged);
                }
                del = wrms(&self.tempv, &self.ewt);
                for i in 0..self.n {
                    self.acor[i] += self.tempv[i];
                    self.ycur[i] = self.zn[0][i] + self.acor[i];
                }
            } else {
                for i in 0..self.n {
                    let a = g * self.ftemp[i] - rl1 * self.zn[1][i];
                    self.tempv[i] = a - self.acor[i];
                    self.acor[i] = a;
                    self.ycur[i] = self.zn[0][i] + a;
                }
                del = wrms(&self.tempv, &self.ewt);
            }
            if m > 0 {
                self.crate_ = (CRDOWN * self.crate_).max(del / delp);
            }
            let dcon = del * self.crate_.min(1.0) / self.tq[4];
            if dcon <= 1.0 {
                self.acnrm = if m == 0 {
                    del
                } else {
                    wrms(&self.acor, &self.ewt)
                };
                return Ok(());
            }
            m += 1;
            if m == maxcor || (m >= 2 && del > RDIV * delp) {
                return Err(Failure::Diverged);
            }
            delp = del;
            Self::eval_rhs(
                &mut self.sys,
                &mut self.stats,
                self.t,
                &self.ycur,
                &mut self.ftemp,
            )?;
        }
    }

    fn failure_error(&self, f: &Failure, failures: usize) -> OdeError {
        let (t, h, order, worst) = (self.t, self.h, self.q, self.worst());
        match f {
            Failure::Diverged => OdeError::ConvergenceFailures {
                t,
                h,
                order,
                worst,
                failures,
            },
            Failure::Refused(e) => OdeError::RhsRefused {
                t,
                h,
                order,
                component: e.component,
                message: e.message.clone(),
                worst,
            },
            Failure::NonFinite(c) => OdeError::NonFiniteRhs {
                t,
                h,
                order,
                component: *c,
                worst,
            },
            Failure::Singular(m) => OdeError::LinearSolver {
                t,
                h,
                order,
                message: m.clone(),
                worst,
            },
        }
    }

    /// Takes one internal step (does not locate events; [`Self::advance_to`] does).
    pub fn step(&mut self) -> Result<(), OdeError> {
        self.ensure_started(None)?;
        self.step_inner()
    }

    fn step_inner(&mut self) -> Result<(), OdeError> {
        if self.stats.steps >= self.opts.max_steps {
            return Err(OdeError::TooManySteps {
                t: self.t,
                h: self.h(),
                order: self.q,
                max_steps: self.opts.max_steps,
                worst: self.worst(),
            });
        }
        if let Some(ts) = self.opts.t_stop {
            if self.t >= ts {
                return Err(OdeError::bad(format!(
                    "the integrator is at t_stop = {ts}: cannot step past it"
                )));
            }
        }
        let fixed = self.opts.fixed_step.is_some();
        if self.nst > 0 && !fixed {
            if self.qprime != self.q {
                self.adjust_order(self.qprime as isize - self.q as isize);
                self.q = self.qprime;
                self.qwait = self.q + 1;
                self.stald.clear();
            }
            if self.hprime != self.h {
                self.eta = self.hprime / self.h;
                self.rescale();
            }
        }
        // Never step past t_stop.
        let mut lands_on_stop = false;
        if let Some(ts) = self.opts.t_stop {
            if self.t + self.h >= ts
                || (ts - self.t - self.h).abs() <= 100.0 * UROUND * ts.abs().max(self.t.abs())
            {
                self.eta = (ts - self.t) / self.h;
                if self.eta != 1.0 {
                    self.rescale();
                }
                lands_on_stop = true;
            }
        }
        let saved_t = self.t;
        let mut nef = 0;
        let mut ncf = 0;
        let mut nflag = NFlag::FirstCall;
        let mut last_failure: Option<Failure> = None;
        let mut first_attempt = true;
        let dsm = loop {
            let habs = self.h.abs();
            if !(first_attempt && lands_on_stop)
                && (habs < self.opts.h_min || habs < 10.0 * UROUND * self.t.abs() || habs == 0.0)
            {
                let f = last_failure.as_ref();
                return Err(match f {
                    Some(f @ (Failure::NonFinite(_) | Failure::Refused(_))) => {
                        self.failure_error(f, ncf)
                    }
                    _ => OdeError::StepSizeUnderflow {
                        t: self.t,
                        h: self.h,
                        order: self.q,
                        worst: self.worst(),
                    },
                });
            }
            first_attempt = false;
            self.predict();
            if lands_on_stop {
                if let Some(ts) = self.opts.t_stop {
                    self.t = ts;
                }
            }
            self.set_coeffs();
            if let Err(f) = self.nls(nflag) {
                self.restore(saved_t);
                ncf += 1;
                self.stats.newton_conv_failures += 1;
                self.etamax = 1.0;
                lands_on_stop = false;
                if fixed
                    || ncf >= self.opts.max_convergence_failures
                    || self.h.abs() <= self.opts.h_min * (1.0 + 1e-12)
                {
                    return Err(self.failure_error(&f, ncf));
                }
                last_failure = Some(f);
                self.eta = ETACF.max(self.opts.h_min / self.h.abs());
                self.rescale();
                nflag = NFlag::PrevConvFail;
                self.stald.clear();
                continue;
            }
            let dsm = self.acnrm * self.tq[2];
            if fixed || dsm <= 1.0 {
                break dsm;
            }
            // Error-test failure.
            nef += 1;
            self.stats.rejected_steps += 1;
            self.restore(saved_t);
            self.etamax = 1.0;
            lands_on_stop = false;
            self.stald.clear();
            if nef >= self.opts.max_error_test_failures {
                return Err(OdeError::ErrorTestFailures {
                    t: self.t,
                    h: self.h,
                    order: self.q,
                    worst: self.worst(),
                    failures: nef,
                });
            }
            nflag = NFlag::PrevErrFail;
            let lq = (self.q + 1) as f64;
            if nef <= MXNEF1 {
                let mut eta = 1.0 / ((BIAS2 * dsm).powf(1.0 / lq) + ADDON);
                eta = ETAMIN.max(eta.max(self.opts.h_min / self.h.abs()));
                if nef >= SMALL_NEF {
                    eta = eta.min(ETAMXF);
                }
                self.eta = eta;
                self.rescale();
                continue;
            }
            if self.q > 1 && self.opts.fixed_order.is_none() {
                self.eta = ETAMIN.max(self.opts.h_min / self.h.abs());
                self.adjust_order(-1);
                self.q -= 1;
                self.qwait = self.q + 1;
                self.rescale();
                continue;
            }
            // At order 1 (or a fixed order): reload the history from f.
            self.eta = ETAMIN.max(self.opts.h_min / self.h.abs());
            self.h *= self.eta;
            self.hprime = self.h;
            self.qwait = LONG_WAIT;
            self.nscon = 0;
            let y0 = self.zn[0].clone();
            if let Err(f) =
                Self::eval_rhs(&mut self.sys, &mut self.stats, self.t, &y0, &mut self.tempv)
            {
                return Err(self.failure_error(&f, ncf));
            }
            for j in 2..=self.q {
                self.zn[j].fill(0.0);
            }
            for i in 0..self.n {
                self.zn[1][i] = self.h * self.tempv[i];
            }
        };
        self.complete_step();
        if !fixed {
            self.prepare_next_step(dsm);
            self.stability_check();
        } else {
            self.hprime = self.h;
            self.qprime = self.q;
        }
        self.etamax = ETAMX2;
        self.set_ewt();
        Ok(())
    }

    fn complete_step(&mut self) {
        self.nst += 1;
        self.nscon += 1;
        self.hu = self.h;
        let q = self.q;
        for i in (2..=q).rev() {
            self.tau[i] = self.tau[i - 1];
        }
        if q == 1 && self.nst > 1 {
            self.tau[2] = self.tau[1];
        }
        self.tau[1] = self.h;
        for j in 0..=q {
            let lj = self.l[j];
            for (z, a) in self.zn[j].iter_mut().zip(&self.acor) {
                *z += lj * a;
            }
        }
        if self.opts.fixed_order.is_some() {
            self.qwait = LONG_WAIT;
        } else {
            self.qwait = self.qwait.saturating_sub(1);
            if self.qwait == 1 && q != self.qmax {
                let qmax = self.qmax;
                self.zn[qmax].copy_from_slice(&self.acor);
                self.saved_tq5 = self.tq[5];
            }
        }
        self.stats.steps += 1;
        self.stats.order_counts[q] += 1;
    }

    fn prepare_next_step(&mut self, dsm: f64) {
        let q = self.q;
        let lq = (q + 1) as f64;
        if self.etamax == 1.0 {
            self.qwait = self.qwait.max(2);
            self.qprime = q;
            self.hprime = self.h;
            self.eta = 1.0;
            return;
        }
        let etaq = 1.0 / ((BIAS2 * dsm).powf(1.0 / lq) + ADDON);
        if self.qwait != 0 || self.opts.fixed_order.is_some() {
            self.eta = etaq;
            self.qprime = q;
            self.set_eta();
            return;
        }
        self.qwait = 2;
        // Order q - 1 from z_q.
        let mut etaqm1 = 0.0;
        if q > 1 {
            let ddn = wrms(&self.zn[q], &self.ewt) * self.tq[1];
            etaqm1 = 1.0 / ((BIAS1 * ddn).powf(1.0 / q as f64) + ADDON);
        }
        // Order q + 1 from the change in the correction.
        let mut etaqp1 = 0.0;
        if q != self.qmax && self.saved_tq5 != 0.0 {
            let cquot = (self.tq[5] / self.saved_tq5) * (self.h / self.tau[2]).powf(lq);
            let qmax = self.qmax;
            for i in 0..self.n {
                self.tempv[i] = self.acor[i] - cquot * self.zn[qmax][i];
            }
            let dup = wrms(&self.tempv, &self.ewt) * self.tq[3];
            etaqp1 = 1.0 / ((BIAS3 * dup).powf(1.0 / (lq + 1.0)) + ADDON);
        }
        // cvChooseEta
        let etam = etaqm1.max(etaq).max(etaqp1);
        if etam < THRESH {
            self.eta = 1.0;
            self.qprime = q;
        } else if etam == etaq {
            self.eta = etaq;
            self.qprime = q;
        } else if etam == etaqm1 {
            self.eta = etaqm1;
            self.qprime = q - 1;
        } else {
            self.eta = etaqp1;
            self.qprime = q + 1;
            let qmax = self.qmax;
            self.zn[qmax].copy_from_slice(&self.acor);
        }
        self.set_eta();
    }

    fn set_eta(&mut self) {
        if self.eta < THRESH {
            self.eta = 1.0;
            self.hprime = self.h;
        } else {
            self.eta = self.eta.min(self.etamax);
            self.eta /= (self.h.abs() * self.eta / self.opts.h_max).max(1.0);
            self.hprime = self.h * self.eta;
            if self.qprime < self.q {
                self.nscon = 0;
            }
        }
    }

    /// Stability limit detection (see the module documentation). At orders `q >= 3` it keeps
    /// the last four vectors `z_q`; once `q + 5` steps have been taken at a constant step size and
    /// order, it fits the two-term recurrence `z_q(n+1) = a z_q(n) + b z_q(n-1)` (weighted least
    /// squares over all components and the last two steps). A mode `z_q(n) ~ Re(c R^n)` satisfies
    /// it with `a = 2 Re R`, `b = -|R|^2`. If the fit explains `z_q` (relative residual below
    /// `STALD_RESID`), the root is complex with a rotation above `STALD_MIN_ANGLE` per step (an
    /// oscillatory mode, which a smooth solution resolved by the step is not) and
    /// `|R|^2 > STALD_RRCUT` (it grows at a fixed step), the order is reduced by one.
    fn stability_check(&mut self) {
        let q = self.q;
        let n = self.n;
        if !self.opts.stability_limit_detection
            || self.opts.fixed_order.is_some()
            || q < 3
            || n == 0
        {
            self.stald.clear();
            return;
        }
        if self.nscon <= 1 {
            self.stald.clear();
        }
        self.stald.extend_from_slice(&self.zn[q]);
        if self.stald.len() > 4 * n {
            self.stald.drain(..self.stald.len() - 4 * n);
        }
        if self.qprime < q || self.nscon < q + 5 || self.stald.len() < 4 * n {
            return;
        }
        let z = |k: usize, i: usize| self.stald[k * n + i];
        // Normal equations for (a, b): rows (z(k+1), z(k)) -> z(k+2), k = 0, 1, weighted.
        let (mut s11, mut s12, mut s22, mut r1, mut r2, mut yy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..2 {
            for i in 0..n {
                let w = self.ewt[i];
                let (x1, x2, y) = (z(k + 1, i) * w, z(k, i) * w, z(k + 2, i) * w);
                s11 += x1 * x1;
                s12 += x1 * x2;
                s22 += x2 * x2;
                r1 += x1 * y;
                r2 += x2 * y;
                yy += y * y;
            }
        }
        let det = s11 * s22 - s12 * s12;
        if !(det > 1e-12 * s11 * s22) || yy == 0.0 {
            return;
        }
        let a = (r1 * s22 - r2 * s12) / det;
        let b = (s11 * r2 - s12 * r1) / det;
        // Residual of the fit: yy - (a r1 + b r2) for least squares.
        let res = (yy - a * r1 - b * r2).max(0.0);
        let rr = -b;
        if res > STALD_RESID * STALD_RESID * yy || rr <= STALD_RRCUT {
            return;
        }
        let cos = a / (2.0 * rr.sqrt());
        if cos.abs() >= 1.0 || cos.acos() < STALD_MIN_ANGLE {
            return;
        }
        self.qprime = q - 1;
        self.hprime = self.h;
        self.eta = 1.0;
        self.nscon = 0;
        self.stats.stability_order_reductions += 1;
        self.stald.clear();
    }

    /// Evaluates the Nordsieck polynomial of the last step at `t` in `[t() - h_last, t()]`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        if out.len() != self.n {
            return Err(OdeError::bad(format!(
                "output has {} components, the system {}",
                out.len(),
                self.n
            )));
        }
        let fuzz = 100.0 * UROUND * (self.t.abs() + self.hu.abs());
        let tlo = self.t - self.hu;
        if !(t >= tlo - fuzz && t <= self.t + fuzz) {
            return Err(OdeError::bad(format!(
                "t = {t} is outside the last step [{tlo}, {}]",
                self.t
            )));
        }
        if self.nst == 0 || !self.started {
            out.copy_from_slice(&self.zn[0]);
            return Ok(());
        }
        let s = (t - self.t) / self.h;
        out.copy_from_slice(&self.zn[self.q]);
        for j in (0..self.q).rev() {
            for (o, z) in out.iter_mut().zip(&self.zn[j]) {
                *o = *o * s + z;
            }
        }
        Ok(())
    }

    fn eval_events(&mut self, t: f64, out: &mut Vec<f64>) -> Result<(), OdeError> {
        let mut y = vec![0.0; self.n];
        if t == self.t {
            y.copy_from_slice(&self.zn[0]);
        } else {
            self.interpolate(t, &mut y)?;
        }
        self.stats.event_evals += 1;
        out.resize(self.g_prev.len(), 0.0);
        self.sys.events(t, &y, out);
        Ok(())
    }

    /// Locates the earliest sign change of the event functions in `(t_g, t]`, by the Illinois
    /// method on the interpolant. Returns `(index, t_right, g_at_t_right, rising)`.
    #[allow(clippy::type_complexity)]
    fn find_event(&mut self) -> Result<Option<(usize, f64, Vec<f64>, bool)>, OdeError> {
        let ne = self.g_prev.len();
        if ne == 0 || self.t <= self.t_g {
            return Ok(None);
        }
        let mut g_new = std::mem::take(&mut self.g_tmp);
        let tn = self.t;
        self.eval_events(tn, &mut g_new)?;
        let crossed = |gp: f64, gn: f64| (gp < 0.0 && gn >= 0.0) || (gp > 0.0 && gn <= 0.0);
        let mut best: Option<(usize, f64, Vec<f64>, bool)> = None;
        let tol = 4.0 * UROUND * (tn.abs() + self.hu.abs());
        for k in 0..ne {
            if !crossed(self.g_prev[k], g_new[k]) {
                continue;
            }
            let tmax = best.as_ref().map_or(tn, |b| b.1);
            let (mut ta, mut ga) = (self.t_g, self.g_prev[k]);
            let (mut tb, mut gb) = (tn, g_new[k]);
            let mut gbv = g_new.clone();
            let mut side = 0i32;
            let mut g = Vec::new();
            for _ in 0..200 {
                if tb - ta <= tol || gb == 0.0 {
                    break;
                }
                let mut tc = tb - gb * (tb - ta) / (gb - ga);
                if !(tc > ta && tc < tb) {
                    tc = 0.5 * (ta + tb);
                }
                // Keep away from the ends so the bracket shrinks.
                let margin = 0.5 * tol;
                tc = tc.clamp(ta + margin, tb - margin);
                self.eval_events(tc, &mut g)?;
                let gc = g[k];
                if crossed(ga, gc) {
                    tb = tc;
                    gb = gc;
                    gbv.clone_from(&g);
                    if side == -1 {
                        ga *= 0.5;
                    }
                    side = -1;
                } else {
                    ta = tc;
                    ga = gc;
                    if side == 1 {
                        gb *= 0.5;
                    }
                    side = 1;
                }
            }
            if tb <= tmax && best.as_ref().map_or(true, |b| tb < b.1) {
                best = Some((k, tb, gbv, self.g_prev[k] < 0.0));
            }
        }
        self.g_tmp = g_new;
        Ok(best)
    }

    /// Steps until `t() >= t_out` (or `t_stop`) and returns the interpolated solution at `t_out`
    /// (at `t_stop` if that comes first), or the first event before it. Steps are never shortened
    /// for output times. After an event, the next call continues from it without reporting it
    /// again.
    pub fn advance_to(&mut self, t_out: f64) -> Result<Advance, OdeError> {
        if !t_out.is_finite() {
            return Err(OdeError::bad("t_out is not finite"));
        }
        let t_floor = if self.nst > 0 {
            (self.t - self.hu).max(self.t_g)
        } else {
            self.t
        };
        if t_out < t_floor {
            return Err(OdeError::bad(format!(
                "t_out = {t_out} is behind the solution (t = {}); integration goes forward only",
                t_floor
            )));
        }
        self.ensure_started(Some(t_out))?;
        if !self.g_prev.is_empty() {
            if !self.events_initialized {
                let mut g = Vec::new();
                let t = self.t;
                self.eval_events(t, &mut g)?;
                self.g_prev = g;
                self.t_g = t;
                self.events_initialized = true;
            } else if self.nst > 0 && self.t_g < self.t - self.hu {
                // Steps taken by step(): restart the search at the beginning of the last step.
                let t = self.t - self.hu;
                let mut g = Vec::new();
                self.eval_events(t, &mut g)?;
                self.g_prev = g;
                self.t_g = t;
            }
        }
        let t_end = self.opts.t_stop.map_or(t_out, |ts| ts.min(t_out));
        loop {
            if let Some((index, t, g, rising)) = self.find_event()? {
                if t <= t_end {
                    self.g_prev = g;
                    self.t_g = t;
                    let mut y = vec![0.0; self.n];
                    self.interpolate(t, &mut y)?;
                    return Ok(Advance::Event {
                        index,
                        t,
                        y,
                        rising,
                    });
                }
                let mut y = vec![0.0; self.n];
                self.interpolate(t_end, &mut y)?;
                return Ok(Advance::Reached { t: t_end, y });
            } else if !self.g_prev.is_empty() && self.t > self.t_g {
                let g = self.g_tmp.clone();
                self.g_prev = g;
                self.t_g = self.t;
            }
            if self.t >= t_end {
                let mut y = vec![0.0; self.n];
                self.interpolate(t_end, &mut y)?;
                return Ok(Advance::Reached { t: t_end, y });
            }
            self.step_inner()?;
        }
    }

    /// The full internal state (see [`BdfSnapshot`]).
    pub fn snapshot(&self) -> BdfSnapshot {
        let s = &self.stats;
        let mut stats = vec![
            s.steps,
            s.rejected_steps,
            s.rhs_calls,
            s.rhs_calls_jacobian,
            s.jac_evals,
            s.factorizations,
            s.newton_iters,
            s.newton_conv_failures,
        ];
        stats.extend_from_slice(&s.order_counts);
        stats.extend_from_slice(&[
            s.stability_order_reductions,
            s.event_evals,
            s.jacobian_colors,
        ]);
        BdfSnapshot {
            n: self.n,
            qmax: self.qmax,
            t: self.t,
            h: self.h,
            hprime: self.hprime,
            hu: self.hu,
            eta: self.eta,
            etamax: self.etamax,
            q: self.q,
            qprime: self.qprime,
            qwait: self.qwait,
            zn: self.zn.concat(),
            tau: self.tau.clone(),
            tq: self.tq.to_vec(),
            l: self.l.clone(),
            saved_tq5: self.saved_tq5,
            gamma: self.gamma,
            gammap: self.gammap,
            gamrat: self.gamrat,
            rl1: self.rl1,
            crate_: self.crate_,
            acnrm: self.acnrm,
            nst: self.nst,
            nscon: self.nscon,
            nstlp: self.nstlp,
            nstlj: self.nstlj,
            jac: self.jac.clone(),
            jac_valid: self.jac_valid,
            factored: self.factored,
            ewt: self.ewt.clone(),
            acor: self.acor.clone(),
            started: self.started,
            stald: self.stald.clone(),
            t_g: self.t_g,
            g_prev: self.g_prev.clone(),
            events_initialized: self.events_initialized,
            stats,
        }
    }

    /// Rebuilds an integrator from a [`BdfSnapshot`]; with the same `options` (and system) it
    /// continues exactly as the run the snapshot was taken from.
    pub fn from_snapshot(
        system: S,
        snap: BdfSnapshot,
        options: BdfOptions,
    ) -> Result<Self, OdeError> {
        let n = snap.n;
        if system.len() != n {
            return Err(OdeError::bad("snapshot and system sizes differ"));
        }
        let qmax = options.fixed_order.unwrap_or(options.max_order);
        if snap.qmax != qmax
            || snap.zn.len() != (qmax + 1) * n
            || snap.tau.len() != qmax + 2
            || snap.l.len() != qmax + 1
            || snap.tq.len() != 6
            || snap.stats.len() != 17
        {
            return Err(OdeError::bad(
                "snapshot does not match the options (max_order / fixed_order) or is corrupt",
            ));
        }
        let y0 = &snap.zn[..n];
        let mut b = Self::new(system, snap.t, y0, options)?;
        if snap.jac.len() != b.jac.len()
            || snap.g_prev.len() != b.g_prev.len()
            || snap.ewt.len() != n
            || snap.acor.len() != n
        {
            return Err(OdeError::bad(
                "snapshot does not match the system (Jacobian pattern or events)",
            ));
        }
        for (j, z) in b.zn.iter_mut().enumerate() {
            z.copy_from_slice(&snap.zn[j * n..(j + 1) * n]);
        }
        b.h = snap.h;
        b.hprime = snap.hprime;
        b.hu = snap.hu;
        b.eta = snap.eta;
        b.etamax = snap.etamax;
        b.q = snap.q;
        b.qprime = snap.qprime;
        b.qwait = snap.qwait;
        b.tau = snap.tau;
        b.tq.copy_from_slice(&snap.tq);
        b.l = snap.l;
        b.saved_tq5 = snap.saved_tq5;
        b.gamma = snap.gamma;
        b.gammap = snap.gammap;
        b.gamrat = snap.gamrat;
        b.rl1 = snap.rl1;
        b.crate_ = snap.crate_;
        b.acnrm = snap.acnrm;
        b.nst = snap.nst;
        b.nscon = snap.nscon;
        b.nstlp = snap.nstlp;
        b.nstlj = snap.nstlj;
        b.jac = snap.jac;
        b.jac_valid = snap.jac_valid;
        b.ewt = snap.ewt;
        b.acor = snap.acor;
        b.started = snap.started;
        b.stald = snap.stald;
        b.t_g = snap.t_g;
        b.g_prev = snap.g_prev;
        b.events_initialized = snap.events_initialized;
        let s = &snap.stats;
        b.stats = Stats {
            steps: s[0],
            rejected_steps: s[1],
            rhs_calls: s[2],
            rhs_calls_jacobian: s[3],
            jac_evals: s[4],
            factorizations: s[5],
            newton_iters: s[6],
            newton_conv_failures: s[7],
            order_counts: [s[8], s[9], s[10], s[11], s[12], s[13]],
            stability_order_reductions: s[14],
            event_evals: s[15],
            jacobian_colors: s[16],
        };
        if snap.factored {
            let m = b.matrix.as_mut().ok_or_else(|| {
                OdeError::bad(
                    "snapshot has a factorisation but the options use fixed-point iteration",
                )
            })?;
            m.factor(b.gammap, &b.jac).map_err(OdeError::bad)?;
            b.factored = true;
        }
        Ok(b)
    }
}
