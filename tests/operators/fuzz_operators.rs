//! Fuzzing the operator construction from arbitrary point sets and parameters: random
//! dimension, order (including the invalid 3), kernel, smoothing lengths, volumes, mirror
//! planes (including invalid axes and non-finite positions), duplicated and nearly duplicated
//! points, coordinates from 1e-12 to 1e12 with offsets, NaN and infinity injected anywhere,
//! random requests (including invalid axes), policies and condition limits.
//!
//! The property: never a panic, and never a non-finite weight, offset or condition estimate
//! without an error. The number of cases is `MSPH_FUZZ_CASES` (default 256, a few seconds);
//! the long run used `MSPH_FUZZ_CASES=200000`.

use msph::prelude::*;
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Cases that got to a cloud, and to operators (printed every 4096 cases, to see that the
/// fuzzing reaches the build and not only the input checks).
static CLOUDS: AtomicUsize = AtomicUsize::new(0);
static BUILT: AtomicUsize = AtomicUsize::new(0);
static CASES: AtomicUsize = AtomicUsize::new(0);

fn cases() -> u32 {
    std::env::var("MSPH_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

/// xorshift64*: the case is a function of the seed proptest draws.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn special(&mut self) -> f64 {
        const S: [f64; 11] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1e-300,
            1e300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.0,
        ];
        S[self.below(S.len())]
    }
}

fn kernel(k: usize) -> Box<dyn Kernel> {
    match k {
        0 => Box::new(GaussianPolynomial),
        1 => Box::new(TruncatedExponential),
        2 => Box::new(QuarticSpline),
        _ => Box::new(CubicSpline),
    }
}

/// A drawn cloud: positions, smoothing lengths, volumes, and the scales they were drawn at.
struct DrawnCloud<const D: usize> {
    pos: Vec<[f64; D]>,
    h: Vec<f64>,
    vol: Vec<f64>,
    scale: f64,
    offset: f64,
    /// The chance of a special value in the options drawn after the cloud.
    inject: f64,
}

/// What a case asks of the builder.
struct DrawnOptions {
    order: usize,
    kernel_index: usize,
    planes: Vec<MirrorPlane>,
    requests: Vec<Derivative>,
    policy: IllConditioned,
    limit: f64,
    parities: Vec<Parity>,
}

/// The cloud of a case: mostly uniform points at a random scale and offset, some duplicates
/// and near duplicates, and now and then a special value in a position, `h` or volume.
fn draw_cloud<const D: usize>(r: &mut Rng) -> DrawnCloud<D> {
    let n = 1 + r.below(48);
    let scale = 10f64.powi(r.below(25) as i32 - 12);
    let offset = if r.chance(0.3) {
        10f64.powi(r.below(13) as i32) * (r.unit() - 0.5)
    } else {
        0.0
    };
    let inject = if r.chance(0.3) { 0.05 } else { 0.0 };
    let mut pos: Vec<[f64; D]> = Vec::with_capacity(n);
    for k in 0..n {
        let mut p = [0.0; D];
        if k > 0 && r.chance(0.1) {
            // A duplicate, or a near duplicate, of an earlier point.
            p = pos[r.below(k)];
            if r.chance(0.5) {
                let a = r.below(D);
                p[a] += scale * 10f64.powi(-(r.below(16) as i32));
            }
        } else {
            for x in p.iter_mut() {
                *x = offset + scale * r.unit();
            }
        }
        if r.chance(inject) {
            p[r.below(D)] = r.special();
        }
        pos.push(p);
    }
    let c = 0.3 + 4.0 * r.unit();
    let inject = if r.chance(0.85) { 0.0 } else { inject };
    let spacing = scale / (n as f64).powf(1.0 / D as f64);
    let per_particle = r.chance(0.5);
    let h: Vec<f64> = (0..n)
        .map(|_| {
            if r.chance(inject) {
                r.special()
            } else if per_particle {
                c * spacing * (0.2 + 2.0 * r.unit())
            } else {
                c * spacing
            }
        })
        .collect();
    let vol: Vec<f64> = (0..n)
        .map(|_| {
            if r.chance(inject) {
                r.special()
            } else {
                spacing.powi(D as i32) * (0.1 + r.unit())
            }
        })
        .collect();
    DrawnCloud {
        pos,
        h,
        vol,
        scale,
        offset,
        inject,
    }
}

/// The builder's options of a case: mostly valid parameters, so that most cases reach the
/// moment solves; invalid ones (order 3, axes >= D, requests above the order, limits <= 1) a
/// few percent each.
fn draw_options<const D: usize>(r: &mut Rng, cloud: &DrawnCloud<D>) -> DrawnOptions {
    let (inject, offset, scale) = (cloud.inject, cloud.offset, cloud.scale);
    let order = if r.chance(0.05) { 3 } else { r.below(3) };
    let kernel_index = r.below(4);
    let mut planes = Vec::new();
    for _ in 0..r.below(3) {
        let axis = if r.chance(0.05) { D } else { r.below(D) };
        let position = if r.chance(inject.max(0.02)) {
            r.special()
        } else {
            offset + scale * (r.unit() * 1.2 - 0.1)
        };
        planes.push(MirrorPlane::new(axis, position));
    }
    let mut requests = Vec::new();
    let bad_axis = if r.chance(0.05) { 1 } else { 0 };
    for _ in 0..1 + r.below(4) {
        let top = if r.chance(0.05) { 3 } else { order.min(2) + 1 };
        requests.push(match r.below(top) {
            0 => Derivative::Value,
            1 => Derivative::D(r.below(D + bad_axis)),
            _ if r.chance(0.5) => Derivative::D2(r.below(D + bad_axis), r.below(D)),
            _ => Derivative::Laplacian,
        });
    }
    let policy = if r.chance(0.5) {
        IllConditioned::Error
    } else {
        IllConditioned::FallBack
    };
    let limit = if r.chance(0.05) {
        r.special()
    } else {
        10f64.powi(1 + r.below(19) as i32)
    };
    let parities: Vec<Parity> = planes
        .iter()
        .map(|_| match r.below(3) {
            0 => Parity::Even,
            1 => Parity::Odd,
            _ => Parity::OddAbout(r.unit() * 10.0 - 5.0),
        })
        .collect();
    DrawnOptions {
        order,
        kernel_index,
        planes,
        requests,
        policy,
        limit,
        parities,
    }
}

/// Builds the case's operators; a refused cloud or build is fine, a non-finite condition
/// estimate, weight or folded operator is not (`what` describes the case in the panic).
fn check_case<const D: usize>(cloud: &DrawnCloud<D>, o: &DrawnOptions, what: &str) {
    let c = match Cloud::new(cloud.pos.clone(), cloud.vol.clone(), cloud.h.clone()) {
        Ok(c) => c,
        Err(_) => return,
    };
    CLOUDS.fetch_add(1, Ordering::Relaxed);
    let k = kernel(o.kernel_index);
    let mut b = OperatorBuilder::new(&c, k.as_ref())
        .order(o.order)
        .on_ill_conditioned(o.policy)
        .condition_limit(o.limit)
        .requests(o.requests.iter().copied());
    for &p in &o.planes {
        b = b.mirror(p);
    }
    let ops = match b.build() {
        Ok(o) => o,
        Err(_) => return,
    };
    BUILT.fetch_add(1, Ordering::Relaxed);
    for rep in ops.reports() {
        assert!(rep.condition.is_finite(), "{what}: condition {rep:?}");
    }
    for d in ops.derivatives().collect::<Vec<_>>() {
        let w = ops.raw(d).unwrap();
        assert!(
            w.values().iter().all(|v| v.is_finite()),
            "{what}: non-finite weight of {d}: {:?}, reports {:?}, h {:?}, positions {:?}",
            w.values(),
            ops.reports(),
            cloud.h,
            cloud.pos
        );
        let op = ops.operator(d, &o.parities).unwrap();
        assert!(
            op.matrix.values().iter().all(|v| v.is_finite())
                && op.offset.iter().all(|v| v.is_finite()),
            "{what}: non-finite folded operator of {d}"
        );
    }
}

/// One case in `D` dimensions from `seed`; panics (fails) on a violated property.
fn case<const D: usize>(seed: u64) {
    let mut r = Rng(seed | 1);
    let cloud = draw_cloud::<D>(&mut r);
    let o = draw_options(&mut r, &cloud);
    let what = format!(
        "seed {seed}: D {D}, n {}, scale {:e}, offset {:e}, order {}, planes {:?}, requests {:?}, policy {:?}, limit {:e}, kernel {}, volumes {:?}",
        cloud.pos.len(),
        cloud.scale,
        cloud.offset,
        o.order,
        o.planes,
        o.requests,
        o.policy,
        o.limit,
        o.kernel_index,
        cloud.vol
    );
    let result = catch_unwind(AssertUnwindSafe(|| check_case(&cloud, &o, &what)));
    let total = CASES.fetch_add(1, Ordering::Relaxed) + 1;
    if total.is_multiple_of(4096) {
        eprintln!(
            "{total} cases: {} clouds, {} built",
            CLOUDS.load(Ordering::Relaxed),
            BUILT.load(Ordering::Relaxed)
        );
    }
    if let Err(e) = result {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        panic!("{what}: panicked: {msg}");
    }
}

/// Cases the long fuzzing run found (see the report of each fix in the commit history).
#[test]
fn fuzz_regressions() {
    case::<2>(923741672548079212);
    case::<3>(12672547546995445468);
    case::<1>(17662824036124744842);
    case::<1>(10781450188185459529);
}

proptest! {
    #![proptest_config(Config { cases: cases(), failure_persistence: None, ..Config::default() })]

    #[test]
    fn fuzz_1d(seed in any::<u64>()) {
        case::<1>(seed);
    }

    #[test]
    fn fuzz_2d(seed in any::<u64>()) {
        case::<2>(seed);
    }

    #[test]
    fn fuzz_3d(seed in any::<u64>()) {
        case::<3>(seed);
    }
}
