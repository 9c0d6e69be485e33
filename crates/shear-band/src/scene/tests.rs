//! The scene's parsing, resolution and errors.

use super::*;
use crate::run::RunConfig;

/// The paper's scene gives Eq. 3.22 back. Tolerance: the physical constants are written to
/// 17 digits and each group is a product of at most five of them, so a few ulps.
#[test]
fn the_paper_scene_gives_eq_3_22() {
    let (_, p) = Scene::default().resolve().unwrap();
    let m = crate::Material::paper();
    let close = |a: f64, b: f64| (a - b).abs() <= 8.0 * f64::EPSILON * b.abs();
    assert!(close(p.material.rho, m.rho), "{}", p.material.rho);
    assert!(close(p.material.mu, m.mu));
    assert!(close(p.material.kappa, m.kappa));
    assert!(close(p.material.b, m.b));
    assert!(close(p.material.softening.a(), m.softening.a()));
    assert_eq!(
        (p.material.n, p.material.m, p.material.psi0),
        (m.n, m.m, m.psi0)
    );
    let ic = crate::InitialConditions::default();
    assert!(close(p.initial.theta0, ic.theta0) && close(p.initial.perturbation, ic.perturbation));
    assert!((p.scales.temperature_k - 89.6).abs() < 1e-12);
}

#[test]
fn a_key_without_its_unit_names_the_keyed_form() {
    let e = Scene::from_toml("[material]\ndensity = 7860\n", "x.toml").unwrap_err();
    assert_eq!(
        e,
        SceneError::MissingUnit {
            key: "density".into(),
            with_unit: "density_kg_m3".into()
        }
    );
    let e = Scene::from_toml("[loading]\nspeed = 1\n", "x.toml").unwrap_err();
    assert!(matches!(e, SceneError::UnknownKey { .. }), "{e}");
    let e = Scene::from_toml("[physics]\nx = 1\n", "x.toml").unwrap_err();
    assert!(e.to_string().contains("[material]"), "{e}");
}

#[test]
fn bad_values_name_the_key_and_the_fix() {
    let mut s = Scene::default();
    s.material.shear_modulus_pa = Some(-1.0);
    let e = s.resolve().unwrap_err();
    assert!(e.to_string().contains("material.shear_modulus_pa"), "{e}");
    let mut s = Scene::default();
    s.material.softening_a_per_k = Some(0.2);
    let e = s.resolve().unwrap_err();
    assert!(e.to_string().contains("vanishes"), "{e}");
    let mut s = Scene::default();
    s.initial.perturbation = Some(PerturbationShape::Gaussian);
    s.initial.perturbation_width_m = Some(1.0);
    let e = s.resolve().unwrap_err();
    assert!(e.to_string().contains("perturbation_width_m"), "{e}");
}

#[test]
fn a_resolved_scene_round_trips_through_toml() {
    let mut over = Scene::default();
    over.loading.strain_rate_per_s = Some(1000.0);
    let (resolved, p) = over.resolve().unwrap();
    let text = resolved.to_toml();
    let back = Scene::from_toml(&text, "scene.toml").unwrap();
    assert_eq!(back, resolved);
    assert_eq!(back.resolve().unwrap().1, p);
    assert!(text.contains("strain_rate_per_s = 1000.0"), "{text}");
    // The groups follow the rate (Eq. 3.12), and the run reports in the scene's units.
    assert!((p.material.rho / crate::Material::paper().rho - 4.0).abs() < 1e-12);
    let c = resolved.run_config(&p).unwrap();
    assert_eq!(c.scales.strain_rate_per_s, 1000.0);
    assert!((c.scales.t_us(1.0) - 1000.0).abs() < 1e-9);
}

#[test]
fn the_paper_scene_is_the_paper_run() {
    let (resolved, p) = Scene::default().resolve().unwrap();
    let c = resolved.run_config(&p).unwrap();
    let paper = RunConfig::paper(442).unwrap();
    assert_eq!(c.layout, paper.layout);
    assert_eq!(c.method, paper.method);
    assert_eq!(
        (c.rtol, c.atol, c.max_order),
        (paper.rtol, paper.atol, paper.max_order)
    );
    assert_eq!(c.snapshot_times_us, paper.snapshot_times_us);
    assert_eq!(c.t_end_us, paper.t_end_us);
}

#[test]
fn layout_and_particle_count_must_fit() {
    let mut s = Scene::default();
    s.numerics.particles = Some(300);
    let (r, p) = s.resolve().unwrap();
    let e = r.run_config(&p).unwrap_err();
    assert!(e.to_string().contains("198, 267, 354 or 442"), "{e}");
    let mut s = Scene::default();
    s.numerics.layout = Some(LayoutChoice::Refined);
    s.numerics.particles = Some(1000);
    let (r, p) = s.resolve().unwrap();
    assert_eq!(r.run_config(&p).unwrap().layout.len(), 1000);
    let mut s = Scene::default();
    s.numerics.layout = Some(LayoutChoice::File);
    let (r, p) = s.resolve().unwrap();
    assert!(r
        .run_config(&p)
        .unwrap_err()
        .to_string()
        .contains("layout_file"));
}

/// The physics follows the scene: zero conductivity drops conduction, `n = 0` drops `psi`,
/// `plasticity = false` leaves the elastic pair, `all_terms` keeps everything.
#[test]
fn the_scene_decides_the_fields_and_terms() {
    let per = |s: Scene| {
        let (_, p) = s.resolve().unwrap();
        (p.physics.conduction, p.physics.fields().per_particle())
    };
    assert_eq!(per(Scene::default()), (true, 5));
    let mut s = Scene::default();
    s.material.conductivity_w_m_k = Some(0.0);
    assert_eq!(per(s.clone()), (false, 5));
    s.numerics.all_terms = Some(true);
    assert_eq!(per(s), (true, 5));
    let mut s = Scene::default();
    s.material.hardening_exponent_n = Some(0.0);
    assert_eq!(per(s), (true, 4));
    let mut s = Scene::default();
    s.material.plasticity = Some(false);
    assert_eq!(per(s.clone()).1, 2);
    // Every term of the elastic problem is still the elastic pair: all_terms changes the cost,
    // never the problem.
    s.numerics.all_terms = Some(true);
    assert_eq!(per(s).1, 2);
}
