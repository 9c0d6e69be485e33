//! Radial smoothing kernels `W(r, h) = sigma_d / h^d * w(r / h)`.
//!
//! A kernel is given by its *shape* `w(q)` of the nondimensional distance `q = r / h`, with
//! compact support `q <= support()`, and its first two derivatives. From these the trait derives
//! the normalised kernel, its gradient and its Hessian in any dimension (the `W`, `W_{,alpha}` and
//! `W_{,alpha beta}` of Eq. 2.7), finite at `r = 0`.
//!
//! The kernels of the paper are [`GaussianPolynomial`] (Eq. 2.15), [`TruncatedExponential`]
//! (Eq. 3.26, with the negative exponent) and [`QuarticSpline`] (Sec. 3.4); [`CubicSpline`] is
//! the M4 B-spline of Monaghan and Lattanzio, for comparison. A user adds a kernel by
//! implementing [`Kernel`]: the normalisation comes for free by quadrature
//! ([`radial_normalisation`]).
//!
//! ```
//! use msph::kernel::{GaussianPolynomial, KernelExt};
//! let k = GaussianPolynomial;
//! // Eq. 2.15: 1.35744 / (h sqrt(pi)) at r = 0 in 1D.
//! let h = 0.5;
//! let w0 = k.value(&[0.0], h);
//! assert!((w0 - 1.3574449833 / (h * std::f64::consts::PI.sqrt())).abs() < 1e-9);
//! // The gradient is finite at r = 0 and vanishes there.
//! assert_eq!(k.gradient(&[0.0, 0.0], h), [0.0, 0.0]);
//! ```

/// The [`Kernel::max_order`] of a kernel smooth at the centre to every order: the Taylor
/// order is then limited by the basis alone (an order above the basis limit is refused by the
/// builder, naming the limit).
pub const EVERY_ORDER: usize = usize::MAX;

/// A radial kernel, described by its shape `w(q)`, `q = r / h`.
///
/// Implementations give `w`, `w'` and `w''` for `0 <= q`, zero beyond [`Kernel::support`]. The
/// MSPH moment system (Eq. 2.5) is invariant under a constant factor on `w`, so the
/// normalisation matters only to users who want `W` itself; it is exact in every dimension
/// through [`Kernel::sigma`].
pub trait Kernel: Send + Sync {
    /// A short name, as accepted by [`kernel_by_name`].
    fn name(&self) -> &'static str;
    /// The support radius in units of h: `w(q) = 0` for `q > support()`.
    fn support(&self) -> f64;
    /// The shape `w(q)`.
    fn w(&self, q: f64) -> f64;
    /// `dw/dq`.
    fn dw(&self, q: f64) -> f64;
    /// `d^2 w / dq^2`.
    fn d2w(&self, q: f64) -> f64;
    /// `w'(q) / q`, which enters the gradient and the Hessian; it must be finite at `q = 0`
    /// (where it equals `w''(0)` for a kernel with `w'(0) = 0`). The default divides for
    /// `q > 1e-6` and takes the limit `w''(0)` below, an error of order `q^2`.
    fn dw_over_q(&self, q: f64) -> f64 {
        if q > 1e-6 {
            self.dw(q) / q
        } else {
            self.d2w(0.0)
        }
    }
    /// The normalisation `sigma_d` such that `sigma_d / h^d * w(|x| / h)` integrates to one
    /// over R^d, for `dim` = 1, 2, 3. The default computes it by quadrature.
    fn sigma(&self, dim: usize) -> f64 {
        radial_normalisation(|q| self.w(q), self.support(), dim)
    }
    /// `(w(q), w'(q) / q, w''(q))` together, as the order-2 moment system needs them at every
    /// neighbour. The default calls [`Self::w`], [`Self::dw_over_q`] and [`Self::d2w`]; a kernel
    /// may share their common factors (an exponential), giving the same three values.
    fn w_dw_over_q_d2w(&self, q: f64) -> (f64, f64, f64) {
        (self.w(q), self.dw_over_q(q), self.d2w(q))
    }
    /// The highest order `k` of the radial derivatives `w_k = (q^{-1} d/dq)^k w` this kernel
    /// gives finite at every `q`, the centre included (see [`Self::radial_derivatives`]): the
    /// highest Taylor order of the paper's moment system (Eq. 2.5) with this kernel. The
    /// default, 2, is what [`Self::dw_over_q`] and [`Self::d2w`] supply; a kernel smooth at the
    /// centre to higher order overrides both methods.
    fn max_order(&self) -> usize {
        2
    }
    /// The radial derivatives `out[k] = w_k(q) = (q^{-1} d/dq)^k w(q)`, `k < out.len()` (at
    /// most [`Self::max_order`] + 1 entries): the derivatives of `w` with respect to
    /// `s = q^2 / 2`, of which every derivative `d^alpha W` of the radial kernel is made
    /// (`crate::moments::basis`). The default gives `w`, `w' / q` and `(w'' - w' / q) / q^2`
    /// (zero at `q = 0`, where it multiplies `xi_a xi_b = 0` at order 2).
    fn radial_derivatives(&self, q: f64, out: &mut [f64]) {
        let (w, g, d2) = self.w_dw_over_q_d2w(q);
        for (k, o) in out.iter_mut().enumerate() {
            *o = match k {
                0 => w,
                1 => g,
                2 if q > 0.0 => (d2 - g) / (q * q),
                _ => 0.0,
            };
        }
    }
}

/// `out[k] = (d/ds)^k [P(s) e^{-2 s}]` for the cubic `P` (coefficients lowest first) by
/// Leibniz's rule: `sum_j C(k, j) P^{(j)}(s) (-2)^{k - j} e^{-2 s}`.
fn poly_exp_derivatives(p: &[f64; 4], s: f64, out: &mut [f64]) {
    let e = (-2.0 * s).exp();
    // P^{(j)}(s), j <= 3 (a cubic).
    let dp = [
        ((p[3] * s + p[2]) * s + p[1]) * s + p[0],
        (3.0 * p[3] * s + 2.0 * p[2]) * s + p[1],
        6.0 * p[3] * s + 2.0 * p[2],
        6.0 * p[3],
    ];
    for (k, o) in out.iter_mut().enumerate() {
        let mut sum = 0.0;
        let mut binom = 1.0;
        for (j, dpj) in dp.iter().enumerate().take(k + 1) {
            sum += binom * dpj * (-2f64).powi((k - j) as i32);
            binom = binom * (k - j) as f64 / (j + 1) as f64;
        }
        *o = sum * e;
    }
}

/// The normalised kernel and its derivatives in `D` dimensions, for every [`Kernel`] (also
/// `dyn Kernel`): `W`, `W_{,alpha}` and `W_{,alpha beta}` of Eq. 2.7.
pub trait KernelExt: Kernel {
    /// The normalised kernel `W(x, h)` at offset `x` in `D` dimensions.
    fn value<const D: usize>(&self, x: &[f64; D], h: f64) -> f64 {
        let q = norm(x) / h;
        if q > self.support() {
            return 0.0;
        }
        self.sigma(D) / h.powi(D as i32) * self.w(q)
    }

    /// The gradient `dW/dx_a = sigma_d / h^(d+2) * (w'(q)/q) x_a`, zero at `x = 0`.
    fn gradient<const D: usize>(&self, x: &[f64; D], h: f64) -> [f64; D] {
        let q = norm(x) / h;
        if q > self.support() {
            return [0.0; D];
        }
        let c = self.sigma(D) / h.powi(D as i32 + 2) * self.dw_over_q(q);
        x.map(|xa| c * xa)
    }

    /// The Hessian `d^2W/dx_a dx_b = sigma_d / h^(d+2) * [ (w'/q) delta_ab + (w'' - w'/q) n_a n_b ]`
    /// with `n = x / |x|`; at `x = 0` it is `sigma_d / h^(d+2) * w''(0) * I`.
    fn hessian<const D: usize>(&self, x: &[f64; D], h: f64) -> [[f64; D]; D] {
        let r = norm(x);
        let q = r / h;
        let mut out = [[0.0; D]; D];
        if q > self.support() {
            return out;
        }
        let c = self.sigma(D) / h.powi(D as i32 + 2);
        let g = self.dw_over_q(q);
        let t = if r > 0.0 {
            (self.d2w(q) - g) / (r * r)
        } else {
            0.0
        };
        for a in 0..D {
            for b in 0..D {
                out[a][b] = c * (if a == b { g } else { 0.0 } + t * x[a] * x[b]);
            }
        }
        out
    }
}

impl<K: Kernel + ?Sized> KernelExt for K {}

/// A kernel seen as `&dyn Kernel`: implemented for every sized [`Kernel`] and for `dyn Kernel`
/// itself. The operator builder runs one compiled copy of its pipeline for every kernel
/// (`crate::monomorphic`), and this is how it reaches that copy from a generic `K`.
pub trait AsDynKernel {
    /// `self` as a trait object.
    fn as_dyn(&self) -> &dyn Kernel;
}

impl<K: Kernel> AsDynKernel for K {
    fn as_dyn(&self) -> &dyn Kernel {
        self
    }
}

impl AsDynKernel for dyn Kernel + '_ {
    fn as_dyn(&self) -> &dyn Kernel {
        self
    }
}

fn norm<const D: usize>(x: &[f64; D]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on `P_n`.
pub(crate) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p1 = z;
                p0 = 1.0;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

/// `1 / integral over R^d of w(|x|) dx = 1 / (S_d * int_0^R w(q) q^(d-1) dq)`, with `S_d` the
/// surface of the unit sphere (2, 2 pi, 4 pi), by composite Gauss-Legendre quadrature on 32
/// panels of 24 points (panel ends at every multiple of R/32, so kinks of piecewise kernels at
/// `q = 1` fall on panel ends when R = 2): exact to round-off for the kernels in this module.
///
/// # Panics
/// If `dim` is not 1, 2 or 3.
pub fn radial_normalisation(w: impl Fn(f64) -> f64, support: f64, dim: usize) -> f64 {
    let surface = match dim {
        1 => 2.0,
        2 => 2.0 * std::f64::consts::PI,
        3 => 4.0 * std::f64::consts::PI,
        _ => panic!("dimension {dim} is not 1, 2 or 3"),
    };
    let (x, wt) = gauss_legendre(24);
    let panels = 32;
    let len = support / panels as f64;
    let mut integral = 0.0;
    for p in 0..panels {
        let a = p as f64 * len;
        for (xi, wi) in x.iter().zip(&wt) {
            let q = a + 0.5 * len * (xi + 1.0);
            integral += 0.5 * len * wi * w(q) * q.powi(dim as i32 - 1);
        }
    }
    1.0 / (surface * integral)
}

/// The Gaussian-polynomial kernel of Eq. 2.15: `w(q) = (1 - q^2/4)^3 exp(-q^2)`, support 2.
///
/// It and its first two derivatives are continuous at `q = 2`. In 1D, `sigma_1 = 1.35744 /
/// sqrt(pi)` as printed in the paper.
#[derive(Clone, Copy, Debug, Default)]
pub struct GaussianPolynomial;

/// `sigma_d` for `d = 1, 2, 3` by [`radial_normalisation`], computed once per process.
fn cached_sigma(
    cell: &'static std::sync::OnceLock<[f64; 3]>,
    w: fn(f64) -> f64,
    dim: usize,
) -> f64 {
    match dim {
        1..=3 => cell.get_or_init(|| [1, 2, 3].map(|d| radial_normalisation(w, 2.0, d)))[dim - 1],
        _ => radial_normalisation(w, 2.0, dim),
    }
}

impl Kernel for GaussianPolynomial {
    fn name(&self) -> &'static str {
        "gaussian"
    }
    fn sigma(&self, dim: usize) -> f64 {
        static SIGMA: std::sync::OnceLock<[f64; 3]> = std::sync::OnceLock::new();
        cached_sigma(&SIGMA, |q| GaussianPolynomial.w(q), dim)
    }
    fn support(&self) -> f64 {
        2.0
    }
    fn w(&self, q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        let u = 1.0 - 0.25 * q * q;
        u * u * u * (-q * q).exp()
    }
    fn dw(&self, q: f64) -> f64 {
        q * self.dw_over_q(q)
    }
    fn dw_over_q(&self, q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        // w'/q = -exp(-q^2) (1 - u)^2 (3.5 - 2u), u = q^2 / 4.
        let u = 0.25 * q * q;
        -(-q * q).exp() * (1.0 - u) * (1.0 - u) * (3.5 - 2.0 * u)
    }
    fn d2w(&self, q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        // w'' = g + q g', g = w'/q = -e^{-q^2} P(u), P = (1-u)^2 (3.5 - 2u),
        // g' = q e^{-q^2} [2P + (1-u)(4.5 - 3u)].
        let u = 0.25 * q * q;
        let e = (-q * q).exp();
        let p = (1.0 - u) * (1.0 - u) * (3.5 - 2.0 * u);
        -e * p + q * q * e * (2.0 * p + (1.0 - u) * (4.5 - 3.0 * u))
    }
    fn w_dw_over_q_d2w(&self, q: f64) -> (f64, f64, f64) {
        if q >= 2.0 {
            return (0.0, 0.0, 0.0);
        }
        // The expressions of `w`, `dw_over_q` and `d2w` above, with the exponential once.
        let e = (-q * q).exp();
        let v = 1.0 - 0.25 * q * q;
        let u = 0.25 * q * q;
        let p = (1.0 - u) * (1.0 - u) * (3.5 - 2.0 * u);
        let w = v * v * v * e;
        let g = -e * (1.0 - u) * (1.0 - u) * (3.5 - 2.0 * u);
        let d2 = -e * p + q * q * e * (2.0 * p + (1.0 - u) * (4.5 - 3.0 * u));
        (w, g, d2)
    }
    /// Smooth at the centre to every order (a polynomial in `q^2` times `exp(-q^2)`); its
    /// derivatives of order 3 and more jump at the edge of the support, `q = 2`, where the
    /// kernel and its first two derivatives vanish.
    fn max_order(&self) -> usize {
        EVERY_ORDER
    }
    /// With `s = q^2 / 2`, `w = (1 - s / 2)^3 exp(-2 s)`: its derivatives in `s` by Leibniz's
    /// rule.
    fn radial_derivatives(&self, q: f64, out: &mut [f64]) {
        if q >= 2.0 {
            out.fill(0.0);
            return;
        }
        poly_exp_derivatives(&[1.0, -1.5, 0.75, -0.125], 0.5 * q * q, out);
    }
}

/// The truncated exponential kernel of Eq. 3.26: `w(q) = exp(-q^2) - exp(-4)`, support 2 (with the
/// negative exponent; see the notes on the paper). Its derivatives jump at `q = 2`. In 1D,
/// `sigma_1 = 1.04823 / sqrt(pi)` as printed.
#[derive(Clone, Copy, Debug, Default)]
pub struct TruncatedExponential;

impl Kernel for TruncatedExponential {
    fn name(&self) -> &'static str {
        "exponential"
    }
    fn sigma(&self, dim: usize) -> f64 {
        static SIGMA: std::sync::OnceLock<[f64; 3]> = std::sync::OnceLock::new();
        cached_sigma(&SIGMA, |q| TruncatedExponential.w(q), dim)
    }
    fn support(&self) -> f64 {
        2.0
    }
    fn w(&self, q: f64) -> f64 {
        if q > 2.0 {
            0.0
        } else {
            (-q * q).exp() - (-4.0f64).exp()
        }
    }
    fn dw(&self, q: f64) -> f64 {
        q * self.dw_over_q(q)
    }
    fn dw_over_q(&self, q: f64) -> f64 {
        if q > 2.0 {
            0.0
        } else {
            -2.0 * (-q * q).exp()
        }
    }
    fn d2w(&self, q: f64) -> f64 {
        if q > 2.0 {
            0.0
        } else {
            (4.0 * q * q - 2.0) * (-q * q).exp()
        }
    }
    /// Smooth at the centre to every order (the kernel jumps at the edge of its support).
    fn max_order(&self) -> usize {
        EVERY_ORDER
    }
    /// `w_0 = exp(-q^2) - exp(-4)`, `w_k = (-2)^k exp(-q^2)` for `k >= 1`.
    fn radial_derivatives(&self, q: f64, out: &mut [f64]) {
        if q > 2.0 {
            out.fill(0.0);
            return;
        }
        let e = (-q * q).exp();
        let mut c = 1.0;
        for (k, o) in out.iter_mut().enumerate() {
            *o = if k == 0 { e - (-4.0f64).exp() } else { c * e };
            c *= -2.0;
        }
    }
}

/// The modified quartic spline of Sec. 3.4: with `d = q / 2`,
/// `w = (1 - d^2)^3 (1 - 6 d^2 + 8 d^3 - 3 d^4) = (1 - d)^6 (1 + d)^3 (1 + 3 d)`, support 2.
/// Normalisation `C_1 = 1155/1436`, `C_2 = 1155/(562 pi)`, `C_3 = 45045/(26464 pi)` (for `h^-d`).
///
/// Its `8 d^3` term makes its third derivatives jump at the centre (`|x|^3` is `C^2` there):
/// the paper's moment system takes it up to order 2 ([`Kernel::max_order`]); the least-squares
/// form, which uses the kernel's values only, at any order.
#[derive(Clone, Copy, Debug, Default)]
pub struct QuarticSpline;

impl QuarticSpline {
    /// Coefficients of the polynomial in `d`, lowest first.
    const P: [f64; 11] = {
        // (1 - d^2)^3 = 1 - 3d^2 + 3d^4 - d^6 times 1 - 6d^2 + 8d^3 - 3d^4.
        let a = [1.0, 0.0, -3.0, 0.0, 3.0, 0.0, -1.0];
        let b = [1.0, 0.0, -6.0, 8.0, -3.0];
        let mut p = [0.0; 11];
        let mut i = 0;
        while i < 7 {
            let mut j = 0;
            while j < 5 {
                p[i + j] += a[i] * b[j];
                j += 1;
            }
            i += 1;
        }
        p
    };

    /// (p(d), p'(d), p''(d)) by Horner's rule.
    fn eval(d: f64) -> (f64, f64, f64) {
        let (mut p, mut dp, mut d2p) = (0.0, 0.0, 0.0);
        for &c in Self::P.iter().rev() {
            d2p = d2p * d + 2.0 * dp;
            dp = dp * d + p;
            p = p * d + c;
        }
        (p, dp, d2p)
    }
}

impl Kernel for QuarticSpline {
    fn name(&self) -> &'static str {
        "quartic"
    }
    fn support(&self) -> f64 {
        2.0
    }
    fn w(&self, q: f64) -> f64 {
        if q >= 2.0 {
            0.0
        } else {
            Self::eval(0.5 * q).0
        }
    }
    fn dw(&self, q: f64) -> f64 {
        if q >= 2.0 {
            0.0
        } else {
            0.5 * Self::eval(0.5 * q).1
        }
    }
    fn dw_over_q(&self, q: f64) -> f64 {
        if q >= 2.0 {
            return 0.0;
        }
        // p'(d) / d is a polynomial since p has no linear term: w'/q = p'(d) / (4 d).
        let d = 0.5 * q;
        let mut s = 0.0;
        for (k, &c) in Self::P.iter().enumerate().skip(2).rev() {
            s = s * d + k as f64 * c;
        }
        0.25 * s
    }
    fn d2w(&self, q: f64) -> f64 {
        if q >= 2.0 {
            0.0
        } else {
            0.25 * Self::eval(0.5 * q).2
        }
    }
    fn sigma(&self, dim: usize) -> f64 {
        use std::f64::consts::PI;
        // C_d is for h^-d with d = q/2, i.e. the same as sigma_d here.
        match dim {
            1 => 1155.0 / 1436.0,
            2 => 1155.0 / (562.0 * PI),
            3 => 45045.0 / (26464.0 * PI),
            _ => radial_normalisation(|q| self.w(q), 2.0, dim),
        }
    }
}

/// The cubic B-spline (M4) kernel: `w = 1 - 3/2 q^2 + 3/4 q^3` for `q < 1`, `(2 - q)^3 / 4` for
/// `1 <= q < 2`; `sigma = 2/3, 10/(7 pi), 1/pi` in 1, 2, 3 D. The standard kernel of SPH, here
/// for comparison. `C^2` (its `q^3` term at the centre, its pieces at `q = 1`): the paper's
/// moment system takes it up to order 2, the least-squares form at any order.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    fn name(&self) -> &'static str {
        "cubic"
    }
    fn support(&self) -> f64 {
        2.0
    }
    fn w(&self, q: f64) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            0.25 * (2.0 - q).powi(3)
        } else {
            0.0
        }
    }
    fn dw(&self, q: f64) -> f64 {
        if q < 1.0 {
            -3.0 * q + 2.25 * q * q
        } else if q < 2.0 {
            -0.75 * (2.0 - q).powi(2)
        } else {
            0.0
        }
    }
    fn dw_over_q(&self, q: f64) -> f64 {
        if q < 1.0 {
            -3.0 + 2.25 * q
        } else {
            self.dw(q) / q
        }
    }
    fn d2w(&self, q: f64) -> f64 {
        if q < 1.0 {
            -3.0 + 4.5 * q
        } else if q < 2.0 {
            1.5 * (2.0 - q)
        } else {
            0.0
        }
    }
    fn sigma(&self, dim: usize) -> f64 {
        use std::f64::consts::PI;
        match dim {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            3 => 1.0 / PI,
            _ => radial_normalisation(|q| self.w(q), 2.0, dim),
        }
    }
}

/// The kernels of this module by name: `gaussian` (Eq. 2.15), `exponential` (Eq. 3.26),
/// `quartic` (Sec. 3.4) and `cubic` (M4 B-spline).
pub fn kernel_by_name(name: &str) -> Option<Box<dyn Kernel>> {
    match name {
        "gaussian" => Some(Box::new(GaussianPolynomial)),
        "exponential" => Some(Box::new(TruncatedExponential)),
        "quartic" => Some(Box::new(QuarticSpline)),
        "cubic" => Some(Box::new(CubicSpline)),
        _ => None,
    }
}

impl<K: Kernel + ?Sized> Kernel for Box<K> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn support(&self) -> f64 {
        (**self).support()
    }
    fn w(&self, q: f64) -> f64 {
        (**self).w(q)
    }
    fn dw(&self, q: f64) -> f64 {
        (**self).dw(q)
    }
    fn d2w(&self, q: f64) -> f64 {
        (**self).d2w(q)
    }
    fn dw_over_q(&self, q: f64) -> f64 {
        (**self).dw_over_q(q)
    }
    fn sigma(&self, dim: usize) -> f64 {
        (**self).sigma(dim)
    }
    fn max_order(&self) -> usize {
        (**self).max_order()
    }
    fn radial_derivatives(&self, q: f64, out: &mut [f64]) {
        (**self).radial_derivatives(q, out)
    }
}

/// The names [`kernel_by_name`] accepts.
pub const KERNEL_NAMES: [&str; 4] = ["gaussian", "exponential", "quartic", "cubic"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre(10);
        // Exact for degree <= 19: int_{-1}^{1} x^18 = 2/19.
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(18)).sum();
        assert!((s - 2.0 / 19.0).abs() < 1e-14);
    }
}
