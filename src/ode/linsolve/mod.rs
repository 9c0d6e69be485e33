//! Linear solvers for the Newton iteration matrix `M = I - γ J`.
//!
//! * [`DenseLu`]: LU with partial pivoting on a row-major array (Golub and Van Loan, Alg. 3.4.1).
//! * [`BandedLu`]: LU with partial pivoting in LAPACK band storage: `kl` sub-diagonals, `ku`
//!   super-diagonals and `kl` extra super-diagonals for the fill from row interchanges, column by
//!   column, as `dgbtf2` / `dgbtrs` do.
//! * [`SparseLu`]: faer's supernodal/simplicial sparse LU. The symbolic analysis (fill-reducing
//!   ordering and elimination structure) is done once in [`SparseLu::new`] and reused for every
//!   numeric refactorisation, in the factors' own storage.
//!
//! [`IterationMatrix`] chooses one, assembles `M` from the Jacobian values and solves with it.

mod banded;
mod sparse_lu;

pub use banded::{BandedLu, LuScalar};
pub use sparse_lu::{SparseLu, SparseScalar};

use super::LinearSolverKind;
use crate::sparse::SparsityPattern;

/// The pattern of an iteration matrix `gamma I - J` on the Jacobian's pattern (dense without
/// one): `J`'s pattern joined with the diagonal, the position in it of each of `J`'s entries
/// (row by row), and the position of each diagonal entry.
pub(crate) fn iteration_pattern(
    pattern: Option<&SparsityPattern>,
    n: usize,
) -> (SparsityPattern, Vec<usize>, Vec<usize>) {
    let p = pattern
        .cloned()
        .unwrap_or_else(|| SparsityPattern::dense(n));
    let m = p.union(&SparsityPattern::identity(n));
    let jac_to_m = (0..n)
        .flat_map(|i| p.row(i).iter().map(move |&j| (i, j)))
        .map(|(i, j)| m.find(i, j).expect("pattern in union"))
        .collect();
    let diag = (0..n)
        .map(|i| m.find(i, i).expect("diagonal in union"))
        .collect();
    (m, jac_to_m, diag)
}

/// Dense LU factorisation with partial pivoting, `P A = L U`, stored in place (row-major).
#[derive(Clone, Debug)]
pub struct DenseLu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
}

impl DenseLu {
    /// Storage for an `n x n` matrix.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            a: vec![0.0; n * n],
            piv: vec![0; n],
        }
    }
    /// The matrix to be factorised (row-major), to be filled before [`Self::factor`].
    pub fn matrix_mut(&mut self) -> &mut [f64] {
        &mut self.a
    }
    /// Factorises the matrix in place. Fails on an exactly zero pivot (returns its column).
    pub fn factor(&mut self) -> Result<(), usize> {
        let n = self.n;
        let a = &mut self.a;
        for k in 0..n {
            let mut p = k;
            let mut amax = a[k * n + k].abs();
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > amax {
                    amax = v;
                    p = i;
                }
            }
            self.piv[k] = p;
            if amax == 0.0 || !amax.is_finite() {
                return Err(k);
            }
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
            }
            let inv = 1.0 / a[k * n + k];
            let (top, bottom) = a.split_at_mut((k + 1) * n);
            let rowk = &top[k * n..(k + 1) * n];
            for i in 0..n - k - 1 {
                let row = &mut bottom[i * n..(i + 1) * n];
                let l = row[k] * inv;
                row[k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        row[j] -= l * rowk[j];
                    }
                }
            }
        }
        Ok(())
    }
    /// Solves `A x = b` in place with the factors.
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        for i in 0..n {
            let row = &a[i * n..i * n + i];
            let s: f64 = row.iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
            b[i] -= s;
        }
        for i in (0..n).rev() {
            let row = &a[i * n..(i + 1) * n];
            let s: f64 = row[i + 1..]
                .iter()
                .zip(&b[i + 1..])
                .map(|(u, x)| u * x)
                .sum();
            b[i] = (b[i] - s) / row[i];
        }
    }
}

/// Lower and upper bandwidths of a square pattern: `max(i - j)` and `max(j - i)` over its entries.
pub fn bandwidths(p: &SparsityPattern) -> (usize, usize) {
    let (mut kl, mut ku) = (0, 0);
    for i in 0..p.nrows() {
        for &j in p.row(i) {
            if i > j {
                kl = kl.max(i - j);
            } else {
                ku = ku.max(j - i);
            }
        }
    }
    (kl, ku)
}

/// The solver `Auto` stands for (see [`IterationMatrix::new`]); other kinds are returned as is.
pub fn resolve_kind(
    kind: LinearSolverKind,
    n: usize,
    pattern: Option<&SparsityPattern>,
) -> LinearSolverKind {
    match (kind, pattern) {
        (LinearSolverKind::Auto, None) => LinearSolverKind::Dense,
        (LinearSolverKind::Auto, Some(p)) => {
            let (kl, ku) = bandwidths(p);
            if n <= 64 {
                LinearSolverKind::Dense
            } else if kl + ku <= 64 {
                LinearSolverKind::Banded
            } else {
                LinearSolverKind::SparseLu
            }
        }
        (k, _) => k,
    }
}

/// Bytes of the factors of an `n x n` real iteration matrix solved by the resolved `kind` on
/// `pattern` (`None`: dense), before they are allocated: `8 n^2` dense, `8 (2 kl + ku + 1) n`
/// banded (LAPACK storage with the fill), and for the sparse LU `16 nnz(M)`, a lower bound (the
/// fill of the factorisation is known only after the symbolic analysis). Saturates at
/// `u64::MAX`.
pub fn matrix_bytes(kind: LinearSolverKind, n: usize, pattern: Option<&SparsityPattern>) -> u64 {
    let n64 = n as u64;
    match resolve_kind(kind, n, pattern) {
        LinearSolverKind::Dense | LinearSolverKind::Auto => {
            n64.saturating_mul(n64).saturating_mul(8)
        }
        LinearSolverKind::Banded => {
            let (kl, ku) = pattern.map_or((n.saturating_sub(1), n.saturating_sub(1)), bandwidths);
            ((2 * kl + ku + 1) as u64)
                .saturating_mul(n64)
                .saturating_mul(8)
        }
        LinearSolverKind::SparseLu => {
            let nnz = pattern.map_or(n64.saturating_mul(n64), |p| (p.nnz() + n) as u64);
            nnz.saturating_mul(16)
        }
    }
}

/// The memory the operating system reports as available (`MemAvailable` of `/proc/meminfo`),
/// in bytes; `None` where it is not known.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// Refuses, before anything is allocated, an integrator whose Newton matrices would take
/// `bytes` (estimated by the caller from [`matrix_bytes`], the Jacobian values and the
/// colouring) when that exceeds the available memory ([`available_memory_bytes`]) or the
/// address space.
pub(crate) fn check_memory(
    n: usize,
    kind: LinearSolverKind,
    pattern: Option<&SparsityPattern>,
    bytes: u64,
) -> Result<(), crate::ode::OdeError> {
    let available = available_memory_bytes();
    let limit = available.unwrap_or(u64::MAX).min(isize::MAX as u64);
    if bytes > limit {
        return Err(crate::ode::OdeError::MatrixTooLarge {
            n,
            solver: resolve_kind(kind, n, pattern),
            has_pattern: pattern.is_some(),
            bytes,
            available_bytes: available,
        });
    }
    Ok(())
}

/// Bytes of the Jacobian values and of the finite-difference colouring's index (16 bytes an
/// entry) on `pattern` (`None`: dense).
pub(crate) fn jacobian_bytes(n: usize, pattern: Option<&SparsityPattern>) -> u64 {
    let nnz = pattern.map_or((n as u64).saturating_mul(n as u64), |p| p.nnz() as u64);
    nnz.saturating_mul(24)
}

#[derive(Clone, Debug)]
struct SparseBackend {
    lu: SparseLu,
    /// Position in `M`'s values of each Jacobian entry.
    jac_to_m: Vec<usize>,
    /// Position in `M`'s values of each diagonal entry.
    diag: Vec<usize>,
}

#[derive(Clone, Debug)]
enum Backend {
    Dense(DenseLu),
    Banded(BandedLu),
    Sparse(Box<SparseBackend>),
}

/// Time spent in an [`IterationMatrix`]: assembly plus factorisation, and solves (cheap
/// `Instant` deltas around each call).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SolveTimings {
    /// Assembly of `M` and its LU factorisation.
    pub factor: std::time::Duration,
    /// Forward and back substitutions.
    pub solve: std::time::Duration,
    /// Number of solves.
    pub solves: usize,
}

/// The Newton iteration matrix `M = I - γ J`: assembly from the Jacobian values and LU.
#[derive(Clone, Debug)]
pub struct IterationMatrix {
    n: usize,
    pattern: Option<SparsityPattern>,
    backend: Backend,
    timings: std::cell::Cell<SolveTimings>,
}

impl IterationMatrix {
    /// Chooses the solver for `kind`. `pattern` is the Jacobian pattern (`None` = dense, values
    /// row-major `n x n`). `Auto`: dense if `n <= 64` or no pattern; banded if `kl + ku <= 64`;
    /// sparse otherwise.
    pub fn new(
        kind: LinearSolverKind,
        n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> Result<Self, String> {
        let kind = resolve_kind(kind, n, pattern);
        let backend = match kind {
            LinearSolverKind::Dense | LinearSolverKind::Auto => Backend::Dense(DenseLu::new(n)),
            LinearSolverKind::Banded => {
                let (kl, ku) =
                    pattern.map_or((n.saturating_sub(1), n.saturating_sub(1)), bandwidths);
                Backend::Banded(BandedLu::new(n, kl, ku))
            }
            LinearSolverKind::SparseLu => {
                let (m, jac_to_m, diag) = iteration_pattern(pattern, n);
                Backend::Sparse(Box::new(SparseBackend {
                    lu: SparseLu::new(m)?,
                    jac_to_m,
                    diag,
                }))
            }
        };
        Ok(Self {
            n,
            pattern: pattern.cloned(),
            backend,
            timings: Default::default(),
        })
    }

    /// The time spent factorising and solving since this matrix was built.
    pub fn timings(&self) -> SolveTimings {
        self.timings.get()
    }

    /// The Jacobian pattern the values are laid out by (`None` = dense, row-major `n x n`).
    pub fn pattern(&self) -> Option<&SparsityPattern> {
        self.pattern.as_ref()
    }

    /// The solver in use.
    pub fn kind(&self) -> LinearSolverKind {
        match self.backend {
            Backend::Dense(_) => LinearSolverKind::Dense,
            Backend::Banded(_) => LinearSolverKind::Banded,
            Backend::Sparse(_) => LinearSolverKind::SparseLu,
        }
    }

    /// Assembles `M = I - γ J` from the Jacobian values and factorises it.
    pub fn factor(&mut self, gamma: f64, jac: &[f64]) -> Result<(), String> {
        let start = std::time::Instant::now();
        let r = self.factor_untimed(gamma, jac);
        let mut t = self.timings.get();
        t.factor += start.elapsed();
        self.timings.set(t);
        r
    }

    fn factor_untimed(&mut self, gamma: f64, jac: &[f64]) -> Result<(), String> {
        let n = self.n;
        match &mut self.backend {
            Backend::Dense(lu) => {
                let a = lu.matrix_mut();
                match &self.pattern {
                    None => {
                        for (m, j) in a.iter_mut().zip(jac) {
                            *m = -gamma * j;
                        }
                    }
                    Some(p) => {
                        a.fill(0.0);
                        for i in 0..n {
                            for (k, &j) in p.row_range(i).zip(p.row(i)) {
                                a[i * n + j] = -gamma * jac[k];
                            }
                        }
                    }
                }
                for i in 0..n {
                    a[i * n + i] += 1.0;
                }
                lu.factor()
                    .map_err(|k| format!("zero pivot in column {k} of the dense iteration matrix"))
            }
            Backend::Banded(lu) => {
                lu.clear();
                match &self.pattern {
                    None => {
                        for i in 0..n {
                            for j in 0..n {
                                lu.add(i, j, -gamma * jac[i * n + j]);
                            }
                        }
                    }
                    Some(p) => {
                        for i in 0..n {
                            for (k, &j) in p.row_range(i).zip(p.row(i)) {
                                lu.add(i, j, -gamma * jac[k]);
                            }
                        }
                    }
                }
                for i in 0..n {
                    lu.add(i, i, 1.0);
                }
                lu.factor()
                    .map_err(|k| format!("zero pivot in column {k} of the banded iteration matrix"))
            }
            Backend::Sparse(sb) => {
                let SparseBackend { lu, jac_to_m, diag } = &mut **sb;
                let v = lu.values_mut();
                v.fill(0.0);
                for (&k, &j) in jac_to_m.iter().zip(jac) {
                    v[k] = -gamma * j;
                }
                for &d in diag.iter() {
                    v[d] += 1.0;
                }
                lu.factor()
            }
        }
    }

    /// Solves `M x = b` in place.
    pub fn solve(&self, b: &mut [f64]) {
        let start = std::time::Instant::now();
        match &self.backend {
            Backend::Dense(lu) => lu.solve(b),
            Backend::Banded(lu) => lu.solve(b),
            Backend::Sparse(sb) => sb.lu.solve(b),
        }
        let mut t = self.timings.get();
        t.solve += start.elapsed();
        t.solves += 1;
        self.timings.set(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_matrix(n: usize, kl: usize, ku: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                if i <= j + kl && j <= i + ku {
                    // Weak diagonal, so pivoting is needed.
                    a[i * n + j] =
                        ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 0.1 } else { 0.0 };
                }
            }
        }
        a
    }

    fn residual(a: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let n = b.len();
        (0..n)
            .map(|i| ((0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - b[i]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn dense_banded_sparse_agree() {
        let (n, kl, ku) = (30, 3, 2);
        let a = test_matrix(n, kl, ku);
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut d = DenseLu::new(n);
        d.matrix_mut().copy_from_slice(&a);
        d.factor().unwrap();
        let mut xd = b.clone();
        d.solve(&mut xd);
        // Tolerance 1e-10: the matrix has condition number well below 1e4.
        assert!(residual(&a, &xd, &b) < 1e-10);
        let mut bl = BandedLu::new(n, kl, ku);
        for i in 0..n {
            for j in 0..n {
                if a[i * n + j] != 0.0 {
                    bl.add(i, j, a[i * n + j]);
                }
            }
        }
        bl.factor().unwrap();
        let mut xb = b.clone();
        bl.solve(&mut xb);
        assert!(residual(&a, &xb, &b) < 1e-10);
        let rows = (0..n).map(|i| (0..n).filter(|&j| a[i * n + j] != 0.0).collect::<Vec<_>>());
        let p = SparsityPattern::from_rows(n, rows).unwrap();
        let mut s = SparseLu::new(p.clone()).unwrap();
        for i in 0..n {
            for (k, &j) in p.row_range(i).zip(p.row(i)) {
                s.values_mut()[k] = a[i * n + j];
            }
        }
        s.factor().unwrap();
        let mut xs = b.clone();
        s.solve(&mut xs);
        assert!(residual(&a, &xs, &b) < 1e-10);
    }

    proptest::proptest! {
        /// Banded LU (with pivoting) solves random banded systems as accurately as dense LU:
        /// residual below 1e-9 relative to |A| |x| + |b| (the matrices are random, not
        /// diagonally dominant; cases with a pivot below 1e-6 |A| are skipped as too ill-conditioned).
        #[test]
        fn banded_matches_dense(n in 1usize..40, kl in 0usize..5, ku in 0usize..5, seed in 0u64..1000) {
            let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let mut rnd = || { state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0 };
            let mut a = vec![0.0; n * n];
            let mut bl = BandedLu::new(n, kl, ku);
            for i in 0..n {
                for j in 0..n {
                    if i <= j + kl && j <= i + ku {
                        let v = rnd();
                        a[i * n + j] = v;
                        bl.add(i, j, v);
                    }
                }
            }
            let b: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let mut d = DenseLu::new(n);
            d.matrix_mut().copy_from_slice(&a);
            if d.factor().is_ok() && bl.factor().is_ok() {
                let amax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let minpiv = (0..n).map(|k| d.a[k * n + k].abs()).fold(f64::INFINITY, f64::min);
                proptest::prop_assume!(minpiv > 1e-6 * amax);
                let mut x = b.clone();
                bl.solve(&mut x);
                for i in 0..n {
                    let r: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - b[i];
                    let scale: f64 = (0..n).map(|j| (a[i * n + j] * x[j]).abs()).sum::<f64>() + b[i].abs();
                    proptest::prop_assert!(r.abs() <= 1e-9 * scale.max(1e-300), "row {i}: residual {r:e}, scale {scale:e}");
                }
            }
        }
    }
}
