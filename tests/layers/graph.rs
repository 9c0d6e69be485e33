//! The graph of a crate's top-level modules, read from the paths of its source files, and the
//! check that it has no cycle.
//!
//! A top-level module is a file `src/NAME.rs` or a folder `src/NAME/` (with `mod.rs`) beside
//! `lib.rs`; the crate root itself (`lib.rs` and the modules written inline in it) is below every
//! module and not a node. Module `a` depends on module `b` where a file of `a` names a path
//! `crate::b` (also inside `use crate::{..., b::...}`) or a `super::` path that climbs to the
//! crate root and then names `b`. Comments and string literals are skipped, so the links of the
//! docs do not count: only code does.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// One dependency: the file and line where module `from` names module `to`.
#[derive(Clone, Debug)]
pub struct Edge {
    /// The file, relative to the crate's `src`.
    pub file: String,
    /// Its line, from 1.
    pub line: usize,
}

/// The top-level modules of a crate and their dependencies.
#[derive(Debug, Default)]
pub struct Graph {
    /// Each module with the modules it names, and where it first names each.
    pub edges: BTreeMap<String, BTreeMap<String, Edge>>,
}

impl Graph {
    /// Reads the crate whose sources are in `src`.
    ///
    /// # Panics
    /// If `src` or one of its files cannot be read.
    pub fn read(src: &Path) -> Self {
        let mut modules: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
        for entry in fs::read_dir(src).expect("the crate's src folder") {
            let path = entry.expect("an entry of src").path();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                let mut files = Vec::new();
                rust_files(&path, &mut files);
                modules.insert(name, files);
            } else if path.extension().is_some_and(|e| e == "rs") && name != "lib" && name != "main"
            {
                modules.insert(name, vec![path]);
            }
        }
        let names: BTreeSet<String> = modules.keys().cloned().collect();
        let mut graph = Self::default();
        for (module, files) in &modules {
            let out = graph.edges.entry(module.clone()).or_default();
            for file in files {
                let rel = file.strip_prefix(src).unwrap();
                // Path segments below src: `a.rs` and `a/mod.rs` are at depth 1, `a/b.rs` at 2.
                let mut depth = rel.components().count();
                if rel.file_name().is_some_and(|f| f == "mod.rs") {
                    depth -= 1;
                }
                let text = fs::read_to_string(file).expect("a source file");
                for (to, line) in named_modules(&code_only(&text), depth, &names) {
                    if &to != module {
                        out.entry(to).or_insert(Edge {
                            file: rel.display().to_string(),
                            line,
                        });
                    }
                }
            }
        }
        graph
    }

    /// A cycle among the modules, as the list of its modules with the edge out of each, or
    /// `None`.
    pub fn cycle(&self) -> Option<Vec<(String, Edge)>> {
        // Depth-first search; `on_path` holds the current path, `done` the finished modules.
        fn visit<'a>(
            graph: &'a Graph,
            module: &'a str,
            path: &mut Vec<&'a str>,
            done: &mut BTreeSet<&'a str>,
        ) -> Option<Vec<&'a str>> {
            if let Some(start) = path.iter().position(|m| *m == module) {
                return Some(path[start..].to_vec());
            }
            if done.contains(module) {
                return None;
            }
            path.push(module);
            for to in graph.edges.get(module).into_iter().flat_map(|e| e.keys()) {
                if let Some(cycle) = visit(graph, to, path, done) {
                    return Some(cycle);
                }
            }
            path.pop();
            done.insert(module);
            None
        }
        let mut done = BTreeSet::new();
        for module in self.edges.keys() {
            if let Some(cycle) = visit(self, module, &mut Vec::new(), &mut done) {
                let n = cycle.len();
                return Some(
                    (0..n)
                        .map(|i| {
                            let to = cycle[(i + 1) % n];
                            (cycle[i].to_string(), self.edges[cycle[i]][to].clone())
                        })
                        .collect(),
                );
            }
        }
        None
    }
}

/// Asserts that the crate in `src` has no import cycle among its top-level modules, naming the
/// cycle and the line of each of its edges otherwise.
pub fn assert_no_cycle(src: &Path) {
    let graph = Graph::read(src);
    assert!(
        graph.edges.len() > 3,
        "too few modules found in {}",
        src.display()
    );
    if let Some(cycle) = graph.cycle() {
        let n = cycle.len();
        let steps: Vec<String> = (0..n)
            .map(|i| {
                let (from, edge) = &cycle[i];
                let to = &cycle[(i + 1) % n].0;
                format!("{from} -> {to} ({}:{})", edge.file, edge.line)
            })
            .collect();
        panic!(
            "import cycle among the top-level modules of {}:\n  {}\nmove the shared item below both modules",
            src.display(),
            steps.join("\n  ")
        );
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("a module folder") {
        let path = entry.expect("an entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The text with comments and the contents of string and character literals blanked (line
/// breaks kept, so that line numbers stay).
pub fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    while i < b.len() {
        let next = b.get(i + 1).copied();
        if b[i] == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if b[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
        } else if b[i] == 'r' && (next == Some('#') || next == Some('"')) && !ident_char(&b, i) {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            while b.get(j) == Some(&'#') {
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(b[i]);
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            for _ in i..=j {
                out.push(' ');
            }
            i = j + 1;
            while i < b.len() {
                if b[i] == '"' && (1..=hashes).all(|k| b.get(i + k) == Some(&'#')) {
                    for _ in 0..=hashes {
                        out.push(' ');
                    }
                    i += hashes + 1;
                    break;
                }
                out.push(blank(b[i]));
                i += 1;
            }
        } else if b[i] == '"' {
            out.push(' ');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < b.len() {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if b[i] == '\'' && char_literal_len(&b[i..]).is_some() {
            let len = char_literal_len(&b[i..]).unwrap();
            for _ in 0..len {
                out.push(' ');
            }
            i += len;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

/// Whether the character before `i` continues an identifier (so `b[i]` starts no literal).
fn ident_char(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// The length of a character literal at the start of `b` ('a', '\n', '\''), or `None` for a
/// lifetime.
fn char_literal_len(b: &[char]) -> Option<usize> {
    match b.get(1)? {
        '\\' => (3..b.len().min(12)).find(|&k| b[k] == '\'').map(|k| k + 1),
        _ if b.get(2) == Some(&'\'') => Some(3),
        _ => None,
    }
}

/// The top-level modules (among `names`) that `code` (comments blanked) names, with the line of
/// each naming, for a file at `depth` below `src`.
fn named_modules(code: &str, depth: usize, names: &BTreeSet<String>) -> Vec<(String, usize)> {
    let tokens = tokenize(code);
    let mut found = Vec::new();
    // Inline `mod name { ... }` blocks: the brace depth at which each opened.
    let mut inline_mods: Vec<usize> = Vec::new();
    let mut braces = 0usize;
    let mut i = 0;
    while i < tokens.len() {
        let (tok, line) = (&tokens[i].0, tokens[i].1);
        match tok.as_str() {
            "{" => braces += 1,
            "}" => {
                braces = braces.saturating_sub(1);
                if inline_mods.last() == Some(&braces) {
                    inline_mods.pop();
                }
            }
            "mod" if tokens.get(i + 2).is_some_and(|t| t.0 == "{") => {
                inline_mods.push(braces);
            }
            "crate" | "super" if tokens.get(i + 1).is_some_and(|t| t.0 == "::") => {
                // Climb: `crate` is the root; each `super` one level up from the file's module.
                let mut level = depth + inline_mods.len();
                let mut j = i;
                if tok == "crate" {
                    level = 0;
                    j += 2;
                } else {
                    while tokens.get(j).is_some_and(|t| t.0 == "super")
                        && tokens.get(j + 1).is_some_and(|t| t.0 == "::")
                    {
                        level = level.saturating_sub(1);
                        j += 2;
                    }
                }
                if level == 0 {
                    for name in path_heads(&tokens, j) {
                        if names.contains(&name) {
                            found.push((name, line));
                        }
                    }
                }
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// The first segments of the paths at token `j`: one name, or each item of a `{ ... }` group.
fn path_heads(tokens: &[(String, usize)], j: usize) -> Vec<String> {
    match tokens.get(j) {
        Some((t, _)) if t == "{" => {
            let mut heads = Vec::new();
            let mut depth = 0;
            let mut expect_head = true;
            for (t, _) in &tokens[j..] {
                match t.as_str() {
                    "{" => {
                        depth += 1;
                        continue;
                    }
                    "}" => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    "," if depth == 1 => expect_head = true,
                    _ if depth == 1 && expect_head => {
                        heads.push(t.clone());
                        expect_head = false;
                    }
                    _ => {}
                }
            }
            heads
        }
        Some((t, _)) => vec![t.clone()],
        None => Vec::new(),
    }
}

/// Identifiers, `::` and single punctuation characters, each with its line.
fn tokenize(code: &str) -> Vec<(String, usize)> {
    let mut tokens = Vec::new();
    let mut line = 1;
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c.is_alphanumeric() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            tokens.push((chars[start..i].iter().collect(), line));
        } else if c == ':' && chars.get(i + 1) == Some(&':') {
            tokens.push(("::".to_string(), line));
            i += 2;
        } else {
            tokens.push((c.to_string(), line));
            i += 1;
        }
    }
    tokens
}
