//! The problems of the work-precision race, each an msph [`OdeSystem`] with an analytic
//! Jacobian (and its sparsity pattern where the system is sparse), so that msph and diffsol get
//! the same Jacobian information:
//!
//! * ROBER, VDPOL (`ε = 1e-6`) and HIRES of the stiff test set, dense, scored against the test
//!   set's published reference solutions;
//! * the 1D Brusselator (`msph::ode::test_problems::Brusselator1D`, banded, `kl = ku = 2`);
//! * a 2D Brusselator reaction-diffusion system on a scattered (random) cloud, discretised with
//!   msph's order-2 Laplacian with the boundary values held (two species per particle,
//!   interleaved);
//! * the heat equation `θ_t = Δθ` on a jittered cube with Dirichlet walls, msph's order-2
//!   Laplacian.
//!
//! The PDE systems are scored against a tight-tolerance Radau IIA run of the same semi-discrete
//! system (computed by the race program).

use msph::boundary::{BoundaryCloud, Dirichlet};
use msph::ode::test_problems::{Brusselator1D, Hires, Rober, StiffProblem};
use msph::ode::{OdeSystem, RhsError};
use msph::prelude::{kernel_by_name, Derivative, OperatorBuilder};
use msph::sparse::{CsrMatrix, SparsityPattern};
use msph::validation::{CloudKind, Scatter};
use std::f64::consts::PI;
use std::sync::Arc;

/// VDPOL with its analytic Jacobian: `y1' = y2`, `y2' = ((1 - y1^2) y2 - y1) / ε`.
#[derive(Clone, Copy, Debug)]
pub struct VdpolJ {
    /// The stiffness parameter.
    pub eps: f64,
}

impl OdeSystem for VdpolJ {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[1];
        f[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps;
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.copy_from_slice(&[
            0.0,
            1.0,
            (-2.0 * y[0] * y[1] - 1.0) / self.eps,
            (1.0 - y[0] * y[0]) / self.eps,
        ]);
        Ok(true)
    }
}

/// The 1D Brusselator of `msph::ode::test_problems` with its analytic Jacobian on its pattern.
pub struct Bruss1dJ {
    sys: Brusselator1D,
    pattern: SparsityPattern,
}

impl Bruss1dJ {
    /// `n` interior points (`2n` unknowns).
    pub fn new(n: usize) -> Self {
        let sys = Brusselator1D::new(n);
        let pattern = sys
            .jacobian_pattern()
            .expect("the Brusselator has a pattern");
        Self { sys, pattern }
    }
    /// The initial state.
    pub fn initial_state(&self) -> Vec<f64> {
        self.sys.initial_state()
    }
}

impl OdeSystem for Bruss1dJ {
    fn len(&self) -> usize {
        self.sys.len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        self.sys.rhs(t, y, f)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.pattern.clone())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        let s = &self.sys;
        let c = s.alpha * ((s.n + 1) * (s.n + 1)) as f64;
        let p = &self.pattern;
        let mut set = |r: usize, col: usize, v: f64| j[p.find(r, col).expect("in the pattern")] = v;
        for i in 0..s.n {
            let (u, v) = (y[2 * i], y[2 * i + 1]);
            let (ru, rv) = (2 * i, 2 * i + 1);
            set(ru, ru, 2.0 * u * v - (s.b + 1.0) - 2.0 * c);
            set(ru, rv, u * u);
            set(rv, ru, s.b - 2.0 * u * v);
            set(rv, rv, -u * u - 2.0 * c);
            if i > 0 {
                set(ru, ru - 2, c);
                set(rv, rv - 2, c);
            }
            if i + 1 < s.n {
                set(ru, ru + 2, c);
                set(rv, rv + 2, c);
            }
        }
        Ok(true)
    }
}

/// The 2D Brusselator `u_t = α Δu + A + u²v - (B + 1) u`, `v_t = α Δv + B u - u²v` on the
/// interior particles of a cloud, `u = A`, `v = B / A` held on the boundary, written for the
/// deviations `p = u - A`, `q = v - B/A` (zero on the boundary) with the Laplacian `L_II` of
/// the interior: `p' = α L_II p + R_u`, `q' = α L_II q + R_v`. Unknowns `(p_i, q_i)`
/// interleaved; the Jacobian pattern is that of `L_II` on each species plus the 2x2 reaction
/// block of each particle.
pub struct Bruss2d {
    lap: Arc<CsrMatrix>,
    pattern: Arc<SparsityPattern>,
    /// `α L_II` at each Jacobian position (zero in the reaction-only slots).
    diffusion: Arc<Vec<f64>>,
    /// Positions of `(uu, uv, vu, vv)` of each particle's block.
    block: Arc<Vec<[usize; 4]>>,
    alpha: f64,
    a: f64,
    b: f64,
    scratch: Vec<f64>,
}

impl Bruss2d {
    /// The system with `L_II = lap`, diffusion `alpha`, `A = 1`, `B = 3.4`.
    pub fn new(lap: CsrMatrix, alpha: f64) -> Self {
        let m = lap.nrows();
        let mut rows = Vec::with_capacity(2 * m);
        for i in 0..m {
            let (cols, _) = lap.row(i);
            for s in 0..2 {
                let mut r: Vec<usize> = cols.iter().map(|&j| 2 * j + s).collect();
                r.push(2 * i);
                r.push(2 * i + 1);
                rows.push(r);
            }
        }
        let pattern = SparsityPattern::from_rows(2 * m, rows).expect("valid rows");
        let mut diffusion = vec![0.0; pattern.nnz()];
        let mut block = Vec::with_capacity(m);
        for i in 0..m {
            let (cols, vals) = lap.row(i);
            for s in 0..2 {
                for (&j, &v) in cols.iter().zip(vals) {
                    diffusion[pattern.find(2 * i + s, 2 * j + s).expect("in the pattern")] +=
                        alpha * v;
                }
            }
            let f = |r, c| pattern.find(r, c).expect("in the pattern");
            block.push([
                f(2 * i, 2 * i),
                f(2 * i, 2 * i + 1),
                f(2 * i + 1, 2 * i),
                f(2 * i + 1, 2 * i + 1),
            ]);
        }
        Self {
            lap: Arc::new(lap),
            pattern: Arc::new(pattern),
            diffusion: Arc::new(diffusion),
            block: Arc::new(block),
            alpha,
            a: 1.0,
            b: 3.4,
            scratch: vec![0.0; 2 * m],
        }
    }

    /// A copy sharing the matrices (fresh scratch).
    pub fn share(&self) -> Self {
        Self {
            lap: self.lap.clone(),
            pattern: self.pattern.clone(),
            diffusion: self.diffusion.clone(),
            block: self.block.clone(),
            alpha: self.alpha,
            a: self.a,
            b: self.b,
            scratch: vec![0.0; self.scratch.len()],
        }
    }
}

impl OdeSystem for Bruss2d {
    fn len(&self) -> usize {
        2 * self.lap.nrows()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let m = self.lap.nrows();
        let (p, q) = self.scratch.split_at_mut(m);
        for i in 0..m {
            p[i] = y[2 * i];
            q[i] = y[2 * i + 1];
        }
        let (a, b, al) = (self.a, self.b, self.alpha);
        for i in 0..m {
            let (cols, vals) = self.lap.row(i);
            let (mut lp, mut lq) = (0.0, 0.0);
            for (&j, &v) in cols.iter().zip(vals) {
                lp += v * p[j];
                lq += v * q[j];
            }
            let (u, w) = (a + p[i], b / a + q[i]);
            let uuw = u * u * w;
            f[2 * i] = al * lp + a + uuw - (b + 1.0) * u;
            f[2 * i + 1] = al * lq + b * u - uuw;
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some((*self.pattern).clone())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.copy_from_slice(&self.diffusion);
        let (a, b) = (self.a, self.b);
        for (i, k) in self.block.iter().enumerate() {
            let (u, w) = (a + y[2 * i], b / a + y[2 * i + 1]);
            j[k[0]] += 2.0 * u * w - (b + 1.0);
            j[k[1]] += u * u;
            j[k[2]] += b - 2.0 * u * w;
            j[k[3]] -= u * u;
        }
        Ok(true)
    }
}

/// `y' = A y` with a constant sparse `A` (the heat equation with its boundary eliminated).
pub struct Linear {
    a: Arc<CsrMatrix>,
}

impl OdeSystem for Linear {
    fn len(&self) -> usize {
        self.a.nrows()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        self.a.mul_vec_into(y, f);
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.a.pattern().clone())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.copy_from_slice(self.a.values());
        Ok(true)
    }
}

/// A problem of the race: how to make its system, its initial state, end time, tolerances and
/// reference.
pub struct Case {
    /// Short name.
    pub name: String,
    /// Unknowns.
    pub n: usize,
    /// Initial state at `t = 0`.
    pub y0: Vec<f64>,
    /// End time.
    pub t_end: f64,
    /// The test set problem (its `atol(rtol)` and reference), or `None` for `atol = rtol` and a
    /// computed reference.
    pub stiff: Option<StiffProblem>,
    /// Whether the system is dense (no pattern).
    pub dense: bool,
    make: Box<dyn Fn() -> Box<dyn OdeSystem>>,
}

impl Case {
    /// A fresh system.
    pub fn system(&self) -> Box<dyn OdeSystem> {
        (self.make)()
    }
    /// The absolute tolerance at `rtol`.
    pub fn atol(&self, rtol: f64) -> f64 {
        self.stiff.map_or(rtol, |p| p.atol(rtol))
    }
    /// `mescd = -log10 max_i |y_i - ref_i| / (atol/rtol + |ref_i|)`.
    pub fn mescd(&self, y: &[f64], reference: &[f64], rtol: f64) -> f64 {
        let ratio = self.atol(rtol) / rtol;
        let e = y
            .iter()
            .zip(reference)
            .map(|(y, r)| (y - r).abs() / (ratio + r.abs()))
            .fold(0.0, f64::max);
        -e.log10()
    }
}

/// The three test set problems.
pub fn test_set_cases() -> Vec<Case> {
    vec![
        Case {
            name: "ROBER".into(),
            n: 3,
            y0: StiffProblem::Rober.y0(),
            t_end: StiffProblem::Rober.t_end(),
            stiff: Some(StiffProblem::Rober),
            dense: true,
            make: Box::new(|| Box::new(Rober)),
        },
        Case {
            name: "VDPOL".into(),
            n: 2,
            y0: StiffProblem::Vdpol.y0(),
            t_end: StiffProblem::Vdpol.t_end(),
            stiff: Some(StiffProblem::Vdpol),
            dense: true,
            make: Box::new(|| Box::new(VdpolJ { eps: 1e-6 })),
        },
        Case {
            name: "HIRES".into(),
            n: 8,
            y0: StiffProblem::Hires.y0(),
            t_end: StiffProblem::Hires.t_end(),
            stiff: Some(StiffProblem::Hires),
            dense: true,
            make: Box::new(|| Box::new(Hires)),
        },
    ]
}

/// The 1D Brusselator with `n` interior points on `t ∈ [0, 10]`.
pub fn bruss1d_case(n: usize) -> Case {
    Case {
        name: format!("BRUSS1D-{}", 2 * n),
        n: 2 * n,
        y0: Bruss1dJ::new(n).initial_state(),
        t_end: 10.0,
        stiff: None,
        dense: false,
        make: Box::new(move || Box::new(Bruss1dJ::new(n))),
    }
}

/// The order-2 Gaussian-kernel Laplacian of a boundary cloud, its boundary rows eliminated.
fn dirichlet_laplacian<const D: usize>(bc: &BoundaryCloud<D>) -> msph::Result<Dirichlet> {
    let kernel = kernel_by_name("gaussian").expect("a known kernel");
    let ops = OperatorBuilder::new(&bc.cloud, &kernel)
        .request(Derivative::Laplacian)
        .build()?;
    let lap = ops.matrix(Derivative::Laplacian)?;
    Dirichlet::on_boundary(&lap, &bc.flags)
}

/// The 2D Brusselator on `m` random interior points of the unit square (`2m` unknowns), order-2
/// Gaussian-kernel Laplacian, `α = 0.02`, `p(x, y, 0) = sin(πx) sin(πy)`, `q = 0`, `t ∈ [0, 1]`.
pub fn bruss2d_case(m: usize) -> msph::Result<Case> {
    let bc = BoundaryCloud::<2>::unit_box(Scatter::Random { seed: 12345 }, m)?;
    let d = dirichlet_laplacian(&bc)?;
    let p0: Vec<f64> = bc
        .positions()
        .iter()
        .map(|x| (PI * x[0]).sin() * (PI * x[1]).sin())
        .collect();
    let p0 = d.gather(&p0)?;
    let y0: Vec<f64> = p0.iter().flat_map(|&p| [p, 0.0]).collect();
    let sys = Bruss2d::new(d.matrix().clone(), 0.02);
    Ok(Case {
        name: format!("BRUSS2D-{}", y0.len()),
        n: y0.len(),
        y0,
        t_end: 1.0,
        stiff: None,
        dense: false,
        make: Box::new(move || Box::new(sys.share())),
    })
}

/// The heat equation on a jittered cube of `k^3` particles (amplitude 0.4), Dirichlet walls,
/// order-2 Gaussian-kernel Laplacian, `θ(x, 0) = sin(πx) sin(πy) sin(πz)`, `t ∈ [0, 0.05]`.
pub fn heat3d_case(k: usize) -> msph::Result<Case> {
    let kind = CloudKind::Jittered {
        amplitude: 0.4,
        seed: 12345,
    };
    let bc = BoundaryCloud::<3>::lattice(k, kind, 1.6)?;
    let d = dirichlet_laplacian(&bc)?;
    let th0: Vec<f64> = bc
        .positions()
        .iter()
        .map(|x| (PI * x[0]).sin() * (PI * x[1]).sin() * (PI * x[2]).sin())
        .collect();
    let y0 = d.gather(&th0)?;
    let a = Arc::new(d.matrix().clone());
    Ok(Case {
        name: format!("HEAT3D-{}", y0.len()),
        n: y0.len(),
        y0,
        t_end: 0.05,
        stiff: None,
        dense: false,
        make: Box::new(move || Box::new(Linear { a: a.clone() })),
    })
}
