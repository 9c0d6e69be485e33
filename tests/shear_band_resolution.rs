//! Resolution of the band after the collapse: the velocity layer at the band centre is a few
//! 1e-5 thick by 61 us (the finite element solution on the p = 5 mesh of Eq. 3.23 goes from 0
//! to 12 over y < 6e-5 at 60.6 us). The core spacing of the 442-particle layout, 2e-5, does not
//! resolve it, and an odd-even velocity mode grows there (the mode is invisible to the
//! antisymmetric first-derivative stencils of a uniform spacing); on the 442 layout refined to
//! 2000 particles (core spacing 4.4e-6) the layer is smooth and the peak plastic strain agrees
//! with the finite element one.

use msph::shear_band::layout::refined;
use msph::shear_band::run::{run, RunConfig};

fn final_state(config: RunConfig) -> (f64, f64) {
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    assert!((s.t_reached_us - 61.5).abs() < 1e-6);
    (s.odd_even_v, s.peak_plastic_strain)
}

#[test]
fn refined_layout_resolves_the_band_core() {
    let mut fine = RunConfig::paper(442).unwrap();
    fine.layout = refined(&fine.layout, 2000).unwrap();
    let (odd_even_2000, peak_2000) = final_state(fine);
    let (_, peak_fe) = final_state(RunConfig::fe(5.0).unwrap());
    eprintln!("2000 particles: odd-even amplitude of v {odd_even_2000}, peak plastic strain {peak_2000}; FE p = 5: {peak_fe}");
    // Smooth core: the largest second difference / 4 of v in y <= 0.003 is the layer's own
    // curvature, measured 0.13 (the 442 run: 8.4, v alternating between ~9 and ~21).
    assert!(odd_even_2000 < 1.0, "{odd_even_2000}");
    // Peak plastic strain at 61.5 us, at y = 0: FE p = 5 261, MSPH 2000 266 (1.8 %; the 442
    // run: 350). The centre strains at ~8e5 (nondimensional) after the collapse, so the
    // 0.014 us between the two onsets is ~2 % of it; 5 % bounds that.
    assert!(
        (peak_2000 / peak_fe - 1.0).abs() < 0.05,
        "2000 particles {peak_2000}, FE {peak_fe}"
    );
}
