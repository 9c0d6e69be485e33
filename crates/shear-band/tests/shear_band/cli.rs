//! The demo's command line (its `cli` module, mounted here): the scene's keys are its options,
//! negative numbers reach the crate's own checks, bad values are refused naming the key,
//! `--force` is `--replace`.

#[path = "../../examples/adiabatic_shear/cli.rs"]
#[allow(dead_code)]
mod demo;

use clap::Parser;
use demo::{resolve, Cli};
use shear_band::scene::Scene;

fn parse(args: &[&str]) -> Cli {
    Cli::try_parse_from(std::iter::once("adiabatic_shear").chain(args.iter().copied())).unwrap()
}

fn error(args: &[&str]) -> String {
    resolve(&parse(args), Scene::default()).err().unwrap()
}

#[test]
fn negative_numbers_get_the_crates_message() {
    let cli = parse(&["--rtol", "-1"]);
    assert_eq!(cli.scene.numerics.rtol, Some(-1.0));
    assert_eq!(
        error(&["--rtol", "-1"]),
        "`numerics.rtol` = -1: must be positive and finite"
    );
    let e = error(&["--t-end-us", "-5"]);
    assert!(e.starts_with("`loading.t_end_us` = -5"), "{e}");
}

#[test]
fn bad_names_and_values_name_the_option() {
    assert!(Cli::try_parse_from(["adiabatic_shear", "--pair", "middle"]).is_err());
    let e = error(&["--checkpoint-every-us", "0"]);
    assert!(e.starts_with("`output.checkpoint_every_us` = 0"), "{e}");
    let e = error(&["--layout", "file", "--layout-file", "/no/such/file"]);
    assert!(e.starts_with("/no/such/file"), "{e}");
    let e = error(&["--particles", "300"]);
    assert!(e.contains("198, 267, 354 or 442"), "{e}");
    assert!(parse(&["--force"]).replace && parse(&["--replace"]).replace);
}

#[test]
fn the_command_line_overrides_the_scene_file() {
    let file = Scene::from_toml(
        "[numerics]\nscheme = \"collocated\"\nh_factor = 2.0\nrtol = 1e-6\n",
        "s.toml",
    )
    .unwrap();
    let r = resolve(&parse(&["--h-factor", "1.25"]), file).unwrap();
    let d = match &r.config.method {
        shear_band::run::Method::Msph(d) => d.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(d.h_factor, 1.25);
    assert_eq!(r.config.rtol, 1e-6);
    assert_eq!(r.scene.numerics.h_factor, Some(1.25));
}

/// An option the chosen scheme (integrator, layout, perturbation) does not read is refused,
/// naming the option that applies; under the scheme that reads it, it counts.
#[test]
fn an_option_the_scheme_does_not_read_is_refused() {
    let e = error(&["--h-factor", "2.0"]);
    assert!(
        e.contains("--h-factor") && e.contains("--staggered-h-factor"),
        "{e}"
    );
    let e = error(&["--dissipation", "0.01"]);
    assert!(e.contains("--staggered-dissipation"), "{e}");
    let e = error(&["--scheme", "collocated", "--staggered-dissipation", "0"]);
    assert!(e.contains("--dissipation"), "{e}");
    let e = error(&["--max-order", "3"]);
    assert!(e.contains("--integrator bdf"), "{e}");
    let e = error(&["--refine-min-spacing-um", "0.5"]);
    assert!(e.contains("--refine true"), "{e}");
    let r = resolve(
        &parse(&["--scheme", "collocated", "--h-factor", "2.0"]),
        Scene::default(),
    )
    .unwrap();
    assert_eq!(r.config.method.discretisation().unwrap().h_factor, 2.0);
    // A scene file is held to its own choices.
    let e = Scene::from_toml("[numerics]\nh_factor = 2.0\n", "s.toml").unwrap_err();
    assert!(e.to_string().contains("staggered_h_factor"), "{e}");
    // A file's key that a scheme chosen on the command line does not read is left out, and said.
    let file = Scene::from_toml("[numerics]\nstaggered_h_factor = 1.25\n", "s.toml").unwrap();
    let r = resolve(&parse(&["--scheme", "collocated"]), file).unwrap();
    assert_eq!(r.dropped.len(), 1, "{:?}", r.dropped);
    assert!(r.scene.numerics.staggered_h_factor.is_none());
}
