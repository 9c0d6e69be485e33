//! The stability audit ([`msph::audit`]) and the derived operators ([`msph::derived`]) on the
//! acoustic wave `p' = -div u`, `u' = -grad p` (speed 1) in the unit square and cube with rigid
//! walls (mirror planes on every face: `p` even, the normal velocity odd), on jittered clouds.
//!
//! Three semi-discretisations: collocated MSPH (`grad` and `div` both by the moment system),
//! the energy-consistent pair (`div` the negative adjoint of `grad` in the volume inner
//! product, [`msph::derived::negative_adjoint`]), and either with the order-4 hyperviscosity
//! of [`msph::derived::hyperviscosity`] on every field. The energy is
//! `sum_i V_i (p_i^2 + |u_i|^2) / 2`, so the audit's weights are the volumes.

use msph::audit::{audit, AuditMode, AuditOptions, AuditReport};

#[path = "../../examples/common/wave.rs"]
mod wave;
use wave::{wave, Pair};

fn report<const D: usize>(n: usize, pair: Pair, eps0: f64) -> AuditReport {
    let (a, w) = wave::<D>(n, pair, eps0);
    let r = audit(&a, &AuditOptions::with_weights(w).mode(AuditMode::Dense)).unwrap();
    eprintln!(
        "{D}D n={n} {} eps0={eps0}: alpha {:.3e} (im {:.3e}), omega_W {:.3e}, radius {:.3e}",
        if pair == Pair::Collocated {
            "collocated"
        } else {
            "adjoint"
        },
        r.spectral_abscissa,
        r.rightmost_imag,
        r.numerical_abscissa,
        r.spectral_radius
    );
    r
}

/// The collocated MSPH pair grows on a jittered cloud with walls (a real eigenvalue, measured
/// `alpha = 0.21` in 2D and `0.15` in 3D against a spectral radius of 10.6 and 4.7). The
/// order-4 hyperviscosity, built from the default (positive, [`msph::operators::Stability`])
/// Laplacian, cures it: `alpha` zero to round-off (`~4e-15`). With the moment system's own
/// Laplacian rows, which reach into the right half-plane, it did not (`0.15`, `0.17`). The
/// energy-consistent pair is skew-adjoint in the volume inner product: `alpha` and `omega_W`
/// zero to round-off (`~1e-15`); with the hyperviscosity both are `<= 0` to round-off. The
/// bounds: `1e-12` of the radius for round-off of a dense solve of these normal or nearly
/// normal matrices, `1e-3` of it for a growth that matters.
fn check_wave<const D: usize>(n: usize) {
    let col = report::<D>(n, Pair::Collocated, 0.0);
    let col_diss = report::<D>(n, Pair::Collocated, 0.01);
    let adj = report::<D>(n, Pair::Adjoint, 0.0);
    let adj_diss = report::<D>(n, Pair::Adjoint, 0.01);
    assert!(col.has_growing_mode(1e-3));
    assert!(!col_diss.has_growing_mode(1e-12), "{col_diss:?}");
    assert!(!col.energy_stable(1e-3));
    for r in [&adj, &adj_diss] {
        assert!(!r.has_growing_mode(1e-12), "{r:?}");
        assert!(r.energy_stable(1e-12), "{r:?}");
    }
    // The dissipation moves every oscillatory eigenvalue left: the rightmost one is now real
    // (the constant pressure, conserved).
    assert!(adj.rightmost_imag.abs() > 1.0 && adj_diss.rightmost_imag.abs() < 1e-8);
}

#[test]
fn wave_2d_audit() {
    check_wave::<2>(14);
}

#[test]
fn wave_3d_audit() {
    check_wave::<3>(6);
}

/// The iterative path against the dense one on the 2D wave (588 unknowns): the numerical
/// abscissa by Lanczos agrees to its tolerance; the spectral abscissa by Arnoldi either meets
/// its residual tolerance and agrees, or says that it did not converge.
#[test]
fn iterative_audit_agrees_with_dense() {
    for (pair, eps0) in [(Pair::Collocated, 0.0), (Pair::Adjoint, 0.01)] {
        let (a, w) = wave::<2>(14, pair, eps0);
        let dense = audit(
            &a,
            &AuditOptions::with_weights(w.clone()).mode(AuditMode::Dense),
        )
        .unwrap();
        let it = audit(
            &a,
            &AuditOptions::with_weights(w).mode(AuditMode::Iterative),
        )
        .unwrap();
        eprintln!("dense {dense:?}\niterative {it:?}");
        let scale = dense.spectral_radius;
        assert!(
            (it.numerical_abscissa - dense.numerical_abscissa).abs() <= 1e-6 * scale,
            "{it:?}"
        );
        if it.spectral_residual <= 1e-8 {
            assert!(
                (it.spectral_abscissa - dense.spectral_abscissa).abs() <= 1e-6 * scale,
                "{it:?}"
            );
        } else {
            assert!(!it.converged);
        }
    }
}

/// A closure without its transpose: the dense path computes both numbers (it builds the
/// matrix column by column), the iterative one the spectral abscissa only (`NaN` for the
/// numerical one, so `energy_stable` is false: no certificate without it). Bad weights and a
/// non-square matrix are typed errors.
#[test]
fn closures_and_bad_input() {
    // u' = A u with A = diag(-1, -2, ..., -n) + a superdiagonal of 3: eigenvalues -1..-n.
    let n = 40;
    let mut apply = |x: &[f64], y: &mut [f64]| {
        for i in 0..n {
            y[i] = -((i + 1) as f64) * x[i] + if i + 1 < n { 3.0 * x[i + 1] } else { 0.0 };
        }
    };
    let dense = msph::audit::audit_fn(n, &mut apply, None, &AuditOptions::default()).unwrap();
    assert!((dense.spectral_abscissa + 1.0).abs() < 1e-10, "{dense:?}");
    assert!(dense.numerical_abscissa > 0.0); // the superdiagonal: transient growth
    let opts = AuditOptions::default().mode(AuditMode::Iterative);
    let it = msph::audit::audit_fn(n, &mut apply, None, &opts).unwrap();
    assert!(it.numerical_abscissa.is_nan() && !it.energy_stable(1e-8));
    assert!(
        (it.spectral_abscissa + 1.0).abs() < 1e-6 || !it.converged,
        "{it:?}"
    );
    let p =
        std::sync::Arc::new(msph::sparse::SparsityPattern::from_rows(3, vec![vec![0, 2]]).unwrap());
    let rect = msph::sparse::CsrMatrix::new(p, vec![1.0, 2.0]);
    assert!(audit(&rect, &AuditOptions::default()).is_err());
    let (a, _) = wave::<2>(6, Pair::Adjoint, 0.0);
    assert!(audit(&a, &AuditOptions::with_weights(vec![1.0; 3])).is_err());
    assert!(audit(&a, &AuditOptions::with_weights(vec![-1.0; a.nrows()])).is_err());
}
