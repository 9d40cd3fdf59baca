//! The import rule of ARCHITECTURE.md, checked on the sources: every path a file names
//! (`use crate::..`, `super::..`, inline `crate::a::b`) points to its own top-level
//! module or to one of a lower layer, and no files of one layer form a circle.
//!
//! The check is a small lexer and path resolver over the source text (comments and
//! literals removed); it is tested on synthetic trees that break each rule, so that it
//! cannot pass by seeing nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers from the floor up; a module may use its own layer's module and lower
/// layers only. Two modules on one layer may not use each other.
const LAYERS: &[&[&str]] = &[
    &["numerics", "output", "names"],
    &["model"],
    &["sensors"],
    &["control"],
    &["sim"],
    &["metrics"],
    &["scenario"],
    &["studies", "identify", "firmware"],
    &["rig", "tune"],
];

/// A module path inside the crate, e.g. `["control", "mpc", "ampc"]`; `[]` is `lib.rs`.
type ModPath = Vec<String>;

/// One file of the tree: its module path and whether it is a directory module (`mod.rs`).
struct SourceFile {
    module: ModPath,
    is_dir: bool,
    text: String,
}

fn read_tree(root: &Path) -> Vec<SourceFile> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().and_then(|e| e.to_str()) != Some("rs") {
                continue;
            }
            let rel = path.strip_prefix(root).unwrap();
            let mut module: ModPath = rel
                .parent()
                .unwrap()
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            let stem = rel.file_stem().unwrap().to_string_lossy().into_owned();
            let is_dir = stem == "mod" || (stem == "lib" && module.is_empty());
            if !is_dir {
                module.push(stem);
            }
            out.push(SourceFile {
                module,
                is_dir,
                text: std::fs::read_to_string(&path).unwrap(),
            });
        }
    }
    out
}

/// The source with comments, string and char literals blanked out (lifetimes kept).
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            i += 2;
            while i + 1 < c.len() && !(c[i] == '*' && c[i + 1] == '/') {
                i += 1;
            }
            i += 2;
            out.push(' ');
        } else if c[i] == 'r' && (next == Some('"') || next == Some('#')) && !ident_char(&c, i) {
            // Raw string: r"..", r#".."#, with as many # as opened.
            let mut j = i + 1;
            let mut hashes = 0;
            while j < c.len() && c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            i = j;
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // A char literal ('x' or an escape), not a lifetime.
            i += 1;
            while i < c.len() && c[i] != '\'' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Whether the char before `i` continues an identifier (so `c[i]` starts no token).
fn ident_char(c: &[char], i: usize) -> bool {
    i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_')
}

/// Every path the code names that starts with `crate::` or `super::`, with use-tree
/// braces expanded: `use crate::a::{b, c::D}` gives `crate::a::b` and `crate::a::c::D`.
fn named_paths(code: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let starts = ["crate::", "super::"]
            .iter()
            .any(|p| code_at(&bytes, i, p) && !ident_char(&bytes, i));
        if starts {
            let (tree, end) = parse_tree(&bytes, i);
            paths.extend(tree);
            i = end.max(i + 1);
        } else {
            i += 1;
        }
    }
    paths
}

fn code_at(c: &[char], i: usize, pat: &str) -> bool {
    pat.chars()
        .enumerate()
        .all(|(k, p)| c.get(i + k) == Some(&p))
}

/// Parse a path (maybe ending in a `{..}` group) at `i`; returns the expanded paths and
/// the index after it.
fn parse_tree(c: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix: Vec<String> = Vec::new();
    loop {
        skip_space(c, &mut i);
        let start = i;
        while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
            i += 1;
        }
        if i > start {
            prefix.push(c[start..i].iter().collect());
        }
        skip_space(c, &mut i);
        if code_at(c, i, "::") {
            i += 2;
            skip_space(c, &mut i);
            if c.get(i) == Some(&'{') {
                i += 1;
                let mut out = Vec::new();
                loop {
                    skip_space(c, &mut i);
                    match c.get(i) {
                        None => return (out, i),
                        Some('}') => return (out, i + 1),
                        Some(',') => i += 1,
                        _ => {
                            let (inner, end) = parse_tree(c, i);
                            for p in inner {
                                let mut full = prefix.clone();
                                full.extend(p.into_iter().filter(|s| s != "self"));
                                out.push(full);
                            }
                            if end == i {
                                i += 1; // `*` or anything else a group may hold
                            } else {
                                i = end;
                            }
                            // Skip `as name`.
                            skip_space(c, &mut i);
                            if code_at(c, i, "as ") {
                                i += 3;
                                skip_space(c, &mut i);
                                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                                    i += 1;
                                }
                            }
                        }
                    }
                }
            }
            continue;
        }
        return (
            if prefix.is_empty() {
                vec![]
            } else {
                vec![prefix]
            },
            i,
        );
    }
}

fn skip_space(c: &[char], i: &mut usize) {
    while *i < c.len() && c[*i].is_whitespace() {
        *i += 1;
    }
}

/// The module a path written in `from` points to: the deepest existing module it
/// names, or, when it names an item of a directory module, the one file below that
/// module defining an item of that name (re-exports hide nothing).
fn resolve(
    from: &SourceFile,
    path: &[String],
    modules: &BTreeSet<ModPath>,
    defs: &BTreeMap<String, Vec<ModPath>>,
) -> Option<ModPath> {
    let mut current: ModPath = Vec::new();
    let mut rest = path;
    if rest.first().map(String::as_str) == Some("crate") {
        rest = &rest[1..];
    } else {
        // `super` is the parent of the file's module (of the directory for `mod.rs`).
        current = from.module.clone();
        while rest.first().map(String::as_str) == Some("super") {
            current.pop()?;
            rest = &rest[1..];
        }
    }
    for seg in rest {
        let mut next = current.clone();
        next.push(seg.clone());
        if modules.contains(&next) {
            current = next;
        } else {
            // An item: find its defining file below `current`, if exactly one.
            let below: Vec<&ModPath> = defs
                .get(seg)
                .map(|v| v.iter().filter(|m| m.starts_with(&current)).collect())
                .unwrap_or_default();
            if let [one] = below.as_slice() {
                return Some((*one).clone());
            }
            return Some(current);
        }
    }
    Some(current)
}

/// Items each file defines (`pub`, `pub(crate)`, or private): name -> defining modules.
fn definitions(files: &[SourceFile]) -> BTreeMap<String, Vec<ModPath>> {
    let mut defs: BTreeMap<String, Vec<ModPath>> = BTreeMap::new();
    for f in files {
        let code = code_only(&f.text);
        let words: Vec<&str> = code
            .split(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
            .filter(|w| !w.is_empty())
            .collect();
        for pair in words.windows(2) {
            if matches!(
                pair[0],
                "struct" | "enum" | "fn" | "trait" | "const" | "static" | "type"
            ) {
                defs.entry(pair[1].to_string())
                    .or_default()
                    .push(f.module.clone());
            }
        }
    }
    for v in defs.values_mut() {
        v.sort();
        v.dedup();
    }
    defs
}

fn layer_of(top: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&top))
}

/// Every broken rule in the tree under `root`, in words.
fn violations(root: &Path) -> Vec<String> {
    let files = read_tree(root);
    let modules: BTreeSet<ModPath> = files.iter().map(|f| f.module.clone()).collect();
    let defs = definitions(&files);
    let mut problems = Vec::new();
    let mut edges: BTreeMap<ModPath, BTreeSet<ModPath>> = BTreeMap::new();
    for f in &files {
        let Some(top) = f.module.first() else {
            continue; // lib.rs declares the modules
        };
        let Some(from_layer) = layer_of(top) else {
            problems.push(format!("module `{top}` is in no layer of LAYERS"));
            continue;
        };
        for path in named_paths(&code_only(&f.text)) {
            let Some(target) = resolve(f, &path, &modules, &defs) else {
                continue;
            };
            let Some(target_top) = target.first() else {
                continue;
            };
            if target.starts_with(&f.module) && f.is_dir {
                continue; // a directory module declares and re-exports its children
            }
            if target == f.module {
                continue;
            }
            let to_layer = layer_of(target_top);
            if target_top != top && to_layer.is_none_or(|l| l >= from_layer) {
                problems.push(format!(
                    "{} uses `{}`: `{target_top}` is not on a lower layer than `{top}`",
                    f.module.join("::"),
                    path.join("::")
                ));
            }
            edges
                .entry(f.module.clone())
                .or_default()
                .insert(target.clone());
        }
    }
    // Circles: a file that reaches itself, not counting a directory module's own
    // children (declarations) and a child's use of its ancestors' items.
    for start in edges.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<(ModPath, Vec<ModPath>)> = vec![(start.clone(), vec![start.clone()])];
        while let Some((m, trail)) = stack.pop() {
            for next in edges.get(&m).into_iter().flatten() {
                if m.starts_with(next) {
                    continue; // a use of an ancestor's own items
                }
                if next == start {
                    let names: Vec<String> = trail.iter().map(|p| p.join("::")).collect();
                    problems.push(format!(
                        "import circle: {} -> {}",
                        names.join(" -> "),
                        start.join("::")
                    ));
                } else if seen.insert(next.clone()) {
                    let mut t = trail.clone();
                    t.push(next.clone());
                    stack.push((next.clone(), t));
                }
            }
        }
    }
    problems.sort();
    problems.dedup();
    problems
}

#[test]
fn the_core_only_imports_downwards_and_has_no_circles() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let problems = violations(&root);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Write a small crate tree into a temporary directory.
fn tree(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (path, text) in files {
        let p = dir.path().join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    dir
}

#[test]
fn an_upward_use_is_found_in_any_of_its_spellings() {
    let ok = tree(&[
        ("lib.rs", "pub mod model; pub mod sim;"),
        ("model/mod.rs", "pub struct FlexibleLink;"),
        ("sim/mod.rs", "use crate::model::FlexibleLink;"),
    ]);
    assert!(
        violations(ok.path()).is_empty(),
        "{:?}",
        violations(ok.path())
    );
    for spelling in [
        "use crate::sim::Trajectory;",
        "use crate::{sim::Trajectory};",
        "use crate::{\n    numerics::Rk4,\n    sim::{self, Trajectory},\n};",
        "fn f() -> crate::sim::Trajectory { todo!() }",
        "use super::super::sim::Trajectory;",
    ] {
        let bad = tree(&[
            ("lib.rs", "pub mod model; pub mod sim; pub mod numerics;"),
            ("numerics/mod.rs", "pub struct Rk4;"),
            ("model/mod.rs", "pub mod beam;"),
            ("model/beam.rs", spelling),
            ("sim/mod.rs", "pub struct Trajectory;"),
        ]);
        let found = violations(bad.path());
        assert!(
            found
                .iter()
                .any(|p| p.contains("model::beam uses") && p.contains("sim")),
            "{spelling}: {found:?}"
        );
    }
    // The same words in a comment or a string are no use.
    let quiet = tree(&[
        ("lib.rs", "pub mod model; pub mod sim;"),
        (
            "model/mod.rs",
            "// use crate::sim::X;\nconst S: &str = \"crate::sim::X\";\nconst R: &str = r#\"crate::sim\"#;\nconst C: char = '\"';\nfn f<'a>(x: &'a str) -> &'a str { x }",
        ),
        ("sim/mod.rs", "pub struct X;"),
    ]);
    assert!(
        violations(quiet.path()).is_empty(),
        "{:?}",
        violations(quiet.path())
    );
}

#[test]
fn a_circle_inside_a_layer_is_found_through_re_exports() {
    // a -> b directly, b -> a through the parent's `pub use`.
    let bad = tree(&[
        ("lib.rs", "pub mod control;"),
        (
            "control/mod.rs",
            "mod a; mod b; pub use a::Output; pub use b::Constraint;",
        ),
        (
            "control/a.rs",
            "use super::b::Constraint; pub struct Output;",
        ),
        (
            "control/b.rs",
            "use crate::control::Output; pub struct Constraint;",
        ),
    ]);
    let found = violations(bad.path());
    assert!(
        found.iter().any(|p| p.starts_with("import circle")),
        "{found:?}"
    );
    // A child using its parent's own items, and the parent declaring it, is no circle.
    let ok = tree(&[
        ("lib.rs", "pub mod control;"),
        (
            "control/mod.rs",
            "mod a; pub use a::Ampc; pub struct Command;",
        ),
        ("control/a.rs", "use super::Command; pub struct Ampc;"),
    ]);
    assert!(
        violations(ok.path()).is_empty(),
        "{:?}",
        violations(ok.path())
    );
}

#[test]
fn a_module_in_no_layer_is_reported() {
    let bad = tree(&[("lib.rs", "pub mod gui;"), ("gui/mod.rs", "pub struct W;")]);
    assert_eq!(
        violations(bad.path()),
        vec!["module `gui` is in no layer of LAYERS".to_string()]
    );
}
