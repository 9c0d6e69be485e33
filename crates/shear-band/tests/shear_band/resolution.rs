//! Resolution of the band after the collapse. By 61 us the velocity jumps from 0 to ~15
//! across a layer a few 1e-5 thick at the band centre (the finite element solution on the
//! p = 5 mesh of Eq. 3.23 has v = 12 at y = 6e-5 at 60.6 us). The core spacing of the
//! 442-particle layout, 2e-5, does not resolve it: an odd-even velocity mode grows there (the
//! mode is invisible to the antisymmetric first-derivative stencils of a uniform spacing; v
//! alternates between ~9 and ~21 at 61.5 us, odd-even amplitude 8.4) and the plastic strain at
//! the centre reaches 350 at 61.5 us. On the 442 layout refined to 2000 and 4000 particles
//! (core spacings 4.4e-6 and 2.2e-6) the layer is smooth and the plastic strain at the centre
//! settles at 266 and 256 with BDF 2 (2000 particles at rtol 1e-8 and 1e-9: 264.6, 264.3), 264.3
//! and 254.5 with Radau IIA, which the test uses. The finite
//! element value on the p = 5 mesh is not as well settled: 220 to 262 over rtol 1e-7 to 1e-10
//! and BDF orders 2 to 5 (its centre elements are 3e-12 long).

use shear_band::layout::refined;
use shear_band::model::Scheme;
use shear_band::run::{run, RunConfig, TimeIntegrator};

/// `(odd-even amplitude of v in the core, peak plastic strain)` at 61.5 us on the 442 layout
/// refined to `n` particles.
fn refined_run(n: usize) -> (f64, f64) {
    let mut config = RunConfig::paper(442).unwrap();
    config.layout = refined(&config.layout, n).unwrap();
    config.discretisation_mut().unwrap().scheme = Scheme::Collocated;
    // Radau IIA: about 15 times fewer steps than BDF 2 here, the same resolved layer.
    config.integrator = TimeIntegrator::Radau;
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    assert!((s.t_reached_us - 61.5).abs() < 1e-6);
    // Resolved at every snapshot after the collapse: the rate's peak spans at least 6.0
    // intervals at half height on 2000 particles (9.4 on 4000), against the threshold of 5.
    assert!(
        s.band_under_resolved_from_us().is_none(),
        "{n}: fewest {:?}",
        s.fewest_peak_intervals()
    );
    assert_eq!(
        s.rate_peaks.len(),
        11,
        "{n}: the snapshots 60.5 ... 61.5 us"
    );
    (s.odd_even_v, s.peak_plastic_strain)
}

#[test]
fn refined_layouts_resolve_the_band_core() {
    let (odd_even_2000, peak_2000) = refined_run(2000);
    let (odd_even_4000, peak_4000) = refined_run(4000);
    eprintln!(
        "odd-even amplitude of v: {odd_even_2000} (2000), {odd_even_4000} (4000); peak plastic strain {peak_2000}, {peak_4000}"
    );
    // Smooth cores: the largest second difference / 4 of v in y <= 0.003 is the layer's own
    // curvature, measured 0.13 and 0.05 (falling with the spacing squared, roughly), against
    // 8.4 for the 442 layout.
    assert!(odd_even_2000 < 1.0, "{odd_even_2000}");
    assert!(odd_even_4000 < odd_even_2000, "{odd_even_4000}");
    // The centre's plastic strain converges: 3.7 % apart (the tolerance moves it by 0.4 %);
    // 6 % bounds that, where the under-resolved 442 run is 32 % above.
    assert!(
        (peak_2000 / peak_4000 - 1.0).abs() < 0.06,
        "{peak_2000} vs {peak_4000}"
    );
}
