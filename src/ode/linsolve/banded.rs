//! Banded LU with partial pivoting in LAPACK band storage (`dgbtf2` / `dgbtrs`), real or
//! complex.
//!
//! * **Storage.** Entry `(i, j)` with `j - ku - kl <= i <= j + kl` sits at
//!   `j * ldab + (kl + ku + i - j)`, `ldab = 2 kl + ku + 1`: `kl` sub-diagonals, `ku`
//!   super-diagonals and `kl` more for the fill of the row interchanges. A complex matrix is
//!   stored as two such planes, the real parts and the imaginary parts, so that the column
//!   updates `x -= l a` are plain vector operations on `f64` slices (interleaved `c64` values
//!   need a shuffle per element). The arithmetic is `faer::c64`'s, operation for operation, so
//!   the factors are those of the interleaved code bit for bit.
//! * **The fill actually made.** Row `k` of `U` ends at column `ju_k`, the furthest column an
//!   interchange has brought into it (`k + ku` without one, at most `k + kl + ku`), and `ju_k`
//!   does not decrease with `k`; so column `j` of `U` is zero above row
//!   `top_j = min{i : ju_i >= j}`. The back substitution runs over rows `top_j..j` only (on the
//!   condensed shear band, `kl = ku = 18`, rows of `U` reach 19 columns on average instead of
//!   the 36 the storage allows), and the next assembly clears only what was written.
//! * **Pivot search** compares `|re|^2 + |im|^2` instead of `hypot(re, im)` (the same order
//!   but for rounding in near ties), with the exact modulus where the squares would under- or
//!   overflow.
//! * **Vector width.** On x86-64 with AVX2 the kernels run in a copy compiled for it (chosen at
//!   run time). No fused multiply-add is used, so every operation and its rounding are the
//!   same as in the baseline copy: only more elements go through one instruction.

use faer::c64;
use std::marker::PhantomData;

/// A scalar of [`BandedLu`] (and of Radau's condensation): `f64` or `faer::c64`, with the
/// modulus that partial pivoting compares and the planar storage of [`BandedLu`].
pub trait LuScalar:
    Copy
    + Default
    + PartialEq
    + std::fmt::Debug
    + Send
    + Sync
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
    + std::ops::SubAssign
{
    /// Planes of `f64` a value is stored in: 1 (real) or 2 (real and imaginary parts).
    const PLANES: usize;
    /// The real number `x`.
    fn real(x: f64) -> Self;
    /// `|self|`.
    fn modulus(self) -> f64;
    /// The value at `k` of the planes `re`, `im` (`im` is empty for a real scalar).
    fn load(re: &[f64], im: &[f64], k: usize) -> Self;
    /// Writes the value at `k` of the planes.
    fn store(self, re: &mut [f64], im: &mut [f64], k: usize);
    /// A key that orders values by modulus: `|x|`, or `|z|^2` (may under- or overflow).
    fn pivot_key(re: &[f64], im: &[f64], k: usize) -> f64;
    /// `x_i -= l_i a` over the planes (`xr, xi`) and (`lr, li`) of equal lengths, with this
    /// type's multiplication and subtraction.
    fn sub_scaled(xr: &mut [f64], xi: &mut [f64], lr: &[f64], li: &[f64], a: Self);
    /// Splits `b` into planes (`im` empty for a real scalar), calls `f` on them and writes
    /// the result back (a complex `b` is copied).
    fn with_planes<R>(b: &mut [Self], f: impl FnOnce(&mut [f64], &mut [f64]) -> R) -> R;
}

impl LuScalar for f64 {
    const PLANES: usize = 1;
    fn real(x: f64) -> Self {
        x
    }
    fn modulus(self) -> f64 {
        self.abs()
    }
    #[inline(always)]
    fn load(re: &[f64], _im: &[f64], k: usize) -> Self {
        re[k]
    }
    #[inline(always)]
    fn store(self, re: &mut [f64], _im: &mut [f64], k: usize) {
        re[k] = self;
    }
    #[inline(always)]
    fn pivot_key(re: &[f64], _im: &[f64], k: usize) -> f64 {
        re[k].abs()
    }
    #[inline(always)]
    fn sub_scaled(xr: &mut [f64], _xi: &mut [f64], lr: &[f64], _li: &[f64], a: Self) {
        for (x, &l) in xr.iter_mut().zip(lr) {
            *x -= l * a;
        }
    }
    fn with_planes<R>(b: &mut [Self], f: impl FnOnce(&mut [f64], &mut [f64]) -> R) -> R {
        f(b, &mut [])
    }
}

impl LuScalar for c64 {
    const PLANES: usize = 2;
    fn real(x: f64) -> Self {
        c64::new(x, 0.0)
    }
    fn modulus(self) -> f64 {
        self.re.hypot(self.im)
    }
    #[inline(always)]
    fn load(re: &[f64], im: &[f64], k: usize) -> Self {
        c64::new(re[k], im[k])
    }
    #[inline(always)]
    fn store(self, re: &mut [f64], im: &mut [f64], k: usize) {
        re[k] = self.re;
        im[k] = self.im;
    }
    #[inline(always)]
    fn pivot_key(re: &[f64], im: &[f64], k: usize) -> f64 {
        re[k] * re[k] + im[k] * im[k]
    }
    #[inline(always)]
    fn sub_scaled(xr: &mut [f64], xi: &mut [f64], lr: &[f64], li: &[f64], a: Self) {
        let n = xr.len();
        let (xi, lr, li) = (&mut xi[..n], &lr[..n], &li[..n]);
        for i in 0..n {
            // `x -= l * a` as `c64` computes it.
            let pr = lr[i] * a.re - li[i] * a.im;
            let pi = lr[i] * a.im + li[i] * a.re;
            xr[i] -= pr;
            xi[i] -= pi;
        }
    }
    fn with_planes<R>(b: &mut [Self], f: impl FnOnce(&mut [f64], &mut [f64]) -> R) -> R {
        let mut re: Vec<f64> = b.iter().map(|z| z.re).collect();
        let mut im: Vec<f64> = b.iter().map(|z| z.im).collect();
        let r = f(&mut re, &mut im);
        for ((z, r), i) in b.iter_mut().zip(re).zip(im) {
            *z = c64::new(r, i);
        }
        r
    }
}

/// `s[r]`, or the empty slice when `s` is (the imaginary plane of a real scalar).
#[inline(always)]
fn part(s: &[f64], r: std::ops::Range<usize>) -> &[f64] {
    if s.is_empty() {
        &[]
    } else {
        &s[r]
    }
}

/// As [`part`], mutable.
#[inline(always)]
fn part_mut(s: &mut [f64], r: std::ops::Range<usize>) -> &mut [f64] {
    if s.is_empty() {
        &mut []
    } else {
        &mut s[r]
    }
}

/// Whether the AVX2 copies of the kernels may run.
#[inline]
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Banded LU with partial pivoting (module docs).
#[derive(Clone, Debug)]
pub struct BandedLu<T: LuScalar = f64> {
    n: usize,
    kl: usize,
    ku: usize,
    ldab: usize,
    /// `T::PLANES` planes of `ldab * n` values (real parts, then imaginary parts).
    ab: Vec<f64>,
    piv: Vec<usize>,
    /// `1 / U(k, k)`.
    dinv: Vec<T>,
    /// `ju_k`: the last column of row `k` of `U`.
    ju: Vec<usize>,
    /// `top_j`: the first row of column `j` of `U` that may be non-zero.
    top: Vec<usize>,
    /// Whether the storage outside the rows `top_j..=j + kl` of each column is zero (after a
    /// successful [`Self::factor`] and [`Self::clear`]).
    tidy: bool,
    _scalar: PhantomData<T>,
}

impl<T: LuScalar> BandedLu<T> {
    /// Storage for an `n x n` matrix with `kl` sub- and `ku` super-diagonals.
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let ldab = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            ldab,
            ab: vec![0.0; T::PLANES * ldab * n],
            piv: vec![0; n],
            dinv: vec![T::default(); n],
            ju: vec![0; n],
            top: vec![0; n],
            tidy: false,
            _scalar: PhantomData,
        }
    }
    /// Lower and upper bandwidths.
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.kl, self.ku)
    }
    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        j * self.ldab + (self.kl + self.ku + i - j)
    }
    /// The real and imaginary planes (the second empty for a real scalar).
    fn planes_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        let len = self.ldab * self.n;
        self.ab.split_at_mut(len)
    }
    /// Sets every stored entry to zero (after a factorisation, only the part it wrote).
    pub fn clear(&mut self) {
        if !self.tidy {
            self.ab.fill(0.0);
            self.tidy = true;
            return;
        }
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kl + self.ku, self.ldab);
        let top = std::mem::take(&mut self.top);
        let (re, im) = self.planes_mut();
        for (j, &t) in top.iter().enumerate() {
            let r = j * ldab + kv - (j - t)..j * ldab + kv + kl.min(n - 1 - j) + 1;
            re[r.clone()].fill(0.0);
            part_mut(im, r).fill(0.0);
        }
        self.top = top;
    }
    /// Adds `v` to entry `(i, j)`, which must lie within the band.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: T) {
        debug_assert!(i <= j + self.kl && j <= i + self.ku);
        let k = self.idx(i, j);
        let (re, im) = self.planes_mut();
        (T::load(re, im, k) + v).store(re, im, k);
    }
    /// Factorises in place. Fails on an exactly zero pivot (returns its column).
    pub fn factor(&mut self) -> Result<(), usize> {
        // Until the factorisation succeeds, writes may lie anywhere in the storage.
        self.tidy = false;
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.factor_avx2() };
        }
        self.factor_impl()
    }
    /// [`Self::factor_impl`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn factor_avx2(&mut self) -> Result<(), usize> {
        self.factor_impl()
    }
    #[inline(always)]
    fn factor_impl(&mut self) -> Result<(), usize> {
        let (n, kl, ku, ldab) = (self.n, self.kl, self.ku, self.ldab);
        let kv = kl + ku;
        let len = ldab * n;
        let (mut piv, mut dinv, mut jus) = (
            std::mem::take(&mut self.piv),
            std::mem::take(&mut self.dinv),
            std::mem::take(&mut self.ju),
        );
        let (re, im) = self.ab.split_at_mut(len);
        let mut ju = 0usize;
        let mut result = Ok(());
        for k in 0..n {
            let km = kl.min(n - 1 - k);
            // Column k holds rows k..=k+km at offsets kv..=kv+km.
            let col = k * ldab + kv;
            let Some(p) = pivot_row::<T>(re, im, col, km) else {
                result = Err(k);
                break;
            };
            piv[k] = k + p;
            ju = ju.max((k + ku + p).min(n - 1));
            jus[k] = ju;
            if p != 0 {
                for j in k..=ju {
                    let a = j * ldab + kv + k - j;
                    re.swap(a, a + p);
                    if !im.is_empty() {
                        im.swap(a, a + p);
                    }
                }
            }
            let inv = T::real(1.0) / T::load(re, im, col);
            dinv[k] = inv;
            for x in col + 1..=col + km {
                (T::load(re, im, x) * inv).store(re, im, x);
            }
            // The multipliers lie before every later column's entries (column j's row k is
            // (j - k)(ldab - 1) >= km places after the diagonal), so one split gives both.
            let split = col + 1 + km;
            let (re_lo, re_hi) = re.split_at_mut(split);
            let (im_lo, im_hi) = if im.is_empty() {
                (&mut [][..], &mut [][..])
            } else {
                im.split_at_mut(split)
            };
            let (lr, li) = (&re_lo[col + 1..], part(im_lo, col + 1..split));
            // Column j's row k sits (j - k)(ldab - 1) after the diagonal: one chunk a column,
            // its first value a_kj, the next km the rows to update.
            let cols = ju - k;
            if cols == 0 {
                continue;
            }
            let start = ldab - 2 - km;
            let chunks = re_hi[start..].chunks_mut(ldab - 1).take(cols);
            if im_hi.is_empty() {
                for cr in chunks {
                    let akj = T::load(cr, &[], 0);
                    if akj != T::default() {
                        T::sub_scaled(&mut cr[1..=km], &mut [], lr, li, akj);
                    }
                }
            } else {
                let ichunks = im_hi[start..].chunks_mut(ldab - 1);
                for (cr, ci) in chunks.zip(ichunks) {
                    let akj = T::load(cr, ci, 0);
                    if akj != T::default() {
                        T::sub_scaled(&mut cr[1..=km], &mut ci[1..=km], lr, li, akj);
                    }
                }
            }
        }
        if result.is_ok() {
            // top_j = min{i : ju_i >= j}; ju_i >= min(i + ku, n - 1) does not decrease.
            let mut i = 0;
            for (j, t) in self.top.iter_mut().enumerate() {
                while jus[i] < j {
                    i += 1;
                }
                *t = i;
            }
        }
        (self.piv, self.dinv, self.ju) = (piv, dinv, jus);
        self.tidy = result.is_ok();
        result
    }
    /// Solves `A x = b` in place with the factors.
    pub fn solve(&self, b: &mut [T]) {
        T::with_planes(b, |re, im| self.solve_planes(re, im));
    }
    /// Solves `A x = b` in place with `b` in planes: `re` (and for a complex matrix `im`, of
    /// the same length; empty for a real one).
    pub fn solve_planes(&self, re: &mut [f64], im: &mut [f64]) {
        assert_eq!(re.len(), self.n);
        assert_eq!(im.len(), if T::PLANES == 2 { self.n } else { 0 });
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.solve_avx2(re, im) };
        }
        self.solve_impl(re, im)
    }
    /// [`Self::solve_impl`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn solve_avx2(&self, re: &mut [f64], im: &mut [f64]) {
        self.solve_impl(re, im)
    }
    #[inline(always)]
    fn solve_impl(&self, br: &mut [f64], bi: &mut [f64]) {
        let (n, kl, ku, ldab) = (self.n, self.kl, self.ku, self.ldab);
        let kv = kl + ku;
        let len = ldab * n;
        let (ar, ai) = self.ab.split_at(len);
        let complex = !bi.is_empty();
        // Forward: apply the interchanges and L (unit lower, multipliers below the diagonal).
        for (k, cr) in ar.chunks_exact(ldab).enumerate() {
            let p = self.piv[k];
            if p != k {
                br.swap(k, p);
                if complex {
                    bi.swap(k, p);
                }
            }
            let km = kl.min(n - 1 - k);
            let bk = T::load(br, bi, k);
            if bk != T::default() {
                let c = kv + 1..kv + 1 + km;
                let r = k + 1..k + 1 + km;
                if complex {
                    let ci = &ai[k * ldab..(k + 1) * ldab];
                    T::sub_scaled(&mut br[r.clone()], &mut bi[r], &cr[c.clone()], &ci[c], bk);
                } else {
                    T::sub_scaled(&mut br[r], &mut [], &cr[c], &[], bk);
                }
            }
        }
        // Backward: column k of U holds rows top_k..k at offsets kv - (k - top_k)..kv.
        for (k, cr) in ar.chunks_exact(ldab).enumerate().rev() {
            let bk = T::load(br, bi, k) * self.dinv[k];
            bk.store(br, bi, k);
            if bk != T::default() {
                let t = self.top[k];
                let c = kv - (k - t)..kv;
                if complex {
                    let ci = &ai[k * ldab..(k + 1) * ldab];
                    T::sub_scaled(&mut br[t..k], &mut bi[t..k], &cr[c.clone()], &ci[c], bk);
                } else {
                    T::sub_scaled(&mut br[t..k], &mut [], &cr[c], &[], bk);
                }
            }
        }
    }
}

/// The offset of the pivot among the `km + 1` entries of the column starting at `col` (the
/// first largest modulus), or `None` when the largest is zero or not finite.
#[inline(always)]
fn pivot_row<T: LuScalar>(re: &[f64], im: &[f64], col: usize, km: usize) -> Option<usize> {
    let (mut p, mut kmax) = (0, T::pivot_key(re, im, col));
    for i in 1..=km {
        let v = T::pivot_key(re, im, col + i);
        if v > kmax {
            kmax = v;
            p = i;
        }
    }
    if (1e-280..=f64::MAX).contains(&kmax) {
        return Some(p);
    }
    // Squares out of range (or a zero or non-finite column): the exact modulus decides.
    let (mut p, mut amax) = (0, T::load(re, im, col).modulus());
    for i in 1..=km {
        let v = T::load(re, im, col + i).modulus();
        if v > amax {
            amax = v;
            p = i;
        }
    }
    (amax != 0.0 && amax.is_finite()).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random complex band matrix (weak diagonal, so rows are interchanged) as dense rows.
    fn matrix(n: usize, kl: usize, ku: usize, seed: u64) -> Vec<Vec<c64>> {
        let mut state = seed.wrapping_mul(6364136223846793005) | 1;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if i <= j + kl && j <= i + ku {
                            c64::new(rnd(), rnd())
                        } else {
                            c64::new(0.0, 0.0)
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn assemble(lu: &mut BandedLu<c64>, a: &[Vec<c64>]) {
        lu.clear();
        for (i, row) in a.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v != c64::new(0.0, 0.0) {
                    lu.add(i, j, v);
                }
            }
        }
    }

    /// The complex banded LU solves random complex band systems: residual below 1e-10
    /// relative to `|A| |x| + |b|` (condition numbers of these matrices are below about 1e4,
    /// so the backward error of partial pivoting, a few ulps times the growth, is far below);
    /// a second factorisation in the same storage, after the partial clear, gives the same
    /// factors bit for bit as a fresh one.
    #[test]
    fn complex_band_solves_and_refactors_in_place() {
        for (n, kl, ku, seed) in [(40, 3, 2, 1), (57, 5, 5, 2), (30, 0, 4, 3), (25, 6, 0, 4)] {
            let a = matrix(n, kl, ku, seed);
            let b: Vec<c64> = (0..n).map(|i| c64::new((i as f64).sin(), 1.0)).collect();
            let mut lu = BandedLu::<c64>::new(n, kl, ku);
            // First a different matrix, so the second assembly starts from used storage.
            assemble(&mut lu, &matrix(n, kl, ku, seed + 100));
            lu.factor().unwrap();
            assemble(&mut lu, &a);
            lu.factor().unwrap();
            let mut fresh = BandedLu::<c64>::new(n, kl, ku);
            assemble(&mut fresh, &a);
            fresh.factor().unwrap();
            assert!(lu.ab == fresh.ab && lu.piv == fresh.piv && lu.top == fresh.top);
            let mut x = b.clone();
            lu.solve(&mut x);
            for i in 0..n {
                let r: c64 = (0..n).map(|j| a[i][j] * x[j]).fold(-b[i], |s, v| s + v);
                let scale: f64 = (0..n).map(|j| (a[i][j] * x[j]).norm()).sum::<f64>() + b[i].norm();
                assert!(r.norm() <= 1e-10 * scale, "n {n} row {i}: residual {r}");
            }
        }
    }

    /// A zero column is refused with its index; the next assembly clears everything.
    #[test]
    fn zero_pivot_is_refused() {
        let mut lu = BandedLu::<c64>::new(3, 1, 1);
        lu.add(0, 0, c64::new(1.0, 0.0));
        lu.add(2, 2, c64::new(1.0, 0.0));
        assert_eq!(lu.factor(), Err(1));
        lu.clear();
        assert!(lu.ab.iter().all(|&v| v == 0.0));
    }
}
