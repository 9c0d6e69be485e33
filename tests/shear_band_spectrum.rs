//! The spectrum of the linearised elastic part of the ASB model on the graded 442-particle
//! layout of Eq. 3.25: `v' = s_y / rho`, `s' = mu v_y`, with the folded MSPH operators and the
//! velocity pinned at `y = 0` and `y = 1`. A stable semi-discretisation has no eigenvalue with a
//! positive real part beyond round-off; an eigenvalue with `Re > 0` grows without physics and
//! the integrator must resolve it.

use msph::neighbours::PairSmoothing;
use msph::shear_band::layout::paper_layout;
use msph::shear_band::model::{Discretisation, ElasticPair, ShearOperators};
use msph::shear_band::Material;
use nalgebra::DMatrix;

/// The largest real part and the spectral radius of the elastic operator for a pair rule.
fn elastic_spectrum(pair: PairSmoothing) -> (f64, f64) {
    let y = paper_layout(442).unwrap();
    let n = y.len();
    // The MSPH pair of first derivatives, whose stability depends on the pair rule; with the
    // adjoint pairs (the default) the elastic part is skew-adjoint in the energy inner product
    // and the pair rule does not matter for stability (tests/shear_band_elastic_pair.rs).
    let disc = Discretisation {
        pair,
        elastic_pair: ElasticPair::Msph,
        ..Discretisation::default()
    };
    let ops = ShearOperators::new(&y, &disc).unwrap();
    let m = Material::paper();
    // Unknowns (v_0..v_{n-1}, s_0..s_{n-1}); the affine offset of v_y does not enter.
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 1..n - 1 {
        let (c, w) = ops.ds.matrix.row(i);
        for (&j, &w) in c.iter().zip(w) {
            a[(i, n + j)] = w / m.rho;
        }
    }
    for i in 0..n {
        let (c, w) = ops.dv.matrix.row(i);
        for (&j, &w) in c.iter().zip(w) {
            a[(n + i, j)] = m.mu * w;
        }
    }
    let ev = a.complex_eigenvalues();
    let max_re = ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let radius = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    (max_re, radius)
}

/// The rule the model uses by default, [`PairSmoothing::Mean`]: no eigenvalue with
/// `Re > 1e-8 rho(A)`. Why that bound: the dense Hessenberg QR computes eigenvalues of a
/// non-normal matrix to about `eps ||A|| kappa_V`; `1e-8` leaves room for an eigenvector
/// condition of `~1e7` while an instability worth the name (growth over the ~0.03 time units of
/// a run) needs `Re > ~100`, i.e. `> 1e-6 rho` here (`rho(A) ~ 1e8`).
#[test]
fn elastic_spectrum_of_the_default_rule_is_stable() {
    let rule = Discretisation::default().pair;
    let (max_re, radius) = elastic_spectrum(rule);
    eprintln!("{rule:?}: max Re = {max_re:e}, spectral radius = {radius:e}");
    assert!(
        max_re <= 1e-8 * radius,
        "{rule:?}: max Re {max_re:e} > 1e-8 x radius {radius:e}"
    );
}

/// The other rules fail on the graded layout (measured: Gather max Re = 5.5e4, Scatter
/// 6.5e4, with spectral radius 9.76e7, so `Re / rho ~ 6e-4`, far above round-off). Asserted at
/// `Re > 1e-6 rho(A)` (a growth factor above `e^1000` over a run) to document the finding;
/// run with `--nocapture` for the numbers.
#[test]
fn elastic_spectrum_of_gather_and_scatter_is_unstable() {
    for rule in [PairSmoothing::Gather, PairSmoothing::Scatter] {
        let (max_re, radius) = elastic_spectrum(rule);
        eprintln!(
            "{rule:?}: max Re = {max_re:e}, spectral radius = {radius:e}, ratio {:e}",
            max_re / radius
        );
        assert!(max_re > 1e-6 * radius, "{rule:?} is stable after all");
    }
}
