//! Kernels: normalisation by an independent quadrature, radial derivatives and the Cartesian
//! gradient and Hessian by finite differences.
//!
//! The normalisation is checked against an *iterated Cartesian* Gauss-Legendre quadrature of
//! `W(|x|, h)` over the ball `|x| <= 2h` (the support), not against the radial formula
//! `S_d int w(q) q^(d-1) dq` that [`msph::kernel::radial_normalisation`] uses: the coordinates
//! are integrated one after the other, `x_1` over `[-2h, 2h]`, `x_2` over the chord
//! `|x_2| <= sqrt(4h^2 - x_1^2)`, and so on, each with the substitution `x_k = s sin(phi)`
//! (`s` the half chord) which takes out the square-root behaviour of the inner integrals at the
//! ends of the chord, and with panels split where a line crosses the sphere `|x| = h` (the joint
//! of the cubic spline's two pieces). Each panel integrand is then smooth (or has an algebraic
//! end-point behaviour of order >= 3), and 40 Gauss points a panel integrate it to round-off.

use msph::kernel::{
    CubicSpline, GaussianPolynomial, Kernel, KernelExt, QuarticSpline, TruncatedExponential,
    KERNEL_NAMES,
};
use msph::prelude::kernel_by_name;
use std::f64::consts::PI;

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the three-term recurrence).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        out.push((z, 2.0 / ((1.0 - z * z) * dp * dp)));
    }
    out
}

/// `int over |u| <= s of g(u) du` with `u = s sin(phi)`, split at `u = +-k` for each `k` in
/// `kinks` inside `(0, s)`.
fn chord(s: f64, kinks: &[f64], gl: &[(f64, f64)], mut g: impl FnMut(f64) -> f64) -> f64 {
    if s <= 0.0 {
        return 0.0;
    }
    // Always split at u = 0: on the outermost line w(|x|) has a |x|^3 term there for the
    // kernels with odd powers of q (the cubic and quartic splines).
    let mut cuts = vec![-0.5 * PI, 0.0, 0.5 * PI];
    for &k in kinks {
        if k > 0.0 && k < s {
            let p = (k / s).asin();
            cuts.push(p);
            cuts.push(-p);
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for &(x, wt) in gl {
            let phi = mid + half * x;
            sum += half * wt * s * phi.cos() * g(s * phi.sin());
        }
    }
    sum
}

/// `int over |x| <= r of f(x) dx` in `d` dimensions by iterated chords, with kinks on the
/// spheres of radii `kink_radii`.
fn ball_integral(d: usize, r: f64, kink_radii: &[f64], f: &dyn Fn(&[f64]) -> f64) -> f64 {
    let gl = gauss_legendre(40);
    fn level(
        d: usize,
        k: usize,
        x: &mut Vec<f64>,
        r: f64,
        kinks: &[f64],
        gl: &[(f64, f64)],
        f: &dyn Fn(&[f64]) -> f64,
    ) -> f64 {
        let used: f64 = x.iter().map(|v| v * v).sum();
        let s = (r * r - used).max(0.0).sqrt();
        let ks: Vec<f64> = kinks
            .iter()
            .filter(|&&kr| kr * kr > used)
            .map(|&kr| (kr * kr - used).sqrt())
            .collect();
        chord(s, &ks, gl, |u| {
            x.push(u);
            let v = if k + 1 == d {
                f(x)
            } else {
                level(d, k + 1, x, r, kinks, gl, f)
            };
            x.pop();
            v
        })
    }
    level(d, 0, &mut Vec::with_capacity(d), r, kink_radii, &gl, f)
}

/// The NOTES.md constants `sigma_d` (for `W = sigma_d / h^d * w(q)`).
fn notes_sigma(name: &str, d: usize) -> f64 {
    let sp = PI.sqrt().powi(d as i32);
    match (name, d) {
        ("gaussian", 1) => 1.3574449833 / sp,
        ("gaussian", 2) => 1.8762884550 / sp,
        ("gaussian", 3) => 2.6420995988 / sp,
        ("exponential", 1) => 1.0482308913 / sp,
        ("exponential", 2) => 1.1008102116 / sp,
        ("exponential", 3) => 1.1851649971 / sp,
        ("quartic", 1) => 1155.0 / 1436.0,
        ("quartic", 2) => 1155.0 / (562.0 * PI),
        ("quartic", 3) => 45045.0 / (26464.0 * PI),
        ("cubic", 1) => 2.0 / 3.0,
        ("cubic", 2) => 10.0 / (7.0 * PI),
        ("cubic", 3) => 1.0 / PI,
        _ => unreachable!(),
    }
}

fn kinks(name: &str, h: f64) -> Vec<f64> {
    if name == "cubic" {
        vec![h]
    } else {
        vec![]
    }
}

/// The normalised kernel integrates to one, and the shape `w` has the NOTES.md constant, in 1D,
/// 2D and 3D, for every kernel.
///
/// Tolerances: the quadrature is converged to round-off (`quadrature_self_check` integrates
/// the volume and the second moment of the ball, with the same square-root chord ends, to
/// 1e-13); its sum of up to ~2e6 terms carries a relative round-off of order 1e-14. The integral of `W` must be 1 to `1e-12`. The NOTES constants are
/// printed to 10 significant digits (half a unit in the last place is a relative 5e-11 or
/// less), so `1/int w` must match them to `1e-10` relative; the rational constants of the
/// quartic and cubic splines to `1e-12`.
#[test]
fn normalisation_by_cartesian_quadrature() {
    let h = 0.37;
    for name in KERNEL_NAMES {
        let k = kernel_by_name(name).unwrap();
        let r = k.support() * h;
        for d in 1..=3 {
            let kr = kinks(name, h);
            let integral_w = ball_integral(d, r, &kr, &|x: &[f64]| {
                let q = x.iter().map(|v| v * v).sum::<f64>().sqrt() / h;
                k.w(q)
            }) / h.powi(d as i32);
            // `value` is `sigma / h^d * w` (checked at a few points; it recomputes sigma at every
            // call, too slow to integrate point by point), so its integral is:
            let integral_value = k.sigma(d) * integral_w;
            for x in [0.0, 0.3 * h, 1.1 * h, 1.9 * h] {
                let v = match d {
                    1 => k.value(&[x], h),
                    2 => k.value(&[0.6 * x, 0.8 * x], h),
                    _ => k.value(&[0.48 * x, 0.6 * x, 0.64 * x], h),
                };
                let expect = k.sigma(d) / h.powi(d as i32) * k.w(x / h);
                // Round-off of |x| (a few ulps) times |w'/w| <= 10.
                assert!(
                    (v - expect).abs() <= 1e-13 * expect.abs(),
                    "{name} {d}D value"
                );
            }
            assert!(
                (integral_value - 1.0).abs() < 1e-12,
                "{name} {d}D: int W = {integral_value:.16}"
            );
            let sigma = 1.0 / integral_w;
            let notes = notes_sigma(name, d);
            let tol = if matches!(name, "gaussian" | "exponential") {
                1e-10
            } else {
                1e-12
            };
            assert!(
                (sigma / notes - 1.0).abs() < tol,
                "{name} {d}D: quadrature sigma {sigma:.12} vs NOTES {notes:.12}"
            );
            assert!(
                (k.sigma(d) / sigma - 1.0).abs() < 1e-12,
                "{name} {d}D: Kernel::sigma {} vs quadrature {sigma}",
                k.sigma(d)
            );
        }
    }
}

/// The quadrature itself: the volume of the unit ball, and the integral of `|x|^2` over it,
/// with a kink sphere, to round-off.
#[test]
fn quadrature_self_check() {
    let vol = [2.0, PI, 4.0 * PI / 3.0];
    let r2 = [2.0 / 3.0, PI / 2.0, 4.0 * PI / 5.0];
    for d in 1..=3 {
        let v = ball_integral(d, 1.0, &[0.5], &|_| 1.0);
        let m = ball_integral(d, 1.0, &[0.5], &|x| x.iter().map(|v| v * v).sum());
        assert!((v - vol[d - 1]).abs() < 1e-13, "{d}D volume {v}");
        assert!((m - r2[d - 1]).abs() < 1e-13, "{d}D second moment {m}");
    }
}

/// The paper's printed 1D constants (Eqs. 2.15 and 3.26, six significant digits).
#[test]
fn paper_constants_in_1d() {
    let h = 0.8;
    let g = GaussianPolynomial.value(&[0.0], h) * h * PI.sqrt();
    assert!((g - 1.35744).abs() < 5e-6, "{g}");
    let e = TruncatedExponential.value(&[0.0], h) * h * PI.sqrt() / (1.0 - (-4.0f64).exp());
    assert!((e - 1.04823).abs() < 5e-6, "{e}");
}

/// Sample points in (0, 2) away from the support end and the kinks (by more than 1e-3).
fn sample_q(name: &str) -> Vec<f64> {
    (1..200)
        .map(|i| i as f64 * 0.01 - 0.003)
        .filter(|q| *q < 1.997 && (name != "cubic" || (q - 1.0f64).abs() > 1e-3))
        .collect()
}

/// `dw`, `d2w` and `dw_over_q` against central differences.
///
/// With step `e = 1e-5`, the central difference of a function `f` differs from `f'` by the
/// truncation `e^2 / 6 |f'''|` (here `|f'''| < 100`, so < 2e-9) plus the round-off
/// `eps |f| / e` (`|f| < 20`, so < 5e-10); the tolerance `1e-8` covers both. `dw` is checked
/// against differences of `w`, `d2w` against differences of `dw`; `dw_over_q` against `dw / q`
/// (round-off only) and, at `q -> 0`, against its limit `d2w(0)` (error of order `q^2`).
#[test]
fn radial_derivatives_by_finite_differences() {
    let e = 1e-5;
    for name in KERNEL_NAMES {
        let k = kernel_by_name(name).unwrap();
        for q in sample_q(name) {
            let fd1 = (k.w(q + e) - k.w(q - e)) / (2.0 * e);
            let fd2 = (k.dw(q + e) - k.dw(q - e)) / (2.0 * e);
            assert!(
                (k.dw(q) - fd1).abs() < 1e-8,
                "{name} dw({q}): {} vs {fd1}",
                k.dw(q)
            );
            assert!(
                (k.d2w(q) - fd2).abs() < 1e-8,
                "{name} d2w({q}): {} vs {fd2}",
                k.d2w(q)
            );
            let g = k.dw_over_q(q);
            assert!(
                (g - k.dw(q) / q).abs() < 1e-12 * (1.0 + g.abs()) / q,
                "{name} dw_over_q({q})"
            );
        }
        // The limit: w'/q -> w''(0) with an error of order q^2 for the Gaussian and the
        // exponential, of order q for the splines (w'/q = -3 + 9q/4 for the cubic,
        // w''(0) + 3q + ... for the quartic: both have a q^3 term, |x|^3 at the origin).
        for q in [0.0, 1e-9, 1e-7] {
            let g = k.dw_over_q(q);
            assert!(g.is_finite(), "{name} dw_over_q({q}) = {g}");
            assert!(
                (g - k.d2w(0.0)).abs() < 1e-12 + 4.0 * q,
                "{name} dw_over_q({q}) = {g}"
            );
        }
        // Compact support: zero beyond 2.
        for q in [2.0 + 1e-12, 2.5, 10.0] {
            assert_eq!(k.w(q), 0.0, "{name} w({q})");
            assert_eq!(k.dw(q), 0.0, "{name} dw({q})");
            assert_eq!(k.dw_over_q(q), 0.0, "{name} dw_over_q({q})");
        }
    }
}

/// The test suite's one generator, stepped in place.
fn lcg(s: &mut u64) -> f64 {
    let mut r = crate::common::Rng(*s);
    let u = r.uniform();
    *s = r.0;
    u
}

/// `KernelExt::gradient` against central differences of `value`, and `hessian` against central
/// differences of `gradient`, at random points of the support in 2D and 3D (away from the
/// cubic's joint and the support end), and finite at `r = 0`.
///
/// Step `e = 1e-5 h`. In units of the kernel's scale (`W ~ sigma / h^d`, a derivative of
/// order k ~ `sigma / h^(d+k)`) the truncation is `(e/h)^2 / 6 * |w'''| < 2e-9` and the
/// round-off `eps |w| h / e < 5e-10`: the tolerance is `1e-8 sigma / h^(d+k)`.
#[test]
fn cartesian_derivatives_by_finite_differences() {
    fn check<const D: usize>(k: &dyn Kernel, name: &str, seed: u64) {
        let h: f64 = 0.3;
        let e = 1e-5 * h;
        let scale = k.sigma(D) / h.powi(D as i32);
        let mut s = seed;
        let mut tested = 0;
        while tested < 200 {
            let x: [f64; D] = std::array::from_fn(|_| (lcg(&mut s) * 2.0 - 1.0) * 2.0 * h);
            let q = x.iter().map(|v| v * v).sum::<f64>().sqrt() / h;
            if !(1e-3..=1.99).contains(&q) || (name == "cubic" && (q - 1.0).abs() < 1e-2) {
                continue;
            }
            tested += 1;
            let g = k.gradient(&x, h);
            let hs = k.hessian(&x, h);
            for a in 0..D {
                let (mut xp, mut xm) = (x, x);
                xp[a] += e;
                xm[a] -= e;
                let fd = (k.value(&xp, h) - k.value(&xm, h)) / (2.0 * e);
                assert!(
                    (g[a] - fd).abs() < 1e-8 * scale / h,
                    "{name} {D}D gradient {a} at {x:?}: {} vs {fd}",
                    g[a]
                );
                let (gp, gm) = (k.gradient(&xp, h), k.gradient(&xm, h));
                for b in 0..D {
                    let fd2 = (gp[b] - gm[b]) / (2.0 * e);
                    assert!(
                        (hs[a][b] - fd2).abs() < 1e-8 * scale / (h * h),
                        "{name} {D}D hessian {a}{b} at {x:?}: {} vs {fd2}",
                        hs[a][b]
                    );
                }
            }
        }
        // At r = 0: zero gradient, Hessian sigma / h^(d+2) w''(0) I, and the Hessian the limit of
        // the differences of the gradient about 0.
        let zero = [0.0; D];
        assert_eq!(k.gradient(&zero, h), [0.0; D]);
        let h0 = k.hessian(&zero, h);
        for a in 0..D {
            let (mut xp, mut xm) = (zero, zero);
            xp[a] += e;
            xm[a] -= e;
            let (gp, gm) = (k.gradient(&xp, h), k.gradient(&xm, h));
            for b in 0..D {
                assert!(h0[a][b].is_finite());
                let expect = if a == b {
                    k.sigma(D) / h.powi(D as i32 + 2) * k.d2w(0.0)
                } else {
                    0.0
                };
                assert!((h0[a][b] - expect).abs() < 1e-12 * scale / (h * h));
                // The splines' Hessians are only continuous at 0 (w'/q = w''(0) + c q with
                // c = 9/4 for the cubic, 3 for the quartic): their differences carry an error
                // c e/h <= 3e-5 there.
                let fd2 = (gp[b] - gm[b]) / (2.0 * e);
                let tol = if matches!(name, "cubic" | "quartic") {
                    5e-5
                } else {
                    1e-8
                };
                assert!(
                    (h0[a][b] - fd2).abs() < tol * scale / (h * h),
                    "{name} {D}D at 0: {} vs {fd2}",
                    h0[a][b]
                );
            }
        }
    }
    let kernels: [(&dyn Kernel, &str); 4] = [
        (&GaussianPolynomial, "gaussian"),
        (&TruncatedExponential, "exponential"),
        (&QuarticSpline, "quartic"),
        (&CubicSpline, "cubic"),
    ];
    for (i, (k, name)) in kernels.into_iter().enumerate() {
        check::<2>(k, name, 11 + i as u64);
        check::<3>(k, name, 101 + i as u64);
    }
}

/// The combined `w_dw_over_q_d2w` gives the three separate values bit for bit (the operators'
/// weights, and with them the 1D shear band's results, are pinned to them): at 0, inside the
/// support, on its edge and beyond.
#[test]
fn combined_derivatives_equal_the_separate_ones() {
    for name in KERNEL_NAMES {
        let k = kernel_by_name(name).expect("known");
        let mut qs = vec![0.0, 1e-9, k.support(), k.support() + 0.5];
        qs.extend(sample_q(name));
        for q in qs {
            let (w, g, d2) = k.w_dw_over_q_d2w(q);
            assert_eq!(
                (w.to_bits(), g.to_bits(), d2.to_bits()),
                (
                    k.w(q).to_bits(),
                    k.dw_over_q(q).to_bits(),
                    k.d2w(q).to_bits()
                ),
                "{name} at q = {q}"
            );
        }
    }
}
