//! The stability audit ([`msph::audit`]) and the derived operators ([`msph::derived`]) on the
//! acoustic wave `p' = -div u`, `u' = -grad p` (speed 1) in the unit square and cube with rigid
//! walls (mirror planes on every face: `p` even, the normal velocity odd), on jittered clouds.
//!
//! Three semi-discretisations: collocated MSPH (`grad` and `div` both by the moment system),
//! the energy-consistent pair (`div` the negative adjoint of `grad` in the volume inner
//! product, [`msph::derived::negative_adjoint`]), and either with the order-4 hyperviscosity
//! of [`msph::derived::hyperviscosity`] on every field. The energy is
//! `sum_i V_i (p_i^2 + |u_i|^2) / 2`, so the audit's weights are the volumes.

use msph::audit::{assemble_blocks, audit, AuditMode, AuditOptions, AuditReport, Block};
use msph::derived::{hyperviscosity, negative_adjoint, Consistency};
use msph::kernel::GaussianPolynomial;
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, OperatorBuilder};
use msph::sparse::CsrMatrix;
use msph::validation::{unit_box, CloudKind};

#[derive(Clone, Copy, PartialEq)]
enum Pair {
    Collocated,
    Adjoint,
}

/// The wave operator over `(p, u_0, .., u_{D-1})`, field by field, and its energy weights.
fn wave<const D: usize>(n: usize, pair: Pair, eps0: f64) -> (CsrMatrix, Vec<f64>) {
    let bc = unit_box::<D>(
        n,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 7,
        },
    )
    .unwrap();
    let cloud = bc.cloud(if D == 2 { 1.3 } else { 1.1 }).unwrap();
    let mut b = OperatorBuilder::new(&cloud, &GaussianPolynomial);
    for a in 0..D {
        b = b
            .mirror(MirrorPlane::new(a, 0.0))
            .mirror(MirrorPlane::new(a, 1.0));
    }
    let ops = b
        .requests((0..D).map(Derivative::D))
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    // Parities per field: p even everywhere, u_a odd across the planes normal to axis a.
    let parity = |field: usize| -> Vec<Parity> {
        (0..D)
            .flat_map(|a| {
                let odd = field == a + 1;
                let p = if odd { Parity::Odd } else { Parity::Even };
                [p, p]
            })
            .collect()
    };
    let np = bc.len();
    let vol = &bc.volumes;
    let h = cloud.smoothing_lengths().to_vec();
    let grad: Vec<CsrMatrix> = (0..D)
        .map(|a| ops.operator(Derivative::D(a), &parity(0)).unwrap().matrix)
        .collect();
    let div: Vec<CsrMatrix> = (0..D)
        .map(|a| match pair {
            Pair::Collocated => {
                ops.operator(Derivative::D(a), &parity(a + 1))
                    .unwrap()
                    .matrix
            }
            Pair::Adjoint => {
                negative_adjoint(&grad[a], vol, &vec![false; np], Consistency::None).unwrap()
            }
        })
        .collect();
    let diss: Vec<CsrMatrix> = (0..=D)
        .map(|f| {
            let lap = ops
                .operator(Derivative::Laplacian, &parity(f))
                .unwrap()
                .matrix;
            hyperviscosity(&lap, vol, &h, 4, eps0).unwrap()
        })
        .collect();
    let mut blocks = Vec::new();
    for a in 0..D {
        blocks.push(Block {
            row: 0,
            col: a + 1,
            scale: -1.0,
            matrix: &div[a],
        });
        blocks.push(Block {
            row: a + 1,
            col: 0,
            scale: -1.0,
            matrix: &grad[a],
        });
    }
    if eps0 > 0.0 {
        for (f, q) in diss.iter().enumerate() {
            blocks.push(Block {
                row: f,
                col: f,
                scale: 1.0,
                matrix: q,
            });
        }
    }
    let a = assemble_blocks(&vec![np; D + 1], &blocks).unwrap();
    let w = (0..=D).flat_map(|_| vol.iter().copied()).collect();
    (a, w)
}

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
/// `alpha = 0.21` in 2D and `0.15` in 3D against a spectral radius of 10.6 and 4.7), and the
/// order-4 hyperviscosity does not cure it (`0.15`, `0.17`): the mode is not short. The
/// energy-consistent pair is skew-adjoint in the volume inner product: `alpha` and `omega_W`
/// zero to round-off (`~1e-15`); with the hyperviscosity both are `<= 0` to round-off. The
/// bounds: `1e-12` of the radius for round-off of a dense solve of these normal or nearly
/// normal matrices, `1e-3` of it for a growth that matters.
fn check_wave<const D: usize>(n: usize) {
    let col = report::<D>(n, Pair::Collocated, 0.0);
    let col_diss = report::<D>(n, Pair::Collocated, 0.01);
    let adj = report::<D>(n, Pair::Adjoint, 0.0);
    let adj_diss = report::<D>(n, Pair::Adjoint, 0.01);
    assert!(col.has_growing_mode(1e-3) && col_diss.has_growing_mode(1e-3));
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
