//! Measured convergence orders of the order-2 MSPH value, gradient and Laplacian in 2D and 3D,
//! on uniform, jittered and graded clouds, interior and near-boundary particles apart.
//!
//! Predicted orders (see `examples/common/mod.rs::predicted`): the second-order estimate
//! reproduces quadratics, so the error is the cubic Taylor remainder, O(h^3), divided by h^m for
//! a derivative of degree m: 3, 2, 1 for value, gradient, Laplacian. On symmetric interior
//! stencils (uniform lattice, and smoothly graded clouds whose asymmetry is O(h)) the cubic
//! moments of the even weights cancel, giving 4 and 2 for value and Laplacian. Truncated
//! supports near the boundary: 3, 2, 1.
//!
//! Tolerance: the sizes here (up to 81^2 and 33^3 particles) are small enough for a fast test
//! and are partly pre-asymptotic (the interior set grows with n, and the max over randomly
//! jittered particles grows slowly with their number), so a least-squares order is accepted
//! within 0.4 below the prediction in the L2 norm and 0.7 in the max norm (the worst case
//! measured here: the graded-cloud value, 3.36 in the max norm against 4, which rises to 3.7
//! at 321^2 particles). It must not exceed the prediction by more than 1, which would mean the
//! prediction (or the measurement) is wrong.

use crate::examples_common as common;

use common::{kinds, measure, orders, predicted, Row, OUTPUTS};

fn check<const D: usize>(sizes: &[usize]) {
    let mut failures = Vec::new();
    for kind in kinds() {
        let rows: Vec<Row> = sizes
            .iter()
            .map(|&n| measure::<D>(n, kind).unwrap())
            .collect();
        for (k, name) in OUTPUTS.iter().enumerate() {
            let o = orders(&rows, k);
            let (pi, pb) = predicted(&kind, k);
            let labels = ["interior max", "interior L2", "boundary max", "boundary L2"];
            for (j, label) in labels.iter().enumerate() {
                let p = if j < 2 { pi } else { pb };
                let slack = if j % 2 == 0 { 0.7 } else { 0.4 };
                let line = format!(
                    "{D}D {} {name} {label}: measured {:.2}, predicted {p}",
                    kind.name(),
                    o[j]
                );
                eprintln!("{line}");
                if !(o[j] >= p - slack && o[j] <= p + 1.1) {
                    failures.push(line);
                }
            }
        }
        // The finest interior Laplacian error is small: 2e-2 is about twice the largest value
        // measured at these sizes (1.0e-2, 3D jittered at 33^3), and the boundary one finite.
        let last = rows.last().unwrap();
        assert!(last.laplacian.interior.l2 < 2e-2, "{}", kind.name());
        assert!(last.laplacian.boundary.max.is_finite());
    }
    assert!(
        failures.is_empty(),
        "orders out of range:\n{}",
        failures.join("\n")
    );
}

#[test]
fn orders_in_2d() {
    check::<2>(&[21, 41, 81]);
}

#[test]
fn orders_in_3d() {
    check::<3>(&[17, 25, 33]);
}
