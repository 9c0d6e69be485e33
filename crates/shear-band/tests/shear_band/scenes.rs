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
