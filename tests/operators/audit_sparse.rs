//! The sparse audit ([`msph::audit::rightmost_eigenvalues`], [`msph::audit::spectral_radius`])
//! against the dense one ([`msph::audit::AuditMode::Dense`], exact to round-off) on a random
//! sparse nonsymmetric matrix and on the Dirichlet interior block of the MSPH Laplacian, with
//! and without a known growing mode injected.
//!
//! Tolerances: the computed eigenvalue lies within its stated bound `kappa r` of the exact one
//! to first order; the dense solve itself is exact to about `eps ||A|| kappa` (`eps ||A|| ~
//! 1e-12` here), so each comparison allows `bound + 1e-9 (1 + |lambda|)`.

use msph::audit::{
    audit, rightmost_eigenvalues, spectral_radius, AuditMode, AuditOptions, RightmostOptions,
};
use msph::boundary::Dirichlet;
use msph::prelude::{Derivative, GaussianPolynomial, OperatorBuilder};
use msph::sparse::{CsrMatrix, SparsityPattern};
use msph::validation::{unit_box, CloudKind};
use std::sync::Arc;

/// `n x n`, 8 random entries in `[-1, 1)` a row plus `-3` on the diagonal: eigenvalues fill a
/// disk around `-3` (the circular law), the hard case of many eigenvalues of nearly the same
/// real part.
fn random_sparse(n: usize, seed: u64) -> CsrMatrix {
    let mut s = seed;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let (mut rows, mut values) = (Vec::new(), Vec::new());
    for i in 0..n {
        let mut r: Vec<usize> = (0..8).map(|_| (next() % n as u64) as usize).collect();
        r.push(i);
        r.sort_unstable();
        r.dedup();
        for &j in &r {
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            values.push(u + if i == j { -3.0 } else { 0.0 });
        }
        rows.push(r);
    }
    CsrMatrix::new(
        Arc::new(SparsityPattern::from_rows(n, rows).unwrap()),
        values,
    )
}

/// The Dirichlet interior block of the order-2 Laplacian on a jittered `n x n` lattice.
fn laplacian(n: usize) -> CsrMatrix {
    let kind = CloudKind::Jittered {
        amplitude: 0.4,
        seed: 3,
    };
    let bc = unit_box::<2>(n, kind).unwrap();
    let cloud = bc.cloud(1.5).unwrap();
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    let lap = ops.matrix(Derivative::Laplacian).unwrap();
    Dirichlet::new(&lap, &bc.on_boundary).unwrap().into_matrix()
}

/// `[[a, c], [0, B]]`, `B = [[re, im], [-im, re]]`, `c` coupling the two new unknowns into
/// every 37th row: the spectrum is `a`'s and `re +- i im`.
fn inject(a: &CsrMatrix, re: f64, im: f64) -> CsrMatrix {
    let n = a.nrows();
    let (mut rows, mut values) = (Vec::new(), Vec::new());
    for i in 0..n {
        let (c, w) = a.row(i);
        let mut r = c.to_vec();
        values.extend_from_slice(w);
        if i % 37 == 0 {
            r.extend([n, n + 1]);
            values.extend([2.0, -1.0]);
        }
        rows.push(r);
    }
    rows.extend([vec![n, n + 1], vec![n, n + 1]]);
    values.extend([re, im, -im, re]);
    CsrMatrix::new(
        Arc::new(SparsityPattern::from_rows(n + 2, rows).unwrap()),
        values,
    )
}

fn dense(a: &CsrMatrix) -> msph::audit::AuditReport {
    audit(a, &AuditOptions::default().mode(AuditMode::Dense)).unwrap()
}

/// The sparse abscissa and radius agree with the dense ones within the stated bounds.
fn check(a: &CsrMatrix, count: usize) -> msph::audit::RightmostReport {
    let d = dense(a);
    let r = rightmost_eigenvalues(a, &RightmostOptions::default().count(count)).unwrap();
    let rad = spectral_radius(a, &RightmostOptions::default()).unwrap();
    eprintln!(
        "n {}: dense alpha {:.12e} radius {:.6e}; sparse alpha {:.12e} (bound {:.1e}, kappa \
         {:.2}, certified {}) radius {:.6e} (bound {:.1e}), {} solves",
        a.nrows(),
        d.spectral_abscissa,
        d.spectral_radius,
        r.spectral_abscissa,
        r.abscissa_bound,
        r.eigenvalues[0].condition,
        r.certified(),
        rad.spectral_radius,
        rad.eigenvalue.bound,
        r.solves
    );
    let slack = |x: f64| 1e-9 * (1.0 + x.abs());
    assert!(r.converged && r.abscissa_bound < 1e-6, "{r:?}");
    assert!(
        (r.spectral_abscissa - d.spectral_abscissa).abs()
            <= r.abscissa_bound + slack(d.spectral_abscissa),
        "{r:?}"
    );
    assert!(
        (r.rightmost_imag - d.rightmost_imag.abs()).abs()
            <= r.abscissa_bound + slack(d.rightmost_imag)
    );
    assert!(rad.converged);
    assert!(
        (rad.spectral_radius - d.spectral_radius).abs()
            <= rad.eigenvalue.bound + slack(d.spectral_radius),
        "{rad:?}"
    );
    r
}

#[test]
fn random_sparse_matches_dense() {
    for (n, seed) in [(600, 11), (1200, 5)] {
        check(&random_sparse(n, seed), 12);
    }
}

#[test]
fn laplacian_matches_dense() {
    let r = check(&laplacian(31), 12);
    assert!(r.abscissa_upper_bound() >= r.spectral_abscissa);
}

/// A growing pair `5 +- 30 i` injected into the Laplacian (rightmost eigenvalue otherwise
/// `-3.1`): with the default 12 eigenvalues the disk around the first shift (`13.1`, radius
/// `23.5`) does not reach the pair, and the report says so (not certified, its upper bound
/// the numerical abscissa `>= 5`); with 40 it is found to its bound, and the audit's sparse
/// path reports it as a growing mode with the dense path's numbers.
#[test]
fn injected_growing_mode_is_found() {
    let a = inject(&laplacian(31), 5.0, 30.0);
    let short = rightmost_eigenvalues(&a, &RightmostOptions::default()).unwrap();
    assert!(
        short.spectral_abscissa >= 5.0 - 1e-9 || !short.certified(),
        "{short:?}"
    );
    assert!(short.abscissa_upper_bound() >= 5.0);
    let r = check(&a, 40);
    assert!(
        (r.spectral_abscissa - 5.0).abs() <= r.abscissa_bound + 1e-9,
        "{r:?}"
    );
    assert!((r.rightmost_imag - 30.0).abs() <= r.abscissa_bound + 1e-9);
    let mut opts = AuditOptions::default().mode(AuditMode::Iterative);
    opts.rightmost.count = 40;
    let it = audit(&a, &opts).unwrap();
    let d = dense(&a);
    assert!(!it.dense && it.has_growing_mode(1e-8) && d.has_growing_mode(1e-8));
    assert!((it.spectral_abscissa - d.spectral_abscissa).abs() <= it.abscissa_bound + 1e-8);
    assert!((it.numerical_abscissa - d.numerical_abscissa).abs() <= 1e-6 * d.spectral_radius);
}

/// Bad input: a non-square or empty matrix, a non-finite entry, a shift on an eigenvalue.
#[test]
fn sparse_audit_bad_input() {
    let p = Arc::new(SparsityPattern::from_rows(3, vec![vec![0, 2]]).unwrap());
    let rect = CsrMatrix::new(p, vec![1.0, 2.0]);
    assert!(rightmost_eigenvalues(&rect, &RightmostOptions::default()).is_err());
    assert!(spectral_radius(&rect, &RightmostOptions::default()).is_err());
    let diag = |v: Vec<f64>| {
        let n = v.len();
        let p = SparsityPattern::from_rows(n, (0..n).map(|i| vec![i])).unwrap();
        CsrMatrix::new(Arc::new(p), v)
    };
    let bad = diag(vec![-1.0, f64::NAN, -3.0]);
    assert!(rightmost_eigenvalues(&bad, &RightmostOptions::default()).is_err());
    let a = diag((1..=50).map(|k| -(k as f64)).collect());
    let e = rightmost_eigenvalues(&a, &RightmostOptions::default().shift(-2.0)).unwrap_err();
    assert!(e.to_string().contains("shift"), "{e}");
    let ok = rightmost_eigenvalues(&a, &RightmostOptions::default()).unwrap();
    assert!(
        (ok.spectral_abscissa + 1.0).abs() < 1e-12 && ok.certified(),
        "{ok:?}"
    );
}
