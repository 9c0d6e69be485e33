//! The unit tests of the solvers and preconditioners.

use super::*;
use crate::sparse::CsrMatrix;
use crate::sparse::SparsityPattern;
use std::sync::Arc;

/// Upwinded convection-diffusion on an `m x m` grid: nonsymmetric, diagonally dominant.
fn convection_diffusion(m: usize, wind: f64) -> CsrMatrix {
    let n = m * m;
    let mut rows = Vec::with_capacity(n);
    let mut vals = Vec::new();
    for i in 0..n {
        let (ix, iy) = (i % m, i / m);
        let mut row = vec![(i, 4.0 + wind)];
        if ix > 0 {
            row.push((i - 1, -1.0 - wind));
        }
        if ix + 1 < m {
            row.push((i + 1, -1.0));
        }
        if iy > 0 {
            row.push((i - m, -1.0));
        }
        if iy + 1 < m {
            row.push((i + m, -1.0));
        }
        row.sort_by_key(|e| e.0);
        vals.extend(row.iter().map(|e| e.1));
        rows.push(row.iter().map(|e| e.0).collect());
    }
    CsrMatrix::new(Arc::new(SparsityPattern::from_rows(n, rows).unwrap()), vals)
}

fn check(a: &CsrMatrix, x: &[f64], b: &[f64], rtol: f64) {
    let ax = a.mul_vec(x);
    let r: f64 = ax
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(r <= rtol * dot(b, b).sqrt(), "residual {r}");
}

#[test]
fn all_solvers_and_preconditioners_converge() {
    let a = convection_diffusion(30, 2.0);
    let n = a.nrows();
    let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
    let opts = KrylovOptions {
        rtol: 1e-10,
        ..Default::default()
    };
    let precs: Vec<(&str, Box<dyn Preconditioner>)> = vec![
        ("identity", Box::new(Identity)),
        ("jacobi", Box::new(Jacobi::new(&a).unwrap())),
        ("ilu0", Box::new(Ilu0::new(&a).unwrap())),
    ];
    let mut iters = Vec::new();
    for (name, p) in &precs {
        let mut x = vec![0.0; n];
        let s = bicgstab(&a, &b, &mut x, p.as_ref(), &opts).unwrap();
        // The returned residual is the true one; allow 10x for the final recomputation.
        check(&a, &x, &b, 1e-9);
        assert!(s.residual_norm <= 1e-10 * s.rhs_norm, "{name}");
        let mut x = vec![0.0; n];
        let sg = gmres(&a, &b, &mut x, p.as_ref(), &opts).unwrap();
        check(&a, &x, &b, 1e-9);
        iters.push((name.to_string(), s.iterations, sg.iterations));
    }
    // ILU(0) must beat no preconditioning by a clear margin on this problem.
    assert!(iters[2].1 * 2 < iters[0].1, "{iters:?}");
    assert!(iters[2].2 * 2 < iters[0].2, "{iters:?}");
}

#[test]
fn ilu0_is_exact_for_a_tridiagonal_matrix() {
    // No fill for a tridiagonal matrix: ILU(0) = LU, one application solves the system.
    let n: usize = 20;
    let rows = (0..n).map(|i| (i.saturating_sub(1)..(i + 2).min(n)).collect::<Vec<_>>());
    let p = Arc::new(SparsityPattern::from_rows(n, rows).unwrap());
    let mut v = Vec::new();
    for i in 0..n {
        for &j in p.row(i) {
            v.push(if j == i {
                3.0
            } else if j < i {
                -1.0
            } else {
                -1.5
            });
        }
    }
    let a = CsrMatrix::new(p, v);
    let b: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut x = vec![0.0; n];
    Ilu0::new(&a).unwrap().apply(&b, &mut x);
    check(&a, &x, &b, 1e-14);
}

#[test]
fn errors_are_typed() {
    let p = Arc::new(SparsityPattern::from_rows(2, vec![vec![1], vec![0, 1]]).unwrap());
    let a = CsrMatrix::new(p, vec![1.0, 1.0, 1.0]);
    assert_eq!(
        Ilu0::new(&a).unwrap_err(),
        KrylovError::MissingDiagonal { row: 0 }
    );
    assert_eq!(
        Jacobi::new(&a).unwrap_err(),
        KrylovError::MissingDiagonal { row: 0 }
    );
    let a = convection_diffusion(4, 0.0);
    let mut x = vec![0.0; 3];
    assert!(matches!(
        bicgstab(&a, &[1.0; 16], &mut x, &Identity, &KrylovOptions::default()),
        Err(KrylovError::DimensionMismatch { .. })
    ));
    let mut x = vec![0.0; 16];
    let opts = KrylovOptions {
        max_iter: 1,
        rtol: 1e-14,
        ..Default::default()
    };
    assert!(matches!(
        gmres(&a, &[1.0; 16], &mut x, &Identity, &opts),
        Err(KrylovError::NotConverged { .. })
    ));
}

#[test]
fn zero_rhs_returns_at_once() {
    let a = convection_diffusion(5, 1.0);
    let mut x = vec![0.0; 25];
    let s = bicgstab(&a, &[0.0; 25], &mut x, &Identity, &KrylovOptions::default()).unwrap();
    assert_eq!(s.iterations, 0);
    assert!(x.iter().all(|&v| v == 0.0));
}

/// Upwinded convection-diffusion (`wind = -0.8`) shifted by `-2`: the unshifted matrix's
/// eigenvalues are real (each one-dimensional factor is tridiagonal with off-diagonal products
/// of one sign) and fill `3.2 +- 2 sqrt(0.2) +- 2 = [0.3, 6.1]`, so the shift puts them on both
/// sides of zero: an indefinite, nonsingular system.
fn indefinite(m: usize) -> CsrMatrix {
    let mut a = convection_diffusion(m, -0.8);
    for i in 0..a.nrows() {
        let k = a.pattern().find(i, i).unwrap();
        a.values_mut()[k] -= 2.0;
    }
    a
}

#[test]
fn bicgstab_stops_a_diverging_solve_by_twice_the_first_excess() {
    let a = indefinite(20);
    let n = a.nrows();
    let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
    let ilu = Ilu0::new(&a).unwrap();
    let mut x = vec![0.0; n];
    let opts = KrylovOptions::default().max_iter(3000);
    let e = bicgstab(&a, &b, &mut x, &ilu, &opts).unwrap_err();
    let KrylovError::Diverged {
        iteration,
        first_exceeded,
        residual,
        factor,
        ..
    } = e
    else {
        panic!("expected a divergence, got {e:?}")
    };
    assert_eq!(factor, 1e6);
    assert!(
        first_exceeded >= 1 && iteration <= 2 * first_exceeded,
        "{e:?}"
    );
    // The true residual of the iterate left in x, recomputed: it grew.
    let r0: f64 = dot(&b, &b).sqrt();
    let ax = a.mul_vec(&x);
    let rn = ax
        .iter()
        .zip(&b)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        (rn / r0 - residual).abs() <= 1e-9 * residual,
        "{rn} {r0} {residual}"
    );
    assert!(residual > 1.0, "{e:?}");
    // With the test off, the same solve runs its 3000 iterations and ends further from the
    // solution than it started (measured: relative residual 9.1e4): the stop lost nothing.
    let mut x = vec![0.0; n];
    let off = opts.clone().divergence_factor(f64::INFINITY);
    let r = bicgstab(&a, &b, &mut x, &ilu, &off);
    assert!(
        matches!(r, Err(KrylovError::NotConverged { iterations: 3000, relative_residual, .. }) if relative_residual > 1.0),
        "{r:?}"
    );
    // GMRES(50) with the same ILU(0) cannot grow the residual, but stalls on this system
    // (measured: the second cycle cuts it by 2e-9): a typed stop after its first full cycle
    // without the 1 % cut.
    let mut x = vec![0.0; n];
    let r = gmres(&a, &b, &mut x, &ilu, &opts);
    assert!(
        matches!(r, Err(KrylovError::Stagnated { iteration, reduction, .. }) if iteration % 50 == 0 && reduction > 0.99),
        "{r:?}"
    );
}

/// The cyclic shift `A e_j = e_{j+1 mod n}` with `b = e_0`: the Krylov space of dimension
/// `m < n` holds `e_1 ... e_m`, orthogonal to the solution's residual, so GMRES(m) makes no
/// progress at all (Brown, 1991) although `A` is orthogonal and perfectly conditioned.
#[test]
fn gmres_stops_a_stagnating_solve_after_one_cycle() {
    let n = 60;
    let rows = (0..n).map(|i| vec![(i + n - 1) % n]);
    let p = Arc::new(SparsityPattern::from_rows(n, rows).unwrap());
    let a = CsrMatrix::new(p, vec![1.0; n]);
    let mut b = vec![0.0; n];
    b[0] = 1.0;
    let mut x = vec![0.0; n];
    let opts = KrylovOptions::default().restart(20);
    let e = gmres(&a, &b, &mut x, &Identity, &opts).unwrap_err();
    let KrylovError::Stagnated {
        iteration,
        residual,
        reduction,
        limit,
        ..
    } = e
    else {
        panic!("expected a stagnation, got {e:?}")
    };
    // One full cycle of 20, no reduction at all (to round-off).
    assert_eq!(iteration, 20);
    assert!((residual - 1.0).abs() < 1e-12 && (reduction - 1.0).abs() < 1e-12);
    assert_eq!(limit, 0.99);
    // A cycle as long as the system solves it exactly; the stop does not fire on progress.
    let mut x = vec![0.0; n];
    let s = gmres(&a, &b, &mut x, &Identity, &opts.clone().restart(n)).unwrap();
    assert!(s.iterations <= n && s.residual_norm <= 1e-10);
    // Turned off, the stagnating solve runs to the iteration limit.
    let mut x = vec![0.0; n];
    let off = opts.stagnation_ratio(f64::INFINITY).max_iter(200);
    assert!(matches!(
        gmres(&a, &b, &mut x, &Identity, &off),
        Err(KrylovError::NotConverged {
            iterations: 200,
            ..
        })
    ));
}

#[test]
fn stop_options_are_checked() {
    let a = convection_diffusion(4, 0.0);
    let mut x = vec![0.0; 16];
    for opts in [
        KrylovOptions::default().divergence_factor(0.5),
        KrylovOptions::default().stagnation_ratio(0.0),
        KrylovOptions::default().divergence_factor(f64::NAN),
    ] {
        assert!(matches!(
            bicgstab(&a, &[1.0; 16], &mut x, &Identity, &opts),
            Err(KrylovError::BadOption { .. })
        ));
        assert!(matches!(
            gmres(&a, &[1.0; 16], &mut x, &Identity, &opts),
            Err(KrylovError::BadOption { .. })
        ));
    }
}
