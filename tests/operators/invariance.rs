//! Invariance of the nondimensional weights `w_ij h_i^k` (k the degree of the derivative) under
//! a shift of the cloud by 100 and a scaling by 1e-6 and 1e6.
//!
//! # What round-off to expect
//! The moment system is assembled in the scaled offsets `xi = (x_j - x_i) / h_i`, so in exact
//! arithmetic the nondimensional weights do not change at all. In floating point:
//! - *Shift by s*: the shifted coordinate `x + s` is rounded to the grid of `ulp(s)` (1.4e-14
//!   for s = 100), so every offset `x_j - x_i` moves by up to `ulp(s)` (one rounding on each
//!   coordinate; the subtraction of two nearby shifted numbers is then exact), a relative
//!   perturbation `ulp(s) / h ~ eps |s| / h` of the scaled offsets, which is `2e-12` for
//!   `h = 0.01`: far above `eps`. The weights depend smoothly on the offsets with an
//!   amplification bounded by the condition of the moment matrix, so the change is of order
//!   `kappa eps (1 + |s| / h)` relative to the weights of the row.
//! - *Scale by lambda*: `x * lambda` is rounded with a relative error `eps`, an absolute error
//!   `eps |x| lambda`, so the scaled offsets move by `eps |x| / h`: the same bound as a shift
//!   by `|x|` (the distance of the cloud from the origin). Scaling by a power of two is exact
//!   and must give bit-identical nondimensional weights.
//!
//! The test asserts, row by row, `max_j |w'_ij h'^k - w_ij h^k| <= 10 kappa_i eps
//! (1 + R / h_i) sum_j |w_ij h^k|` with `R` the largest coordinate magnitude involved (`|s|`
//! plus the cloud's extent for the shift, the cloud's extent for a scaling). The factor 10
//! covers the two roundings per offset and the looseness of the condition estimate. Measured
//! (printed with `--nocapture`): the worst change is 2e-3 to 3e-2 of this bound, and the
//! changes under the shift are larger than under the scalings by about the predicted factor
//! `(|s| + 1) / 1`, i.e. they are the rounding of the shifted positions, not of the solve.
use crate::common::*;
use msph::prelude::*;

/// Per output, per particle: the (column, nondimensional weight) pairs; and the condition
/// estimates.
type Weights = (Vec<Vec<Vec<(usize, f64)>>>, Vec<f64>);

/// Builds all order-2 outputs on `p`, `v`, `h` (with an optional mirror plane at `x_0 =
/// plane`) and returns, per output, the rows as (column, nondimensional weight) lists, plus
/// the condition estimates.
fn nondimensional<const D: usize>(
    p: Vec<[f64; D]>,
    v: Vec<f64>,
    h: Vec<f64>,
    plane: Option<f64>,
) -> Weights {
    let cloud = Cloud::new(p, v, h).unwrap();
    let mut b = OperatorBuilder::new(&cloud, &GaussianPolynomial).requests(all_derivatives(D, 2));
    if let Some(x) = plane {
        b = b.mirror(MirrorPlane::new(0, x));
    }
    let ops = b.build().unwrap();
    let hs = cloud.smoothing_lengths();
    let out = all_derivatives(D, 2)
        .into_iter()
        .map(|d| {
            let w = ops.weights(d).unwrap();
            (0..cloud.len())
                .map(|i| {
                    let r = ops.pattern().row_range(i);
                    let hk = hs[i].powi(d.degree() as i32);
                    ops.pattern().col_idx()[r.clone()]
                        .iter()
                        .zip(&w[r])
                        .map(|(&j, &wj)| (j, wj * hk))
                        .collect()
                })
                .collect()
        })
        .collect();
    (out, ops.reports().iter().map(|r| r.condition).collect())
}

/// The largest row error in units of the bound; panics above 1. `exact` asks for equality.
fn compare(a: &Weights, b: &Weights, h: &[f64], reach: f64, exact: bool, what: &str) -> f64 {
    let mut worst: f64 = 0.0;
    for (k, (ra, rb)) in a.0.iter().zip(&b.0).enumerate() {
        for (i, (wa, wb)) in ra.iter().zip(rb).enumerate() {
            if exact {
                assert_eq!(wa, wb, "{what}: output {k} row {i} not bit-identical");
                continue;
            }
            // Rows as maps (a pair at the very edge of the support may enter one list and not
            // the other; its weight is ~0 there since every kernel vanishes at q = 2).
            let mut cols: Vec<usize> = wa.iter().chain(wb).map(|e| e.0).collect();
            cols.sort_unstable();
            cols.dedup();
            let get =
                |w: &[(usize, f64)], j: usize| w.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
            let scale: f64 = wa.iter().map(|e| e.1.abs()).sum();
            let bound = 10.0 * a.1[i] * f64::EPSILON * (1.0 + reach / h[i]) * scale;
            let err = cols
                .iter()
                .map(|&j| (get(wa, j) - get(wb, j)).abs())
                .fold(0.0, f64::max);
            assert!(
                err <= bound,
                "{what}: output {k} row {i}: change {err:e} > bound {bound:e}"
            );
            worst = worst.max(err / bound);
        }
    }
    worst
}

fn check<const D: usize>(n: usize, c: f64, plane: bool, seed: u64) {
    let mut rng = Rng(seed);
    let (p, v) = layout::<D>(Layout::Jittered, n, &mut rng);
    let h = smoothing(&p, c);
    let extent = p
        .iter()
        .flat_map(|x| x.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    let pl = plane.then_some(0.0);
    let base = nondimensional(p.clone(), v.clone(), h.clone(), pl);

    let s = 100.0;
    let shifted = nondimensional(
        p.iter().map(|x| x.map(|c| c + s)).collect(),
        v.clone(),
        h.clone(),
        pl.map(|x| x + s),
    );
    let r1 = compare(&base, &shifted, &h, s + extent, false, "shift by 100");

    let mut ratios = vec![r1];
    for lambda in [1e-6, 1e6] {
        let hs: Vec<f64> = h.iter().map(|x| x * lambda).collect();
        let scaled = nondimensional(
            p.iter().map(|x| x.map(|c| c * lambda)).collect(),
            v.iter().map(|x| x * lambda.powi(D as i32)).collect(),
            hs.clone(),
            pl.map(|x| x * lambda),
        );
        ratios.push(compare(
            &base,
            &scaled,
            &h,
            extent,
            false,
            &format!("scale by {lambda:e}"),
        ));
    }
    // A power of two: exact.
    let lambda = 2f64.powi(-20);
    let scaled = nondimensional(
        p.iter().map(|x| x.map(|c| c * lambda)).collect(),
        v.iter().map(|x| x * lambda.powi(D as i32)).collect(),
        h.iter().map(|x| x * lambda).collect(),
        pl.map(|x| x * lambda),
    );
    compare(&base, &scaled, &h, 0.0, true, "scale by 2^-20");
    let ratios: Vec<String> = ratios.iter().map(|r| format!("{r:.2e}")).collect();
    println!("{D}D plane={plane}: worst change / bound (shift, 1e-6, 1e6) = {ratios:?}");
}

#[test]
fn invariance_1d() {
    check::<1>(80, 1.5, false, 1);
    check::<1>(80, 2.0, true, 2);
}

#[test]
fn invariance_2d() {
    check::<2>(12, 1.3, false, 3);
    check::<2>(12, 1.8, true, 4);
}

#[test]
fn invariance_3d() {
    check::<3>(6, 1.2, false, 5);
}

/// Operators built in a one-thread and in a two-thread rayon pool are bit-identical (pattern,
/// every weight, every report), on a cloud large enough for many parallel chunks of the
/// neighbour search (1024 particles) and of the solves (256), with mirror planes and the
/// fall-back policy in play.
#[test]
fn thread_count_does_not_change_the_operators() {
    let mut rng = Rng(77);
    let (p, v) = layout::<2>(Layout::Jittered, 90, &mut rng);
    let h = smoothing(&p, 1.2);
    let cloud = Cloud::new(p, v, h).unwrap();
    let build = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                // First derivatives and the value (which a lower order can estimate), so
                // that the fallback is in play along with the adaptive enlargement.
                OperatorBuilder::new(&cloud, &GaussianPolynomial)
                    .requests(all_derivatives(2, 1))
                    .mirror(MirrorPlane::new(0, 0.0))
                    .mirror(MirrorPlane::new(1, 0.0))
                    .pair_smoothing(PairSmoothing::Mean)
                    .on_ill_conditioned(IllConditioned::FallBack)
                    .condition_limit(500.0)
                    .build()
                    .unwrap()
            })
    };
    let (a, b) = (build(1), build(2));
    assert_eq!(a.pattern(), b.pattern());
    // Debug text, so that the NaN quality of fallen-back stencils compares equal.
    assert_eq!(format!("{:?}", a.reports()), format!("{:?}", b.reports()));
    assert!(
        a.reports().iter().any(|r| r.order < 2),
        "the test wants some fall-backs"
    );
    assert!(
        a.summary().enlarged > 0,
        "the test wants some enlarged supports"
    );
    for d in all_derivatives(2, 1) {
        let (wa, wb) = (a.weights(d).unwrap(), b.weights(d).unwrap());
        assert!(
            wa.iter().zip(wb).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{d}: weights differ between 1 and 2 threads"
        );
    }
}
