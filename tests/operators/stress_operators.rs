//! The operators at their extremes: smoothing lengths from below the smallest that keeps the
//! moment matrix regular up to 4 Delta, neighbour spacing ratios up to 1e3, nearly coincident
//! particles, coordinates at 1e-9 and 1e9 scale and with large offsets, and particles with
//! fewer neighbours than the order needs.
//!
//! Each case must either build, with every weight finite and quadratics reproduced (the error
//! bound below), or return a typed [`MsphError`]; never a panic, a NaN or an infinity.
//!
//! ## The error measure and its bound
//! For a quadratic `f` (truncated to degree `p` at a particle solved at order `p`) and each requested derivative of degree `k`, the error at particle `i`
//! is `|est_i - exact_i| h_i^k / max_j |f_j|` (nondimensional: the weights scale as `h^-k`).
//! MSPH at order 2 reproduces quadratics exactly in exact arithmetic, so the error is
//! round-off of the moment solve: bounded by a modest multiple of `cond(B) * eps`, with
//! `cond(B)` the particle's 1-norm condition estimate ([`Operators::reports`]). The bound
//! asserted is `ERR_FACTOR * max(cond, 1) * eps` with `ERR_FACTOR = 1e3`: the largest ratio
//! seen over all cases below is printed (`err/(cond eps)`) and stays below 10 (the factor
//! leaves two decades for the neighbour count and the assembly sums, which add round-off
//! proportional to the number of terms, a few tens here).
//!
//! Every case prints one line (`cargo test --release --test stress_operators -- --nocapture`):
//! the case, what it gave, the largest error, the largest condition estimate.

use msph::neighbours::Ghost;
use msph::prelude::*;
use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

const ERR_FACTOR: f64 = 1e3;

/// The outcome of one case.
#[derive(Debug)]
enum Outcome {
    /// Built; largest nondimensional error, largest and smallest condition estimate.
    Ok { err: f64, cond_max: f64, ratio: f64 },
    /// The typed error.
    Err(MsphError),
}

fn reflect<const D: usize>(p: &[f64; D], plane: &MirrorPlane) -> [f64; D] {
    let mut q = *p;
    q[plane.axis] = 2.0 * plane.position - p[plane.axis];
    q
}

/// Every derivative of degree at most `order` in `D` dimensions.
fn requests_up_to(order: usize, dim: usize) -> Vec<Derivative> {
    let mut requests = vec![Derivative::Value];
    if order >= 1 {
        requests.extend((0..dim).map(Derivative::D));
    }
    if order >= 2 {
        requests.push(Derivative::Laplacian);
        for a in 0..dim {
            for b in a..dim {
                requests.push(Derivative::D2(a, b));
            }
        }
    }
    requests
}

/// A quadratic in coordinates relative to the cloud's first particle and its extent `l`,
/// truncated to degree `deg`: order p reproduces degree p exactly.
struct Quadratic<const D: usize> {
    x0: [f64; D],
    l: f64,
}

const A1: [f64; 3] = [0.7, -1.3, 0.4];
const A2: [[f64; 3]; 3] = [[3.0, 0.5, -0.25], [0.5, -2.0, 0.75], [-0.25, 0.75, 1.5]];

impl<const D: usize> Quadratic<D> {
    fn for_cloud(cloud: &Cloud<D>) -> Self {
        let x0 = cloud.positions()[0];
        let mut ext_len = 0.0f64;
        for p in cloud.positions() {
            for a in 0..D {
                ext_len = ext_len.max((p[a] - x0[a]).abs());
            }
        }
        let l = if ext_len > 0.0 { ext_len } else { 1.0 };
        Self { x0, l }
    }

    fn u(&self, p: &[f64; D]) -> [f64; D] {
        let mut u = [0.0; D];
        for a in 0..D {
            u[a] = (p[a] - self.x0[a]) / self.l;
        }
        u
    }

    fn value(&self, deg: usize, p: &[f64; D]) -> f64 {
        let u = self.u(p);
        let mut v = 1.0;
        for a in 0..D {
            if deg >= 1 {
                v += A1[a] * u[a];
            }
            for b in 0..D {
                if deg >= 2 {
                    v += 0.5 * A2[a][b] * u[a] * u[b];
                }
            }
        }
        v
    }

    fn exact(&self, deg: usize, d: Derivative, p: &[f64; D]) -> f64 {
        let (u, l) = (self.u(p), self.l);
        let q = if deg >= 2 { 1.0 } else { 0.0 };
        match d {
            Derivative::Value => self.value(deg, p),
            Derivative::D(a) => (A1[a] + q * (0..D).map(|b| A2[a][b] * u[b]).sum::<f64>()) / l,
            Derivative::D2(a, b) => q * A2[a][b] / (l * l),
            Derivative::Laplacian => q * (0..D).map(|a| A2[a][a]).sum::<f64>() / (l * l),
            Derivative::Partial(_) => unreachable!("not requested here"),
        }
    }
}

/// Builds the operators for `cloud` (order 2 unless `order` says otherwise) with the given
/// planes, checks every weight finite and the quadratic reproduction of every derivative of
/// degree <= order; panics (fails the test) on a non-finite weight or an error above the bound.
fn check<const D: usize>(
    name: &str,
    cloud: &Cloud<D>,
    kernel: &dyn Kernel,
    order: usize,
    planes: &[MirrorPlane],
    policy: IllConditioned,
) -> Outcome {
    let requests = requests_up_to(order, D);
    let built = catch_unwind(AssertUnwindSafe(|| {
        // The given h, not enlarged: these cases stress the moment system itself.
        let mut b = OperatorBuilder::new(cloud, kernel)
            .order(order)
            .support_rule(SupportRule::Given)
            .adaptive(None)
            .on_ill_conditioned(policy)
            .requests(requests.iter().copied());
        for &p in planes {
            b = b.mirror(p);
        }
        b.build()
    }));
    let ops = match built {
        Err(_) => panic!("{name}: the build panicked"),
        Ok(Err(e)) => {
            eprintln!("{name:<52} error: {e}");
            return Outcome::Err(e);
        }
        Ok(Ok(ops)) => ops,
    };
    // Positions of the extended cloud: real, then ghosts in order.
    let mut ext: Vec<[f64; D]> = cloud.positions().to_vec();
    for &Ghost { source, plane } in ops.ghosts() {
        ext.push(reflect(&cloud.positions()[source], &planes[plane]));
    }
    let poly = Quadratic::for_cloud(cloud);
    let fv: Vec<Vec<f64>> = (0..=2)
        .map(|deg| ext.iter().map(|p| poly.value(deg, p)).collect())
        .collect();
    let h = cloud.smoothing_lengths();
    let reports = ops.reports();
    let mut err = 0.0f64;
    let mut ratio = 0.0f64;
    let mut cond_max = 0.0f64;
    for r in reports {
        assert!(
            r.condition.is_finite() && r.condition >= 1.0 - 1e-12,
            "{name}: condition estimate {:?}",
            r.condition
        );
        cond_max = cond_max.max(r.condition);
    }
    for &d in &requests {
        let w = ops.raw(d).unwrap();
        assert!(
            w.values().iter().all(|v| v.is_finite()),
            "{name}: non-finite weight for {d}"
        );
        let est: Vec<Vec<f64>> = fv.iter().map(|f| w.mul_vec(f)).collect();
        for i in 0..cloud.len() {
            // Outputs above the order a particle solved at (fallback) are not exact.
            let deg = reports[i].order;
            if d.degree() > deg {
                continue;
            }
            let row = w.pattern().row(i);
            let fmax = row.iter().map(|&j| fv[deg][j].abs()).fold(0.0, f64::max);
            let e = (est[deg][i] - poly.exact(deg, d, &cloud.positions()[i])).abs()
                * h[i].powi(d.degree() as i32)
                / fmax;
            assert!(e.is_finite(), "{name}: {d} at particle {i}: error {e}");
            let bound = ERR_FACTOR * reports[i].condition.max(1.0) * f64::EPSILON;
            assert!(
                e <= bound,
                "{name}: {d} at particle {i}: error {e:e} > {bound:e} (condition {:e})",
                reports[i].condition
            );
            err = err.max(e);
            ratio = ratio.max(e / (reports[i].condition.max(1.0) * f64::EPSILON));
        }
    }
    eprintln!(
        "{name:<52} ok: max error {err:.2e}, max condition {cond_max:.2e}, err/(cond eps) {ratio:.1}"
    );
    Outcome::Ok {
        err,
        cond_max,
        ratio,
    }
}

fn cloud_1d(x: &[f64], c: f64) -> msph::Result<Cloud<1>> {
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let h = smoothing_lengths_1d(x, c)?;
    let v = volumes_1d(x, lo, hi)?;
    Cloud::new(x.iter().map(|&xi| [xi]).collect(), v, h)
}

fn uniform(n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// 1D, 41 uniform particles on [0, 1], the h factor swept from 0.4 to 4. Without mirror planes
/// an end particle sees `floor(2c)` others on one side: the three neighbours order 2 needs
/// come at `c > 1` (at `c = 1` exactly the second one sits on the support edge, where the
/// Gaussian-polynomial kernel and its derivatives vanish, so its row of B is zero: singular).
/// With mirror planes at both ends the ends see ghosts and the limit is the interior one,
/// `c > 0.5`. Asserted: every build below the limit fails with TooFewNeighbours or
/// IllConditioned, every build above it succeeds within the bound.
#[test]
fn h_factor_sweep_1d() {
    let x = uniform(41, 0.0, 1.0);
    let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)];
    for (with_planes, limit) in [(false, 1.0), (true, 0.5)] {
        let p: &[MirrorPlane] = if with_planes { &planes } else { &[] };
        let mut first_ok = None;
        for k in 0..=72 {
            let c = 0.4 + 0.05 * k as f64;
            let cloud = cloud_1d(&x, c).unwrap();
            let name = format!("1D h = {c:.2} Delta, mirrors {with_planes}");
            match check(
                &name,
                &cloud,
                &GaussianPolynomial,
                2,
                p,
                IllConditioned::Error,
            ) {
                Outcome::Ok { err, ratio, .. } => {
                    // Seen: errors to 8e-15 and ratios to 2.6 (the module docs' bound is 1e3).
                    assert!(err < 1e-13 && ratio < 10.0, "{name}: {err:e}, {ratio}");
                    first_ok.get_or_insert(c);
                    assert!(c > limit + 1e-9, "{name}: built below the limit");
                }
                Outcome::Err(e) => {
                    assert!(
                        matches!(
                            e,
                            MsphError::TooFewNeighbours { .. } | MsphError::IllConditioned { .. }
                        ),
                        "{name}: {e}"
                    );
                    assert!(c <= limit + 1e-9, "{name}: failed above the limit: {e}");
                }
            }
        }
        eprintln!("mirrors {with_planes}: smallest h factor that builds {first_ok:?}");
    }
}

/// The same sweep in 2D and 3D on lattices (h = c d_{2D}, the axis spacing), every kernel;
/// asserted: never a panic or a non-finite weight; at `c >= 1.5` every build succeeds (the
/// 3x3 (x3) block of neighbours is inside the support `2 h = 3 Delta`).
#[test]
fn h_factor_sweep_2d_3d() {
    let kernels: [(&str, Box<dyn Kernel>); 4] = [
        ("gaussian", Box::new(GaussianPolynomial)),
        ("exponential", Box::new(TruncatedExponential)),
        ("quartic", Box::new(QuarticSpline)),
        ("cubic", Box::new(CubicSpline)),
    ];
    for c in [0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0] {
        for (kn, k) in &kernels {
            let (p2, v2) = lattice::<2>(0.0, 1.0, 9);
            let h2 = smoothing_lengths_knn(&p2, c).unwrap();
            let cloud2 = Cloud::new(p2, v2, h2).unwrap();
            let o = check(
                &format!("2D 9x9 {kn} h = {c} Delta"),
                &cloud2,
                k.as_ref(),
                2,
                &[],
                IllConditioned::Error,
            );
            if c >= 1.5 {
                assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");
            }
            let (p3, v3) = lattice::<3>(0.0, 1.0, 5);
            let h3 = smoothing_lengths_knn(&p3, c).unwrap();
            let cloud3 = Cloud::new(p3, v3, h3).unwrap();
            let o = check(
                &format!("3D 5^3 {kn} h = {c} Delta"),
                &cloud3,
                k.as_ref(),
                2,
                &[],
                IllConditioned::Error,
            );
            if c >= 1.5 {
                assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");
            }
        }
    }
}

/// Spacing ratios between adjacent particles of 10, 100 and 1000: a fine uniform block
/// (spacing `d`) next to a coarse one (spacing `r d`), h by the paper's rule (the larger
/// adjacent spacing). Asserted: built within the bound or a typed error; the largest
/// condition estimate is printed.
#[test]
fn spacing_ratios_up_to_1e3() {
    for r in [10.0, 100.0, 1000.0] {
        for c in [1.5, 2.0, 4.0] {
            let d = 1e-3;
            let mut x: Vec<f64> = (0..30).map(|i| i as f64 * d).collect();
            let x_last = *x.last().unwrap();
            x.extend((1..=10).map(|k| x_last + k as f64 * r * d));
            let cloud = cloud_1d(&x, c).unwrap();
            let _ = check(
                &format!("1D spacing ratio {r:e}, h = {c} Delta"),
                &cloud,
                &GaussianPolynomial,
                2,
                &[],
                IllConditioned::Error,
            );
            let _ = check(
                &format!("1D spacing ratio {r:e}, h = {c} Delta, fallback"),
                &cloud,
                &GaussianPolynomial,
                2,
                &[],
                IllConditioned::FallBack,
            );
        }
    }
    // A geometric grading with ratio q between adjacent spacings (the total ratio q^20).
    for q in [1.1, 1.5, 2.0] {
        let mut x = vec![0.0];
        let mut s = 1.0;
        for _ in 0..20 {
            x.push(x.last().unwrap() + s);
            s *= q;
        }
        let cloud = cloud_1d(&x, 1.5).unwrap();
        let _ = check(
            &format!("1D geometric grading q = {q}, h = 1.5 Delta"),
            &cloud,
            &GaussianPolynomial,
            2,
            &[],
            IllConditioned::Error,
        );
    }
}

/// Two particles `eps_rel h` apart inside a uniform cloud: at `1e-12 h` they are distinct for
/// the neighbour search (its coincidence threshold is `1e-14 h`) and the moment matrix has two
/// nearly equal rows among enough others: it must build within the bound. At `1e-15 h` the
/// search must report CoincidentParticles naming the pair. Exactly coincident: the cloud rules
/// (smoothing_lengths_1d, volumes_1d) refuse them first.
#[test]
fn nearly_coincident_particles() {
    let mut x = uniform(21, 0.0, 1.0);
    let hmid = 1.5 * 0.05;
    x.insert(11, x[10] + 1e-12 * hmid);
    // The paper's rule would give the twin h = 1.5 * 0.05 too (larger adjacent spacing).
    let cloud = cloud_1d(&x, 1.5).unwrap();
    let o = check(
        "1D twin particles 1e-12 h apart",
        &cloud,
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::Error,
    );
    assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");

    // 2D: a lattice with one extra particle 1e-12 h from a lattice point.
    let (mut p, mut v) = lattice::<2>(0.0, 1.0, 9);
    let h0 = 1.5 * 0.125;
    p.push([0.5 + 1e-12 * h0, 0.5]);
    v.push(1e-3);
    let h = vec![h0; p.len()];
    let cloud = Cloud::new(p.clone(), v.clone(), h.clone()).unwrap();
    let o = check(
        "2D twin particles 1e-12 h apart",
        &cloud,
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::Error,
    );
    assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");

    // Closer than the search's threshold.
    let last = p.len() - 1;
    p[last] = [0.5 + 1e-15 * h0, 0.5];
    let cloud = Cloud::new(p, v, h).unwrap();
    match check(
        "2D twin particles 1e-15 h apart",
        &cloud,
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::Error,
    ) {
        Outcome::Err(MsphError::CoincidentParticles {
            particle, other, ..
        }) => {
            let pair = [particle.min(other), particle.max(other)];
            assert_eq!(pair, [40, last], "the lattice point (4, 4) is particle 40");
        }
        o => panic!("expected CoincidentParticles, got {o:?}"),
    }
    // Exactly coincident in 1D: the cloud rules refuse them.
    let mut x = uniform(11, 0.0, 1.0);
    x.push(0.5);
    assert!(matches!(
        smoothing_lengths_1d(&x, 1.5),
        Err(MsphError::CoincidentParticles { .. })
    ));
}

/// Coordinates scaled by 1e-9 and 1e9, and offset by 1e9 (spacing 1e-3: positions carry about
/// 7 significant digits of the offsets). The moment system is assembled in coordinates scaled
/// by h, so the condition and the nondimensional error must not depend on the scale: asserted
/// within the bound and the condition estimate within 1 % of the unit-scale one. With the
/// offset the error is measured against the rounded positions (the function is evaluated
/// there), so it is bounded the same way.
#[test]
fn coordinate_scales_and_offsets() {
    let base = uniform(41, 0.0, 1.0);
    let reference = match check(
        "1D unit scale",
        &cloud_1d(&base, 1.5).unwrap(),
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::Error,
    ) {
        Outcome::Ok { cond_max, .. } => cond_max,
        o => panic!("{o:?}"),
    };
    for (scale, offset) in [
        (1e-9, 0.0),
        (1e9, 0.0),
        (1e-3, 1e9),
        (1.0, 1e9),
        (1e-9, 1.0),
    ] {
        let x: Vec<f64> = base.iter().map(|&xi| offset + scale * xi).collect();
        let cloud = cloud_1d(&x, 1.5).unwrap();
        let o = check(
            &format!("1D scale {scale:e}, offset {offset:e}"),
            &cloud,
            &GaussianPolynomial,
            2,
            &[],
            IllConditioned::Error,
        );
        match o {
            Outcome::Ok { cond_max, .. } => {
                if offset == 0.0 {
                    assert!(
                        (cond_max / reference - 1.0).abs() < 1e-2,
                        "condition {cond_max} vs {reference}"
                    );
                }
            }
            o => panic!("{o:?}"),
        }
    }
    // 2D and 3D lattices at 1e-9 and 1e9.
    for scale in [1e-9, 1e9] {
        let (p, v) = lattice::<2>(0.0, scale, 7);
        let h = smoothing_lengths_knn(&p, 1.5).unwrap();
        let o = check(
            &format!("2D scale {scale:e}"),
            &Cloud::new(p, v, h).unwrap(),
            &GaussianPolynomial,
            2,
            &[],
            IllConditioned::Error,
        );
        assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");
        let (p, v) = lattice::<3>(scale, 2.0 * scale, 5);
        let h = smoothing_lengths_knn(&p, 1.5).unwrap();
        let o = check(
            &format!("3D scale {scale:e}, offset {scale:e}"),
            &Cloud::new(p, v, h).unwrap(),
            &GaussianPolynomial,
            2,
            &[],
            IllConditioned::Error,
        );
        assert!(matches!(o, Outcome::Ok { .. }), "{o:?}");
    }
}

/// Fewer neighbours than the order needs: a 2D lattice with `h = 0.4 Delta` (each particle
/// alone in its support) and a 1D pair of particles. Under IllConditioned::Error:
/// TooFewNeighbours naming particle 0 (the lowest index) with 1 neighbour against 6 (2D
/// order 2); under FallBack the order would have to drop to 0 (the Shepard value alone is
/// regular), which cannot estimate a derivative: FallBackImpossible, naming particle 0.
#[test]
fn fewer_neighbours_than_the_order_needs() {
    let (p, v) = lattice::<2>(0.0, 1.0, 6);
    // A uniform h (the knn rule would give the corners a larger one).
    let h = vec![0.4 * 0.2; p.len()];
    let cloud = Cloud::new(p, v, h).unwrap();
    for order in 0..=2 {
        let o = check(
            &format!("2D lonely particles, order {order}"),
            &cloud,
            &GaussianPolynomial,
            order,
            &[],
            IllConditioned::Error,
        );
        match (order, o) {
            (0, Outcome::Ok { .. }) => {}
            (
                _,
                Outcome::Err(MsphError::TooFewNeighbours {
                    particle: 0,
                    neighbours: 1,
                    needed,
                    ..
                }),
            ) => assert_eq!(needed, if order == 1 { 3 } else { 6 }),
            (_, o) => panic!("order {order}: {o:?}"),
        }
    }
    let o = check(
        "2D lonely particles, order 2, fallback",
        &cloud,
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::FallBack,
    );
    assert!(
        matches!(
            o,
            Outcome::Err(MsphError::FallBackImpossible { particle: 0, .. })
        ),
        "{o:?}"
    );
    // Two particles in 1D, order 2 needs 3.
    let cloud = cloud_1d(&[0.0, 1.0], 4.0).unwrap();
    match check(
        "1D two particles, order 2",
        &cloud,
        &GaussianPolynomial,
        2,
        &[],
        IllConditioned::Error,
    ) {
        // Fewer points than the basis in the whole cloud: a typed error naming a particle and
        // the fix.
        Outcome::Err(MsphError::Unservable { particle: 1, .. }) => {}
        o => panic!("{o:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Jittered 1D clouds (each particle moved by up to `jitter` of the spacing), h factor
    /// 1.05 to 4, random kernel, with or without mirror planes: built within the bound or a
    /// typed error of the moment system, never a panic or a non-finite weight.
    #[test]
    fn jittered_1d_clouds(
        n in 8usize..60,
        c in 1.05f64..4.0,
        jitter in 0.0f64..0.45,
        seed in any::<u64>(),
        kernel in 0usize..4,
        mirrors in any::<bool>(),
    ) {
        let mut state = seed | 1;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let d = 1.0 / (n - 1) as f64;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let j = if i == 0 || i == n - 1 { 0.0 } else { jitter * d * 2.0 * rnd() };
                i as f64 * d + j
            })
            .collect();
        let cloud = cloud_1d(&x, c).unwrap();
        let k: Box<dyn Kernel> = match kernel {
            0 => Box::new(GaussianPolynomial),
            1 => Box::new(TruncatedExponential),
            2 => Box::new(QuarticSpline),
            _ => Box::new(CubicSpline),
        };
        let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)];
        let p: &[MirrorPlane] = if mirrors { &planes } else { &[] };
        match check("1D jittered", &cloud, k.as_ref(), 2, p, IllConditioned::Error) {
            Outcome::Ok { .. } => {}
            Outcome::Err(e) => prop_assert!(
                matches!(e, MsphError::TooFewNeighbours { .. } | MsphError::IllConditioned { .. }),
                "{}", e
            ),
        }
    }
}
