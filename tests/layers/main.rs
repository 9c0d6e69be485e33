//! The library's layers: no top-level module of `src/` imports one that imports it back (the
//! layering is drawn in the crate docs, `src/lib.rs`).

mod graph;

#[test]
fn no_import_cycle_among_top_level_modules() {
    graph::assert_no_cycle(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
}

/// The check finds a cycle where there is one, and reads `crate::{..}` groups, `super::` paths
/// and inline modules, but not comments or strings.
#[test]
fn the_check_sees_a_cycle_and_skips_comments() {
    let dir = std::env::temp_dir().join(format!("msph-layers-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("b")).unwrap();
    let write = |path: &str, text: &str| std::fs::write(src.join(path), text).unwrap();
    write("lib.rs", "pub mod a; pub mod b; pub mod c; pub mod d;");
    write(
        "a.rs",
        "use crate::{c, b::X};\n// crate::d\nconst S: &str = \"crate::d\";",
    );
    write("b/mod.rs", "mod inner;");
    write("b/inner.rs", "mod t { use super::super::super::d::Y; }");
    write("c.rs", "");
    write("d.rs", "use super::a;");
    let cycle = graph::Graph::read(&src).cycle().expect("a -> b -> d -> a");
    let modules: Vec<&str> = cycle.iter().map(|(m, _)| m.as_str()).collect();
    assert_eq!(modules, ["a", "b", "d"]);
    assert_eq!(
        (cycle[1].1.file.as_str(), cycle[1].1.line),
        ("b/inner.rs", 1)
    );
    // Without d's import: no cycle (the comment and the string in a.rs name d, but do not count).
    write("d.rs", "");
    assert!(graph::Graph::read(&src).cycle().is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}
