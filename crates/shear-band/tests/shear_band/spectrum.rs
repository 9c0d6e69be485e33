//! The spectrum of the linearised elastic part of the ASB model on the graded 442-particle
//! layout of Eq. 3.25: `v' = s_y / rho`, `s' = mu v_y`, with the folded MSPH operators and the
//! velocity pinned at `y = 0` and `y = 1`. A stable semi-discretisation has no eigenvalue with a
//! positive real part beyond round-off; an eigenvalue with `Re > 0` grows without physics and
//! the integrator must resolve it.

use msph::neighbours::PairSmoothing;
use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, ElasticPair, ElasticSpectrum, Scheme, ShearOperators};
use shear_band::Material;

/// The collocated pair (the paper's and the dissipative scheme's, whose pair rule, kernel and
/// `h` these tests are about); the default, staggered scheme's operators are audited in
/// `tests/shear_band/staggered.rs`.
fn collocated() -> Discretisation {
    Discretisation {
        scheme: Scheme::Collocated,
        ..Discretisation::default()
    }
}

fn spectrum(disc: &Discretisation) -> ElasticSpectrum {
    let y = paper_layout(442).unwrap();
    ShearOperators::new(&y, disc)
        .unwrap()
        .elastic_spectrum(&Material::paper())
}

/// The largest real part and the spectral radius of the elastic operator for a pair rule, with
/// the MSPH pair of first derivatives, whose stability depends on the pair rule (with the
/// adjoint pairs the elastic part is (nearly) skew-adjoint in the energy inner product;
/// tests/shear_band/elastic_pair.rs).
fn elastic_spectrum(pair: PairSmoothing) -> (f64, f64) {
    let e = spectrum(&Discretisation {
        pair,
        elastic_pair: ElasticPair::Msph,
        ..collocated()
    });
    (e.max_re, e.radius)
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

/// The kernel matters too. With the default pair ([`ElasticPair::AdjointConsistent`], Mean
/// rule) at h = 1.5 Delta the Gaussian (Eq. 2.15) and quartic kernels are stable (measured
/// max Re 3.6e-8 and 4.2e-8, round-off), but the truncated exponential (Eq. 3.26), whose
/// derivative jumps at its support edge, has an eigenvalue with Re = 188 (a growth of about 280
/// over a run; 2.2e4 at h = 2.0 Delta). The exactly skew-adjoint pair
/// [`ElasticPair::Adjoint`] is stable with every kernel: use it with the exponential kernel.
/// So is the staggered scheme's pair.
#[test]
fn elastic_spectrum_by_kernel() {
    for (kernel, stable) in [
        ("gaussian", true),
        ("quartic", true),
        ("exponential", false),
    ] {
        let e = spectrum(&Discretisation {
            kernel: kernel.into(),
            ..collocated()
        });
        eprintln!(
            "{kernel}, AdjointConsistent: {e:?}, growth over 0.03: {:e}",
            e.growth_over(0.03)
        );
        assert_eq!(e.is_stable(), stable, "{kernel}: {e:?}");
        if !stable {
            // Worth the name: amplifies by more than 10 over the run's 0.03 time units.
            assert!(e.growth_over(0.03) > 10.0, "{kernel}: {e:?}");
        }
        let skew = spectrum(&Discretisation {
            kernel: kernel.into(),
            elastic_pair: ElasticPair::Adjoint,
            ..collocated()
        });
        assert!(skew.is_stable(), "{kernel}, Adjoint: {skew:?}");
        // The staggered scheme (the default; h = Delta) with the default pair is stable with
        // every kernel, the exponential one too (measured max Re 2.3e-6, 2.6e-6, 1.7e-6
        // against radii of 2.0e8, 2.1e8, 1.1e8: round-off).
        let staggered = spectrum(&Discretisation {
            kernel: kernel.into(),
            scheme: Scheme::staggered(),
            ..Discretisation::default()
        });
        eprintln!("{kernel}, staggered: {staggered:?}");
        assert!(staggered.is_stable(), "{kernel}, staggered: {staggered:?}");
    }
}
