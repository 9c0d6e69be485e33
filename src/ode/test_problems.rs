//! Problems of the stiff test set (Test Set for IVP Solvers, Bari, formerly Hairer's Geneva test
//! set; Hairer and Wanner, *Solving ODEs II*, Sect. IV.10), with their reference solutions at
//! `t_end` (computed there by RADAU at tolerances near `1e-18`), for tests, examples and
//! benchmarks.
//!
//! Jacobians: ROBER, HIRES and E5 provide analytic ones; VDPOL, OREGO and POLLU rely on finite
//! differences (POLLU with its sparsity pattern, so the columns are grouped).

use super::{OdeSystem, RhsError};
use crate::sparse::SparsityPattern;

/// One of the test-set problems.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StiffProblem {
    /// Robertson's chemical kinetics (rober.f), 3 equations, `t_end = 1e11`.
    Rober,
    /// Van der Pol oscillator with `ε = 1e-6` (vdpol.f), `t_end = 2`.
    Vdpol,
    /// High Irradiance RESponse, plant physiology (hires.f), 8 equations, `t_end = 321.8122`.
    Hires,
    /// Oregonator (orego.f), 3 equations, `t_end = 360`.
    Orego,
    /// Chemical pyrolysis E5 of the stiff DETEST set (e5.f), 4 equations, `t_end = 1e13`.
    E5,
    /// Air pollution model of Verwer (1994) (pollu.f), 20 species, 25 reactions, `t_end = 60`.
    Pollu,
}

impl StiffProblem {
    /// All six problems.
    pub const ALL: [StiffProblem; 6] = [
        StiffProblem::Rober,
        StiffProblem::Vdpol,
        StiffProblem::Hires,
        StiffProblem::Orego,
        StiffProblem::E5,
        StiffProblem::Pollu,
    ];

    /// The problem's name in the test set.
    pub fn name(self) -> &'static str {
        match self {
            StiffProblem::Rober => "ROBER",
            StiffProblem::Vdpol => "VDPOL",
            StiffProblem::Hires => "HIRES",
            StiffProblem::Orego => "OREGO",
            StiffProblem::E5 => "E5",
            StiffProblem::Pollu => "POLLU",
        }
    }

    /// The system.
    pub fn system(self) -> Box<dyn OdeSystem> {
        match self {
            StiffProblem::Rober => Box::new(Rober),
            StiffProblem::Vdpol => Box::new(Vdpol { eps: 1e-6 }),
            StiffProblem::Hires => Box::new(Hires),
            StiffProblem::Orego => Box::new(Orego),
            StiffProblem::E5 => Box::new(E5),
            StiffProblem::Pollu => Box::new(Pollu),
        }
    }

    /// Initial values at `t = 0`.
    pub fn y0(self) -> Vec<f64> {
        match self {
            StiffProblem::Rober => vec![1.0, 0.0, 0.0],
            StiffProblem::Vdpol => vec![2.0, 0.0],
            StiffProblem::Hires => vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057],
            StiffProblem::Orego => vec![1.0, 2.0, 3.0],
            StiffProblem::E5 => vec![1.76e-3, 0.0, 0.0, 0.0],
            StiffProblem::Pollu => {
                let mut y = vec![0.0; 20];
                y[1] = 0.2;
                y[3] = 0.04;
                y[6] = 0.1;
                y[7] = 0.3;
                y[8] = 0.01;
                y[16] = 0.007;
                y
            }
        }
    }

    /// End of the integration interval.
    pub fn t_end(self) -> f64 {
        match self {
            StiffProblem::Rober => 1e11,
            StiffProblem::Vdpol => 2.0,
            StiffProblem::Hires => 321.8122,
            StiffProblem::Orego => 360.0,
            StiffProblem::E5 => 1e13,
            StiffProblem::Pollu => 60.0,
        }
    }

    /// The absolute tolerance to use with relative tolerance `rtol`, as in the test set's
    /// experiments: `1e-4 rtol` for ROBER and HIRES, `1.7e-24` for E5, `rtol` otherwise.
    pub fn atol(self, rtol: f64) -> f64 {
        match self {
            StiffProblem::Rober | StiffProblem::Hires => 1e-4 * rtol,
            StiffProblem::E5 => 1.7e-24,
            _ => rtol,
        }
    }

    /// The reference solution at [`Self::t_end`] (the published digits, verbatim).
    #[allow(clippy::excessive_precision)]
    pub fn reference(self) -> Vec<f64> {
        match self {
            StiffProblem::Rober => vec![
                0.2083340149701255e-07,
                0.8333360770334713e-13,
                0.9999999791665050e+00,
            ],
            StiffProblem::Vdpol => vec![0.1706167732170483e+01, -0.8928097010247975e+00],
            StiffProblem::Hires => vec![
                0.7371312573325668e-03,
                0.1442485726316185e-03,
                0.5888729740967575e-04,
                0.1175651343283149e-02,
                0.2386356198831331e-02,
                0.6238968252742796e-02,
                0.2849998395185769e-02,
                0.2850001604814231e-02,
            ],
            StiffProblem::Orego => vec![
                0.1000814870318523e+01,
                0.1228178521549917e+04,
                0.1320554942846706e+03,
            ],
            StiffProblem::E5 => vec![
                0.1152903278711829e-290,
                0.8867655517642120e-22,
                0.8854814626268838e-22,
                0.0,
            ],
            StiffProblem::Pollu => vec![
                0.5646255480022769e-01,
                0.1342484130422339e+00,
                0.4139734331099427e-08,
                0.5523140207484359e-02,
                0.2018977262302196e-06,
                0.1464541863493966e-06,
                0.7784249118997964e-01,
                0.3245075353396018e+00,
                0.7494013383880406e-02,
                0.1622293157301561e-07,
                0.1135863833257075e-07,
                0.2230505975721359e-02,
                0.2087162882798630e-03,
                0.1396921016840158e-04,
                0.8964884856898295e-02,
                0.4352846369330103e-17,
                0.6899219696263405e-02,
                0.1007803037365946e-03,
                0.1772146513969984e-05,
                0.5682943292316392e-04,
            ],
        }
    }

    /// Significant correct digits of the worst component, `scd = -log10 max_i |y_i - ref_i| /
    /// |ref_i|`, over the components with a non-zero reference.
    pub fn scd(self, y: &[f64]) -> f64 {
        let r = self.reference();
        let e = y
            .iter()
            .zip(&r)
            .filter(|(_, r)| **r != 0.0)
            .map(|(y, r)| ((y - r) / r).abs())
            .fold(0.0, f64::max);
        -e.log10()
    }

    /// Mixed error significant correct digits, `mescd = -log10 max_i |y_i - ref_i| /
    /// (atol/rtol + |ref_i|)` with the problem's `atol(rtol)`.
    pub fn mescd(self, y: &[f64], rtol: f64) -> f64 {
        let r = self.reference();
        let ratio = self.atol(rtol) / rtol;
        let e = y
            .iter()
            .zip(&r)
            .map(|(y, r)| (y - r).abs() / (ratio + r.abs()))
            .fold(0.0, f64::max);
        -e.log10()
    }
}

impl<T: OdeSystem + ?Sized> OdeSystem for Box<T> {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        (**self).rhs(t, y, dydt)
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        (**self).jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        (**self).jacobian(t, y, values)
    }
    fn num_events(&self) -> usize {
        (**self).num_events()
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        (**self).events(t, y, g)
    }
}

/// ROBER: `y1' = -0.04 y1 + 1e4 y2 y3`, `y2' = 0.04 y1 - 1e4 y2 y3 - 3e7 y2^2`, `y3' = 3e7 y2^2`.
/// Analytic (dense) Jacobian.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rober;

impl OdeSystem for Rober {
    fn len(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        f[2] = 3e7 * y[1] * y[1];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.copy_from_slice(&[
            -0.04,
            1e4 * y[2],
            1e4 * y[1],
            0.04,
            -1e4 * y[2] - 6e7 * y[1],
            -1e4 * y[1],
            0.0,
            6e7 * y[1],
            0.0,
        ]);
        Ok(true)
    }
}

/// VDPOL: `y1' = y2`, `y2' = ((1 - y1^2) y2 - y1) / ε`. Finite-difference Jacobian.
#[derive(Clone, Copy, Debug)]
pub struct Vdpol {
    /// The stiffness parameter ε (1e-6 in the test set).
    pub eps: f64,
}

impl OdeSystem for Vdpol {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[1];
        f[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps;
        Ok(())
    }
}

/// HIRES (Schäfer 1975), 8 linear and bilinear reaction equations. Analytic (dense) Jacobian.
#[derive(Clone, Copy, Debug, Default)]
pub struct Hires;

impl OdeSystem for Hires {
    fn len(&self) -> usize {
        8
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
        f[1] = 1.71 * y[0] - 8.75 * y[1];
        f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
        f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
        f[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
        f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
        f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
        f[7] = -f[6];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        j.fill(0.0);
        let mut set = |r: usize, c: usize, v: f64| j[r * 8 + c] = v;
        set(0, 0, -1.71);
        set(0, 1, 0.43);
        set(0, 2, 8.32);
        set(1, 0, 1.71);
        set(1, 1, -8.75);
        set(2, 2, -10.03);
        set(2, 3, 0.43);
        set(2, 4, 0.035);
        set(3, 1, 8.32);
        set(3, 2, 1.71);
        set(3, 3, -1.12);
        set(4, 4, -1.745);
        set(4, 5, 0.43);
        set(4, 6, 0.43);
        set(5, 3, 0.69);
        set(5, 4, 1.71);
        set(5, 5, -0.43 - 280.0 * y[7]);
        set(5, 6, 0.69);
        set(5, 7, -280.0 * y[5]);
        set(6, 5, 280.0 * y[7]);
        set(6, 6, -1.81);
        set(6, 7, 280.0 * y[5]);
        set(7, 5, -280.0 * y[7]);
        set(7, 6, 1.81);
        set(7, 7, -280.0 * y[5]);
        Ok(true)
    }
}

/// OREGO (Field and Noyes 1974): `y1' = 77.27 (y2 + y1 (1 - 8.375e-6 y1 - y2))`,
/// `y2' = (y3 - (1 + y1) y2) / 77.27`, `y3' = 0.161 (y1 - y3)`. Finite-difference Jacobian.
#[derive(Clone, Copy, Debug, Default)]
pub struct Orego;

impl OdeSystem for Orego {
    fn len(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = 77.27 * (y[1] + y[0] * (1.0 - 8.375e-6 * y[0] - y[1]));
        f[1] = (y[2] - (1.0 + y[0]) * y[1]) / 77.27;
        f[2] = 0.161 * (y[0] - y[2]);
        Ok(())
    }
}

/// E5: `y1' = -A y1 - B y1 y3`, `y2' = A y1 - MC y2 y3`, `y4' = B y1 y3 - C y4`,
/// `y3' = y2' - y4'` with `A = 7.89e-10`, `B = 1.1e7`, `MC = 1.13e9`, `C = 1.13e3`.
/// Analytic (dense) Jacobian.
#[derive(Clone, Copy, Debug, Default)]
pub struct E5;

impl OdeSystem for E5 {
    fn len(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let prod1 = 7.89e-10 * y[0];
        let prod2 = 1.1e7 * y[0] * y[2];
        let prod3 = 1.13e9 * y[1] * y[2];
        let prod4 = 1.13e3 * y[3];
        f[0] = -prod1 - prod2;
        f[1] = prod1 - prod3;
        f[3] = prod2 - prod4;
        f[2] = f[1] - f[3];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<bool, RhsError> {
        let (a, b, cm, c) = (7.89e-10, 1.1e7, 1.13e9, 1.13e3);
        j.copy_from_slice(&[
            -a - b * y[2],
            0.0,
            -b * y[0],
            0.0,
            a,
            -cm * y[2],
            -cm * y[1],
            0.0,
            a - b * y[2],
            -cm * y[2],
            -b * y[0] - cm * y[1],
            c,
            b * y[2],
            0.0,
            b * y[0],
            -c,
        ]);
        Ok(true)
    }
}

/// POLLU rate constants `k1..k25`.
const POLLU_K: [f64; 25] = [
    0.35, 26.6, 1.23e4, 8.6e-4, 8.2e-4, 1.5e4, 1.3e-4, 2.4e4, 1.65e4, 9.0e3, 0.022, 1.2e4, 1.88,
    1.63e4, 4.8e6, 3.5e-4, 0.0175, 1.0e8, 4.44e11, 1.24e3, 2.1, 5.78, 0.0474, 1.78e3, 3.12,
];

/// POLLU reactants of each reaction (0-based species).
const POLLU_REACTANTS: [&[usize]; 25] = [
    &[0],
    &[1, 3],
    &[4, 1],
    &[6],
    &[6],
    &[6, 5],
    &[8],
    &[8, 5],
    &[10, 1],
    &[10, 0],
    &[12],
    &[9, 1],
    &[13],
    &[0, 5],
    &[2],
    &[3],
    &[3],
    &[15],
    &[15],
    &[16, 5],
    &[18],
    &[18],
    &[0, 3],
    &[18, 0],
    &[19],
];

/// POLLU production/consumption: for each species, (reaction, stoichiometric coefficient).
const POLLU_EQ: [&[(usize, f64)]; 20] = [
    &[
        (0, -1.),
        (9, -1.),
        (13, -1.),
        (22, -1.),
        (23, -1.),
        (1, 1.),
        (2, 1.),
        (8, 1.),
        (10, 1.),
        (11, 1.),
        (21, 1.),
        (24, 1.),
    ],
    &[(1, -1.), (2, -1.), (8, -1.), (11, -1.), (0, 1.), (20, 1.)],
    &[(14, -1.), (0, 1.), (16, 1.), (18, 1.), (21, 1.)],
    &[(1, -1.), (15, -1.), (16, -1.), (22, -1.), (14, 1.)],
    &[(2, -1.), (3, 2.), (5, 1.), (6, 1.), (12, 1.), (19, 1.)],
    &[(5, -1.), (7, -1.), (13, -1.), (19, -1.), (2, 1.), (17, 2.)],
    &[(3, -1.), (4, -1.), (5, -1.), (12, 1.)],
    &[(3, 1.), (4, 1.), (5, 1.), (6, 1.)],
    &[(6, -1.), (7, -1.)],
    &[(11, -1.), (6, 1.), (8, 1.)],
    &[(8, -1.), (9, -1.), (7, 1.), (10, 1.)],
    &[(8, 1.)],
    &[(10, -1.), (9, 1.)],
    &[(12, -1.), (11, 1.)],
    &[(13, 1.)],
    &[(17, -1.), (18, -1.), (15, 1.)],
    &[(19, -1.)],
    &[(19, 1.)],
    &[(20, -1.), (21, -1.), (23, -1.), (22, 1.), (24, 1.)],
    &[(24, -1.), (23, 1.)],
];

/// POLLU (Verwer 1994): 20 species, 25 reactions with mass-action rates
/// `r_k = k_k prod(reactants)`. Provides its sparsity pattern; the Jacobian is left to finite
/// differences with column grouping.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pollu;

impl OdeSystem for Pollu {
    fn len(&self) -> usize {
        20
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let mut r = [0.0; 25];
        for (k, rk) in r.iter_mut().enumerate() {
            *rk = POLLU_REACTANTS[k].iter().fold(POLLU_K[k], |a, &s| a * y[s]);
        }
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = POLLU_EQ[i].iter().map(|&(k, c)| c * r[k]).sum();
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        let rows = (0..20).map(|i| {
            POLLU_EQ[i]
                .iter()
                .flat_map(|&(k, _)| POLLU_REACTANTS[k].iter().copied())
                .collect::<Vec<_>>()
        });
        SparsityPattern::from_rows(20, rows)
    }
}

/// The 1D Brusselator reaction-diffusion system (Hairer and Wanner, *Solving ODEs II*,
/// Sect. IV.1, Eq. 1.6'): on `N` interior points `x_i = i/(N+1)`,
///
/// `u_i' = A + u_i^2 v_i - (B+1) u_i + α (N+1)^2 (u_{i-1} - 2 u_i + u_{i+1})`,
/// `v_i' = B u_i - u_i^2 v_i + α (N+1)^2 (v_{i-1} - 2 v_i + v_{i+1})`,
///
/// with Dirichlet ends `u_0 = u_{N+1} = 1`, `v_0 = v_{N+1} = 3`, unknowns interleaved
/// `(u_1, v_1, u_2, v_2, ...)` so that the Jacobian is banded with `kl = ku = 2`.
/// Standard data: `α = 1/50`, `A = 1`, `B = 3`, `u(x, 0) = 1 + sin(2πx)`, `v(x, 0) = 3`,
/// `t ∈ [0, 10]`. No analytic Jacobian: finite differences with 5 colours.
#[derive(Clone, Copy, Debug)]
pub struct Brusselator1D {
    /// Number of interior grid points (`2N` unknowns).
    pub n: usize,
    /// Diffusion coefficient α.
    pub alpha: f64,
    /// Feed rate A.
    pub a: f64,
    /// Rate B.
    pub b: f64,
}

impl Brusselator1D {
    /// The standard problem with `n` interior points.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            alpha: 1.0 / 50.0,
            a: 1.0,
            b: 3.0,
        }
    }
    /// The initial state `u = 1 + sin(2π x_i)`, `v = 3`, interleaved.
    pub fn initial_state(&self) -> Vec<f64> {
        let h = 1.0 / (self.n + 1) as f64;
        (0..self.n)
            .flat_map(|i| {
                let x = (i + 1) as f64 * h;
                [1.0 + (2.0 * std::f64::consts::PI * x).sin(), 3.0]
            })
            .collect()
    }
}

impl OdeSystem for Brusselator1D {
    fn len(&self) -> usize {
        2 * self.n
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let n = self.n;
        let c = self.alpha * ((n + 1) * (n + 1)) as f64;
        for i in 0..n {
            let (u, v) = (y[2 * i], y[2 * i + 1]);
            let (ul, vl) = if i > 0 {
                (y[2 * i - 2], y[2 * i - 1])
            } else {
                (1.0, 3.0)
            };
            let (ur, vr) = if i + 1 < n {
                (y[2 * i + 2], y[2 * i + 3])
            } else {
                (1.0, 3.0)
            };
            let uuv = u * u * v;
            f[2 * i] = self.a + uuv - (self.b + 1.0) * u + c * (ul - 2.0 * u + ur);
            f[2 * i + 1] = self.b * u - uuv + c * (vl - 2.0 * v + vr);
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        let m = 2 * self.n;
        let rows = (0..m).map(|r| {
            let mut cols = vec![r, r ^ 1];
            if r >= 2 {
                cols.push(r - 2);
            }
            if r + 2 < m {
                cols.push(r + 2);
            }
            cols
        });
        SparsityPattern::from_rows(m, rows)
    }
}
