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
