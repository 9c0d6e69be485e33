//! The checks before a run: a support that spans the slab, and a growing elastic mode found by
//! the reduced eigenvalue problem, which must agree with the full one.

use shear_band::layout::paper_layout;
use shear_band::model::{Discretisation, ElasticPair, ShearOperators};
use shear_band::run::{
    fast_elastic_spectrum, preflight, sparse_elastic_spectrum, RunConfig, Warning,
};
use shear_band::Material;

/// The reduced `n x n` problem against the full `2n x 2n` one on the 442-particle layout,
/// stable (default; the staggered pair) and unstable (exponential kernel with the default pair;
/// MSPH pair with the gather rule): the radius to 1e-10 relative (both dense solves, round-off of a radius of
/// ~1e8), the verdict the same, the abscissa of an unstable case within 1 % (a well separated
/// eigenvalue; the stable cases' abscissae are round-off and only their verdict is compared).
#[test]
fn reduced_spectrum_agrees_with_the_full_one() {
    let y = paper_layout(442).unwrap();
    let m = Material::paper();
    // The reduced solve covers the elastic pair alone: compare it with the full spectrum of
    // the scheme that adds nothing to the pair.
    let collocated = Discretisation {
        scheme: shear_band::model::Scheme::Collocated,
        ..Discretisation::default()
    };
    let cases = [
        collocated.clone(),
        Discretisation {
            kernel: "exponential".into(),
            ..collocated.clone()
        },
        // Velocity held at y = 1 only (the bare stress points: the pair alone).
        Discretisation {
            scheme: shear_band::model::Scheme::Staggered {
                h_factor: shear_band::scheme::STAGGERED_H_FACTOR,
                strength: 0.0,
            },
            ..collocated.clone()
        },
        Discretisation {
            pair: msph::neighbours::PairSmoothing::Gather,
            elastic_pair: ElasticPair::Msph,
            ..collocated
        },
    ];
    for d in cases {
        let ops = ShearOperators::new(&y, &d).unwrap();
        let (full, fast) = (
            ops.elastic_spectrum(&m),
            fast_elastic_spectrum(&ops, &m).unwrap(),
        );
        eprintln!("{} {:?}: full {full:?}, reduced {fast:?}", d.kernel, d.pair);
        assert!((full.radius - fast.radius).abs() < 1e-10 * full.radius);
        assert_eq!(full.is_stable(), fast.is_stable());
        if !full.is_stable() {
            assert!((full.max_re - fast.max_re).abs() < 1e-2 * full.max_re);
        }
    }
}

/// With the collocated scheme `--kernel exponential` and the default elastic pair is warned
/// about (a growing mode), the default is not, and `--h-factor 100` is warned about as a
/// support spanning the slab; the default configuration (staggered) is not warned about.
#[test]
fn known_unstable_configurations_are_warned_about() {
    let c = RunConfig::paper(442).unwrap();
    assert!(preflight(&c, true).unwrap().is_empty());
    // The warnings are the collocated pair's (h_factor is its smoothing length; the default,
    // staggered scheme is stable with the exponential kernel: tests/shear_band/spectrum.rs).
    let mut c = c;
    c.discretisation_mut().unwrap().scheme = shear_band::model::Scheme::Collocated;
    assert!(preflight(&c, true).unwrap().is_empty());
    let mut exp = c.clone();
    exp.discretisation_mut().unwrap().kernel = "exponential".into();
    let w = preflight(&exp, true).unwrap();
    assert!(
        matches!(w[..], [Warning::GrowingMode { growth, .. }] if growth > 10.0),
        "{w:?}"
    );
    assert!(preflight(&exp, false).unwrap().is_empty());
    let mut wide = c.clone();
    wide.discretisation_mut().unwrap().h_factor = 100.0;
    let w = preflight(&wide, false).unwrap();
    assert!(matches!(w[..], [Warning::SupportSpansSlab { .. }]), "{w:?}");
    assert!(w[0].to_string().contains("--h-factor 100"), "{}", w[0]);
}

/// The sparse check (the one above `DENSE_CHECK_PARTICLES`) against the dense one on the 442
/// layout: the same verdict on the stable default and collocated pairs, and the radius bound
/// within a factor 2 above the radius. Its limit, stated by this test: the shift-invert pass
/// sees the slow modes only, and the exponential kernel's growing mode (Re 188, found by the
/// dense check) is not among them; the dense check keeps the layouts up to 1000 particles.
#[test]
fn the_sparse_check_agrees_with_the_dense_one() {
    let y = paper_layout(442).unwrap();
    let m = Material::paper();
    let collocated = Discretisation {
        scheme: shear_band::model::Scheme::Collocated,
        ..Discretisation::default()
    };
    let exponential = Discretisation {
        kernel: "exponential".into(),
        ..collocated.clone()
    };
    for d in [Discretisation::default(), collocated, exponential] {
        let model = shear_band::model::ShearBand::new(&y, m, &d).unwrap();
        let cells = msph::cloud::volumes_1d(&y, 0.0, 1.0).unwrap();
        let ops = model.operators();
        let dense = fast_elastic_spectrum(ops, &m).unwrap();
        let sparse = sparse_elastic_spectrum(ops, &m, model.velocity_cells(), &cells).unwrap();
        eprintln!(
            "{} {}: dense {dense:?}, sparse {sparse:?}",
            d.kernel,
            d.scheme.name()
        );
        assert!(sparse.radius >= dense.radius && sparse.radius < 2.0 * dense.radius);
        if d.kernel == "exponential" {
            assert!(!dense.is_stable() && sparse.max_re < dense.max_re, "{d:?}");
        } else {
            assert!(dense.is_stable() && sparse.is_stable(), "{d:?}");
        }
    }
}
