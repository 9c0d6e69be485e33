//! The stencils' small dense LU: partial pivoting, solves with the matrix and its transpose, and
//! Hager's 1-norm condition estimate, for the moment systems of Eq. 2.5 and the least-squares
//! fits (one to a few dozen unknowns, one factorisation per stencil).
//!
//! The matrix is row-major with a row stride (the leading `n x n` block of a larger buffer, or a
//! buffer of exactly `n x n`), held in any storage that is a slice of `f64`: a fixed array on the
//! stack for the small systems ([`StackLu`]), a `Vec` for larger ones. The triangular solves are
//! dispatched on the sizes of the low orders (1, 2, 3, 4, 6, 10 unknowns: orders 0-2 in 1D-3D) so
//! that the compiler unrolls them; every size runs the same arithmetic in the same order, so the
//! results do not depend on the storage or the stride.
//!
//! The stencils' systems are not those of the time integrators' Newton matrices
//! (`ode::linsolve`): those are factored once per Jacobian update and solved many times, are
//! large (one unknown per particle and field), and want blocked, banded or sparse factorisations;
//! these are factored once each, millions of times, at sizes where a blocked kernel's set-up
//! costs more than the factorisation.

/// LU factorisation with partial pivoting, `P B = L U`, of the leading `n x n` block of a
/// row-major matrix of row stride `stride`, in storage `A` (values) and `P` (pivots).
#[derive(Clone, Debug)]
pub(crate) struct DenseLu<A, P> {
    n: usize,
    stride: usize,
    a: A,
    piv: P,
}

/// The LU of a system of at most `N` unknowns on the stack (`N x N` values, row stride `N`).
pub(crate) type StackLu<const N: usize> = DenseLu<[[f64; N]; N], [usize; N]>;

/// A matrix store: a slice of values, row-major.
pub(crate) trait Store {
    fn values(&self) -> &[f64];
    fn values_mut(&mut self) -> &mut [f64];
}

impl<const N: usize> Store for [[f64; N]; N] {
    #[inline(always)]
    fn values(&self) -> &[f64] {
        self.as_flattened()
    }
    #[inline(always)]
    fn values_mut(&mut self) -> &mut [f64] {
        self.as_flattened_mut()
    }
}

impl Store for Vec<f64> {
    #[inline(always)]
    fn values(&self) -> &[f64] {
        self
    }
    #[inline(always)]
    fn values_mut(&mut self) -> &mut [f64] {
        self
    }
}

/// The largest size whose work vectors of the condition estimate live on the stack.
const STACK_WORK: usize = 36;

impl<A: Store, P: AsRef<[usize]> + AsMut<[usize]>> DenseLu<A, P> {
    /// Factorises the leading `n x n` block of `a` (row stride `stride`) in place, with `piv`
    /// holding at least `n` entries. `None` if a pivot is zero or not finite.
    #[inline]
    pub(crate) fn new(mut a: A, mut piv: P, n: usize, stride: usize) -> Option<Self> {
        let s = stride;
        let m = a.values_mut();
        let pv = piv.as_mut();
        for k in 0..n {
            let mut p = k;
            let mut best = m[k * s + k].abs();
            for r in k + 1..n {
                let v = m[r * s + k].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return None;
            }
            pv[k] = p;
            if p != k {
                for c in 0..n {
                    m.swap(k * s + c, p * s + c);
                }
            }
            let inv = 1.0 / m[k * s + k];
            for r in k + 1..n {
                let l = m[r * s + k] * inv;
                m[r * s + k] = l;
                if l != 0.0 {
                    for c in k + 1..n {
                        m[r * s + c] -= l * m[k * s + c];
                    }
                }
            }
        }
        Some(Self { n, stride, a, piv })
    }

    /// The number of unknowns.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// Solves `B x = b` in place (`x` of at least `n` entries).
    #[inline]
    pub(crate) fn solve(&self, x: &mut [f64]) {
        // A constant size per arm lets the compiler unroll the triangular solves.
        match self.n {
            1 => self.solve_impl(x, 1),
            2 => self.solve_impl(x, 2),
            3 => self.solve_impl(x, 3),
            4 => self.solve_impl(x, 4),
            6 => self.solve_impl(x, 6),
            10 => self.solve_impl(x, 10),
            n => self.solve_impl(x, n),
        }
    }

    #[inline(always)]
    fn solve_impl(&self, x: &mut [f64], n: usize) {
        let (a, s) = (self.a.values(), self.stride);
        let piv = self.piv.as_ref();
        let x = &mut x[..n];
        for k in 0..n {
            x.swap(k, piv[k]);
        }
        for r in 1..n {
            let sum: f64 = (0..r).map(|c| a[r * s + c] * x[c]).sum();
            x[r] -= sum;
        }
        for r in (0..n).rev() {
            let sum: f64 = (r + 1..n).map(|c| a[r * s + c] * x[c]).sum();
            x[r] = (x[r] - sum) / a[r * s + r];
        }
    }

    /// Solves `B^T x = b` in place (`x` of at least `n` entries).
    #[inline]
    pub(crate) fn solve_transposed(&self, x: &mut [f64]) {
        match self.n {
            1 => self.solve_transposed_impl(x, 1),
            2 => self.solve_transposed_impl(x, 2),
            3 => self.solve_transposed_impl(x, 3),
            4 => self.solve_transposed_impl(x, 4),
            6 => self.solve_transposed_impl(x, 6),
            10 => self.solve_transposed_impl(x, 10),
            n => self.solve_transposed_impl(x, n),
        }
    }

    #[inline(always)]
    fn solve_transposed_impl(&self, x: &mut [f64], n: usize) {
        let (a, s) = (self.a.values(), self.stride);
        let piv = self.piv.as_ref();
        let x = &mut x[..n];
        // U^T y = b.
        for r in 0..n {
            let sum: f64 = (0..r).map(|c| a[c * s + r] * x[c]).sum();
            x[r] = (x[r] - sum) / a[r * s + r];
        }
        // L^T w = y.
        for r in (0..n).rev() {
            let sum: f64 = (r + 1..n).map(|c| a[c * s + r] * x[c]).sum();
            x[r] -= sum;
        }
        for k in (0..n).rev() {
            x.swap(k, piv[k]);
        }
    }

    /// Hager's estimate of `||B^{-1}||_1` (as in LAPACK `dlacon`; Higham, Accuracy and
    /// Stability of Numerical Algorithms, Sec. 15.3), with Higham's alternating-vector
    /// safeguard: a lower bound that is almost always within a factor 3 of the truth.
    #[inline]
    pub(crate) fn inverse_norm1_estimate(&self) -> f64 {
        let n = self.n;
        if n <= STACK_WORK {
            let mut work = [0.0; 3 * STACK_WORK];
            self.estimate_with(&mut work[..3 * n])
        } else {
            self.estimate_with(&mut vec![0.0; 3 * n])
        }
    }

    /// [`Self::inverse_norm1_estimate`] with three work vectors of `n` entries in `work`.
    #[inline(always)]
    fn estimate_with(&self, work: &mut [f64]) -> f64 {
        let n = self.n;
        let (x, rest) = work.split_at_mut(n);
        let (y, z) = rest.split_at_mut(n);
        x.fill(1.0 / n as f64);
        let mut est = 0.0;
        for iter in 0..5 {
            y.copy_from_slice(x);
            self.solve(y);
            let e: f64 = y.iter().map(|v| v.abs()).sum();
            if iter > 0 && e <= est {
                break;
            }
            est = e;
            for (zk, &v) in z.iter_mut().zip(y.iter()) {
                *zk = if v >= 0.0 { 1.0 } else { -1.0 };
            }
            self.solve_transposed(z);
            let (mut j, mut zmax) = (0, 0.0);
            for (k, v) in z.iter().enumerate() {
                if v.abs() > zmax {
                    zmax = v.abs();
                    j = k;
                }
            }
            let ztx: f64 = z.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            if iter > 0 && zmax <= ztx {
                break;
            }
            x.fill(0.0);
            x[j] = 1.0;
        }
        // Higham's safeguard: the alternating vector.
        for (k, bk) in y.iter_mut().enumerate() {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            *bk = s * (1.0 + k as f64 / (n as f64 - 1.0).max(1.0));
        }
        self.solve(y);
        let alt = 2.0 * y.iter().map(|v| v.abs()).sum::<f64>() / (3.0 * n as f64);
        est.max(alt)
    }
}

/// The 1-norm of the leading `n x n` block of the row-major `b` of row stride `stride`.
#[inline]
pub(crate) fn norm1(b: &[f64], n: usize, stride: usize) -> f64 {
    (0..n)
        .map(|c| (0..n).map(|r| b[r * stride + c].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(n: usize, f: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        (0..n * n).map(|k| f(k / n, k % n)).collect()
    }

    #[test]
    fn solves_both_ways_on_the_stack_and_the_heap() {
        let n = 5;
        let f = |r: usize, c: usize| {
            if r == c {
                0.1
            } else {
                1.0 / (1.0 + r as f64 + 2.0 * c as f64)
            }
        };
        let a = mat(n, f);
        let mut stack = [[0.0; 8]; 8];
        for r in 0..n {
            for c in 0..n {
                stack[r][c] = f(r, c);
            }
        }
        let heap = DenseLu::new(a.clone(), vec![0; n], n, n).unwrap();
        let small: StackLu<8> = DenseLu::new(stack, [0; 8], n, 8).unwrap();
        assert_eq!(heap.len(), small.len());
        let x0 = [1.0, -2.0, 3.0, 0.5, -1.5];
        for transposed in [false, true] {
            let mut b = [0.0; 5];
            for r in 0..n {
                b[r] = (0..n)
                    .map(|c| if transposed { a[c * n + r] } else { a[r * n + c] } * x0[c])
                    .sum();
            }
            let mut b2 = b;
            if transposed {
                heap.solve_transposed(&mut b);
                small.solve_transposed(&mut b2);
            } else {
                heap.solve(&mut b);
                small.solve(&mut b2);
            }
            // The same arithmetic whatever the storage: bit for bit.
            assert_eq!(b, b2);
            for k in 0..n {
                // Round-off: condition (~1e2) times machine epsilon, with margin.
                assert!((b[k] - x0[k]).abs() < 1e-12, "{transposed} {k} {}", b[k]);
            }
        }
    }

    #[test]
    fn condition_estimate_of_hilbert() {
        // 1-norm condition of the 6x6 Hilbert matrix is 2.907e7.
        let n = 6;
        let a = mat(n, |r, c| 1.0 / (r + c + 1) as f64);
        let lu = DenseLu::new(a.clone(), vec![0; n], n, n).unwrap();
        let k = norm1(&a, n, n) * lu.inverse_norm1_estimate();
        assert!(k > 2.907e7 / 3.0 && k <= 2.907e7 * 1.0001, "{k}");
    }

    #[test]
    fn condition_estimate_beyond_the_stack_work() {
        // A diagonal matrix: ||B^{-1}||_1 is the largest inverse entry, found exactly.
        let n = 40;
        let a = mat(n, |r, c| if r == c { 1.0 + r as f64 } else { 0.0 });
        let lu = DenseLu::new(a, vec![0; n], n, n).unwrap();
        assert_eq!(lu.inverse_norm1_estimate(), 1.0);
    }

    #[test]
    fn singular_is_none() {
        let a = mat(3, |r, _| r as f64);
        assert!(DenseLu::new(a, vec![0; 3], 3, 3).is_none());
    }
}
