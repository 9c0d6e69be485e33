//! The committed scene files: each parses, states every physical constant with its unit, and
//! describes the paper's run of its layout.

use shear_band::run::RunConfig;
use shear_band::scene::Scene;

#[test]
fn the_paper_scenes_are_the_paper_runs() {
    for n in [198, 267, 354, 442] {
        let path = format!("scenes/paper-{n}.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let scene = Scene::from_toml(&text, &path).unwrap();
        // Every key is set in the file itself: nothing is left to a default.
        let (resolved, problem) = scene.clone().resolve().unwrap();
        let mut full = resolved.clone();
        full.numerics.layout_file = None;
        assert_eq!(scene, full, "{path} leaves a key to its default");
        let c = resolved.run_config(&problem).unwrap();
        let paper = RunConfig::paper(n).unwrap();
        assert_eq!(c.layout, paper.layout, "{path}");
        assert_eq!(c.method, paper.method, "{path}");
        // The material comes back to a few ulps (scene module docs).
        let (a, b) = (c.material, paper.material);
        for (x, y) in [(a.rho, b.rho), (a.mu, b.mu), (a.kappa, b.kappa), (a.b, b.b)] {
            assert!(
                (x - y).abs() <= 8.0 * f64::EPSILON * y.abs(),
                "{path}: {x} vs {y}"
            );
        }
    }
}

/// Every committed scene runs, in a short form: resolved, then integrated for 1 us without
/// output (the whole runs are the demo's; see the crate's README for their results).
#[test]
fn every_scene_runs_in_a_short_form() {
    let mut names: Vec<_> = std::fs::read_dir("scenes")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 7, "{names:?}");
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        let shown = path.display().to_string();
        let mut scene = Scene::from_toml(&text, &shown).unwrap();
        scene.loading.t_end_us = Some(1.0);
        scene.output.out = None;
        let (resolved, problem) = scene.resolve().unwrap();
        let mut config = resolved.run_config(&problem).unwrap();
        config.out_dir = None;
        let summary = shear_band::run::run(&config, &mut |_| {}).unwrap();
        assert!((summary.t_reached_us - 1.0).abs() < 1e-9, "{shown}");
        // What the model holds follows the scene (the demo's JSON reports these two).
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let conduction = summary.operators.contains(&"theta_yy");
        let expected = match stem {
            "adiabatic" => (5, false),
            "no-hardening" => (4, true),
            "elastic" => (2, false),
            _ => (5, true),
        };
        assert_eq!(
            (summary.unknowns_per_particle, conduction),
            expected,
            "{shown}: {:?}",
            summary.operators
        );
    }
}

/// A scene run under another name: `scenes/<name>.toml` to `t_end_us` with a snapshot there.
fn short_run(name: &str, t_end_us: f64) -> shear_band::run::RunSummary {
    let path = format!("scenes/{name}.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut scene = Scene::from_toml(&text, &path).unwrap();
    scene.loading.t_end_us = Some(t_end_us);
    scene.output.snapshot_times_us = Some(vec![t_end_us]);
    scene.output.out = None;
    let (resolved, problem) = scene.resolve().unwrap();
    let mut config = resolved.run_config(&problem).unwrap();
    config.out_dir = None;
    shear_band::run::run(&config, &mut |_| {}).unwrap()
}

/// The held face keeps the temperature of the particle at `y = H` at its initial value
/// exactly (its rate is zero), while its neighbours heat; the insulated face lets it heat
/// like them (within 1e-4 relative: the plastic heating is nearly uniform there at 5 us,
/// the elastic transient of the start not quite; measured 3e-6). The face is held
/// at the initial `theta(H)`: 0.1003 of Eq. 3.19 (the perturbation vanishes at `y = H`).
#[test]
fn the_held_face_keeps_its_temperature() {
    let held = short_run("held-face", 5.0);
    let th = &held.snapshots.last().unwrap().theta;
    let n = th.len();
    assert_eq!(th[n - 1], 0.1003);
    assert!(th[n - 2] > 0.1003 + 1e-4, "{}", th[n - 2]);
    let insulated = short_run("paper-442", 5.0);
    let ti = &insulated.snapshots.last().unwrap().theta;
    assert!(
        (ti[n - 1] - ti[n - 2]).abs() < 1e-4 * ti[n - 1],
        "{} {}",
        ti[n - 1],
        ti[n - 2]
    );
    assert!(ti[n - 1] > 0.1003 + 1e-4);
}

/// A checkpoint records what the model holds: resuming a reduced run with every term on (or
/// at another strain rate) is refused, naming the item.
#[test]
fn a_checkpoint_names_the_physics_and_the_scales() {
    let config = |all: bool, rate: f64| {
        let path = "scenes/no-hardening.toml";
        let mut s = Scene::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap();
        s.numerics.all_terms = Some(all);
        s.loading.strain_rate_per_s = Some(rate);
        let (r, p) = s.resolve().unwrap();
        shear_band::checkpoint::config_items(&r.run_config(&p).unwrap())
    };
    let reduced = config(false, 500.0);
    let d = shear_band::checkpoint::differences(&reduced, &config(true, 500.0));
    assert!(d.len() == 1 && d[0].starts_with("physics:"), "{d:?}");
    let d = shear_band::checkpoint::differences(&reduced, &config(false, 1000.0));
    assert!(d.iter().any(|x| x.starts_with("scales:")), "{d:?}");
}
