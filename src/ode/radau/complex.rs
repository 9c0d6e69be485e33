//! The complex iteration matrix `(a + i b) I - J` of the Radau IIA simplified Newton iteration,
//! solved as the real `2n x 2n` system
//!
//! `[[a I - J, -b I], [b I, a I - J]] [u; v] = [r; s]`  for  `((a + i b) I - J)(u + i v) = r + i s`
//!
//! with real and imaginary parts interleaved (`x_{2k} = u_k`, `x_{2k+1} = v_k`), so that a
//! banded `J` of bandwidths `(kl, ku)` gives a banded matrix of bandwidths `(2 kl + 1, 2 ku + 1)`
//! and a sparse one keeps its structure. It is assembled as `a` times
//! `I - γ J2`, `γ = 1/a`, `J2 = [[J, b I], [-b I, J]]`, so the real [`IterationMatrix`] (dense,
//! banded) serves it unchanged. With the sparse solver the matrix is instead factorised in
//! complex arithmetic by faer's sparse LU (half the flops of the interleaved real form).

use crate::ode::linsolve::{
    bandwidths, iteration_pattern, BandedLu, IterationMatrix, SolveTimings, SparseLu,
};
use crate::ode::LinearSolverKind;
use crate::sparse::SparsityPattern;
use faer::c64;
use std::time::Instant;

/// `(a + i b) I - J` with its LU factors: in interleaved real form (dense and banded LU) or in
/// complex arithmetic (sparse LU).
#[derive(Clone, Debug)]
pub(super) enum ComplexMatrix {
    Interleaved(Box<Interleaved>),
    Native(Box<Native>),
    Banded(Box<NativeBanded>),
}

/// `(a + i b) I - J` as a complex banded matrix (the bandwidths of `J`), factorised by the
/// banded LU in complex arithmetic.
#[derive(Clone, Debug)]
pub(super) struct NativeBanded {
    lu: BandedLu<c64>,
    pattern: SparsityPattern,
    timings: SolveTimings,
}

impl NativeBanded {
    fn assemble(&mut self, a: f64, b: f64, entry: impl Fn(usize) -> c64) -> Result<(), String> {
        let start = Instant::now();
        self.lu.clear();
        let p = &self.pattern;
        for i in 0..p.nrows() {
            for (k, &j) in p.row_range(i).zip(p.row(i)) {
                self.lu.add(i, j, -entry(k));
            }
            self.lu.add(i, i, c64::new(a, b));
        }
        let r = self
            .lu
            .factor()
            .map_err(|k| format!("zero pivot in column {k} of the complex banded matrix"));
        self.timings.factor += start.elapsed();
        r
    }
}

/// `(a + i b) I - J` as a complex sparse matrix of the pattern of `J` plus the diagonal.
#[derive(Clone, Debug)]
pub(super) struct Native {
    lu: SparseLu<c64>,
    /// Position in the matrix's values of each Jacobian entry.
    jac_to_m: Vec<usize>,
    /// Position of each diagonal entry.
    diag: Vec<usize>,
    buf: Vec<c64>,
    timings: SolveTimings,
}

impl ComplexMatrix {
    /// The matrix for a Jacobian of `pattern` (`None`: dense, values row-major), solved by the
    /// resolved `kind` (not `Auto`).
    pub(super) fn new(
        kind: LinearSolverKind,
        n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> Result<Self, String> {
        if kind != LinearSolverKind::SparseLu {
            return Ok(Self::Interleaved(Box::new(Interleaved::new(
                kind, n, pattern,
            )?)));
        }
        let (m, jac_to_m, diag) = iteration_pattern(pattern, n);
        Ok(Self::Native(Box::new(Native {
            lu: SparseLu::new(m)?,
            jac_to_m,
            diag,
            buf: vec![c64::new(0.0, 0.0); n],
            timings: SolveTimings::default(),
        })))
    }

    /// `(a + i b) I - J` for a Jacobian of `pattern` in complex banded storage.
    pub(super) fn banded(pattern: &SparsityPattern) -> Self {
        let (kl, ku) = bandwidths(pattern);
        let n = pattern.nrows();
        Self::Banded(Box::new(NativeBanded {
            lu: BandedLu::new(n, kl, ku),
            pattern: pattern.clone(),
            timings: SolveTimings::default(),
        }))
    }

    /// Assembles and factorises `(a + i b) I - J` from the Jacobian values `jac`.
    pub(super) fn factor(&mut self, a: f64, b: f64, jac: &[f64]) -> Result<(), String> {
        match self {
            Self::Interleaved(m) => m.factor(a, b, jac),
            Self::Banded(m) => m.assemble(a, b, |k| c64::new(jac[k], 0.0)),
            Self::Native(m) => {
                let start = Instant::now();
                let v = m.lu.values_mut();
                v.fill(c64::new(0.0, 0.0));
                for (&k, &j) in m.jac_to_m.iter().zip(jac) {
                    v[k] = c64::new(-j, 0.0);
                }
                for &d in &m.diag {
                    v[d] += c64::new(a, b);
                }
                let r = m.lu.factor();
                m.timings.factor += start.elapsed();
                r
            }
        }
    }

    /// Solves `((a + i b) I - J)(u + i v) = r + i s` in place (`re = r -> u`, `im = s -> v`).
    pub(super) fn solve(&mut self, re: &mut [f64], im: &mut [f64]) {
        match self {
            Self::Interleaved(m) => m.solve(re, im),
            Self::Banded(m) => {
                let start = Instant::now();
                m.lu.solve_planes(re, im);
                m.timings.solve += start.elapsed();
                m.timings.solves += 1;
            }
            Self::Native(m) => {
                let start = Instant::now();
                for ((x, r), i) in m.buf.iter_mut().zip(re.iter()).zip(im.iter()) {
                    *x = c64::new(*r, *i);
                }
                m.lu.solve(&mut m.buf);
                for ((x, r), i) in m.buf.iter().zip(re.iter_mut()).zip(im.iter_mut()) {
                    *r = x.re;
                    *i = x.im;
                }
                m.timings.solve += start.elapsed();
                m.timings.solves += 1;
            }
        }
    }

    /// Assembles and factorises `(a + i b) I - J` from complex Jacobian values `jac` (the
    /// condensed `J_eff`); the complex sparse LU only.
    pub(super) fn factor_complex(&mut self, a: f64, b: f64, jac: &[c64]) -> Result<(), String> {
        let m = match self {
            Self::Native(m) => m,
            Self::Banded(m) => return m.assemble(a, b, |k| jac[k]),
            Self::Interleaved(_) => {
                return Err("complex Jacobian values need a complex factorisation".into())
            }
        };
        let start = Instant::now();
        let v = m.lu.values_mut();
        v.fill(c64::new(0.0, 0.0));
        for (&k, &j) in m.jac_to_m.iter().zip(jac) {
            v[k] = -j;
        }
        for &d in &m.diag {
            v[d] += c64::new(a, b);
        }
        let r = m.lu.factor();
        m.timings.factor += start.elapsed();
        r
    }

    /// Whether the matrix is factorised in complex arithmetic.
    pub(super) fn is_native(&self) -> bool {
        !matches!(self, Self::Interleaved(_))
    }

    /// Time spent factorising and solving.
    pub(super) fn timings(&self) -> SolveTimings {
        match self {
            Self::Interleaved(m) => m.matrix.timings(),
            Self::Native(m) => m.timings,
            Self::Banded(m) => m.timings,
        }
    }
}

/// `(a + i b) I - J` in interleaved real form, with its LU factors.
#[derive(Clone, Debug)]
pub(super) struct Interleaved {
    n: usize,
    matrix: IterationMatrix,
    /// For each Jacobian value, its positions in the rows `2i` and `2i + 1` of `J2`.
    jac_to: Vec<(usize, usize)>,
    /// For each `k`, the positions of `(2k, 2k+1)` and `(2k+1, 2k)` in `J2`.
    coupling: Vec<(usize, usize)>,
    /// The values of `J2`.
    j2: Vec<f64>,
    /// `1 / a` of the last factorisation.
    gamma: f64,
    /// Interleaved right-hand side / solution.
    buf: Vec<f64>,
}

impl Interleaved {
    fn new(
        kind: LinearSolverKind,
        n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> Result<Self, String> {
        let dense;
        let p = match pattern {
            Some(p) => p,
            None => {
                dense = SparsityPattern::dense(n);
                &dense
            }
        };
        let rows = (0..2 * n).map(|r| {
            let (i, part) = (r / 2, r % 2);
            let mut cols: Vec<usize> = p.row(i).iter().map(|&j| 2 * j + part).collect();
            cols.push(2 * i + 1 - part);
            cols
        });
        let p2 = SparsityPattern::from_rows(2 * n, rows).ok_or("bad interleaved pattern")?;
        let find = |i: usize, j: usize| p2.find(i, j).expect("entry of the interleaved pattern");
        let jac_to = (0..n)
            .flat_map(|i| p.row(i).iter().map(move |&j| (i, j)))
            .map(|(i, j)| (find(2 * i, 2 * j), find(2 * i + 1, 2 * j + 1)))
            .collect();
        let coupling = (0..n)
            .map(|k| (find(2 * k, 2 * k + 1), find(2 * k + 1, 2 * k)))
            .collect();
        let j2 = vec![0.0; p2.nnz()];
        let matrix = IterationMatrix::new(kind, 2 * n, Some(&p2))?;
        Ok(Self {
            n,
            matrix,
            jac_to,
            coupling,
            j2,
            gamma: 0.0,
            buf: vec![0.0; 2 * n],
        })
    }

    fn factor(&mut self, a: f64, b: f64, jac: &[f64]) -> Result<(), String> {
        for (&(pu, pv), &v) in self.jac_to.iter().zip(jac) {
            self.j2[pu] = v;
            self.j2[pv] = v;
        }
        for &(uv, vu) in &self.coupling {
            self.j2[uv] = b;
            self.j2[vu] = -b;
        }
        self.gamma = 1.0 / a;
        self.matrix.factor(self.gamma, &self.j2)
    }

    fn solve(&mut self, re: &mut [f64], im: &mut [f64]) {
        let g = self.gamma;
        for k in 0..self.n {
            self.buf[2 * k] = g * re[k];
            self.buf[2 * k + 1] = g * im[k];
        }
        self.matrix.solve(&mut self.buf);
        for k in 0..self.n {
            re[k] = self.buf[2 * k];
            im[k] = self.buf[2 * k + 1];
        }
    }
}
