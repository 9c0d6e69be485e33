//! The demo's command line (its `cli` module, mounted here): negative numbers reach the
//! crate's own checks, unknown names are refused naming the option, `--force` is `--replace`.

#[path = "../../examples/adiabatic_shear/cli.rs"]
#[allow(dead_code)]
mod demo;

use clap::Parser;
use demo::{resolve, Cli, Scene};

fn parse(args: &[&str]) -> Cli {
    Cli::try_parse_from(std::iter::once("adiabatic_shear").chain(args.iter().copied())).unwrap()
}

#[test]
fn negative_numbers_get_the_crates_message() {
    let cli = parse(&["--rtol", "-1"]);
    assert_eq!(cli.rtol, Some(-1.0));
    let r = resolve(&cli, Scene::default()).unwrap();
    let e = r.config.validate().unwrap_err();
    assert_eq!(e.to_string(), "rtol = -1: must be positive and finite");
    let cli = parse(&["--t-end", "-5"]);
    let e = resolve(&cli, Scene::default())
        .unwrap()
        .config
        .validate()
        .unwrap_err();
    assert!(e.to_string().starts_with("t_end (us) = -5"), "{e}");
}

#[test]
fn bad_names_and_values_name_the_option() {
    let e = resolve(&parse(&["--pair", "middle"]), Scene::default())
        .err()
        .unwrap();
    assert!(
        e.starts_with("--pair \"middle\": unknown; use one of gather"),
        "{e}"
    );
    let e = resolve(&parse(&["--checkpoint-every", "0"]), Scene::default())
        .err()
        .unwrap();
    assert!(e.starts_with("--checkpoint-every 0"), "{e}");
    let e = resolve(
        &parse(&["--layout-file", "/no/such/file"]),
        Scene::default(),
    )
    .err()
    .unwrap();
    assert!(e.starts_with("--layout-file /no/such/file"), "{e}");
    assert!(parse(&["--force"]).replace && parse(&["--replace"]).replace);
}
