//! The crate's layers: no top-level module of `src/` imports one that imports it back (the
//! layering is drawn in the crate docs, `src/lib.rs`).

#[path = "../../../tests/layers/graph.rs"]
mod graph;

#[test]
fn no_import_cycle_among_top_level_modules() {
    graph::assert_no_cycle(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
}
