//! The maps stay true: every file path and every type that ARCHITECTURE.md and
//! CONTRIBUTING.md name in backticks exists in the repository (issue 33: they named
//! files that had moved).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

#[path = "support/tree.rs"]
mod tree;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the repository holds: its paths, and the type-like names its Rust defines.
struct Repo {
    paths: Vec<String>,
    top: BTreeSet<String>,
    types: BTreeSet<String>,
}

impl Repo {
    fn read() -> Repo {
        let root = root();
        let paths: Vec<String> = tree::entries(&root)
            .iter()
            .map(|p| {
                let rel = p.strip_prefix(&root).unwrap();
                rel.to_string_lossy().replace('\\', "/")
            })
            .collect();
        let top = paths.iter().filter(|p| !p.contains('/')).cloned().collect();
        let mut types = BTreeSet::new();
        // This file's own examples of missing names are not definitions.
        for p in paths
            .iter()
            .filter(|p| p.ends_with(".rs") && !p.ends_with("tests/maps.rs"))
        {
            let text = std::fs::read_to_string(root.join(p)).unwrap_or_default();
            for line in text.lines() {
                let words: Vec<&str> = line
                    .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '"'))
                    .filter(|w| !w.is_empty())
                    .collect();
                for w in words.windows(2) {
                    if matches!(w[0], "struct" | "enum" | "trait" | "type" | "name") {
                        types.insert(w[1].trim_matches('"').to_string());
                    }
                }
                // Enum variants: a capitalized word opening the line.
                let t = line.trim_start();
                if let Some(w) = t.split(|c: char| !c.is_alphanumeric()).next()
                    && w.starts_with(|c: char| c.is_ascii_uppercase())
                {
                    types.insert(w.to_string());
                }
            }
        }
        Repo { paths, top, types }
    }

    /// Whether `token`, a path as the maps write it, exists: from the root, as the end
    /// of a longer path (`control/mpc/ampc.rs` inside its crate), or as a bare file name.
    fn has_path(&self, token: &str) -> bool {
        let t = token.trim_end_matches('/');
        self.paths
            .iter()
            .any(|p| p == t || p.ends_with(&format!("/{t}")))
    }

    /// The paths and types of `doc` (Markdown) that the repository lacks.
    fn unknown(&self, doc: &str) -> Vec<String> {
        // Python's own exceptions, which the maps name for the Python door.
        const PYTHON: [&str; 5] = [
            "ValueError",
            "TypeError",
            "FileNotFoundError",
            "KeyboardInterrupt",
            "RuntimeError",
        ];
        let mut missing = Vec::new();
        for (i, chunk) in doc.split('`').enumerate() {
            if i % 2 == 0 || chunk.contains(char::is_whitespace) {
                continue;
            }
            // A path may carry a line (`file.rs:12`); a Rust path keeps its `::`.
            let token = match chunk.rsplit_once(':') {
                Some((path, line)) if line.chars().all(|c| c.is_ascii_digit()) => path,
                _ => chunk,
            };
            let first = token.split('/').next().unwrap_or(token);
            // A placeholder (`commands/NAME.rs`) stands for files yet to be written.
            let placeholder = token
                .split(['/', '.'])
                .any(|part| part.len() > 1 && part.chars().all(|c| c.is_ascii_uppercase()));
            if placeholder {
                continue;
            }
            let pathlike = token.ends_with(".rs")
                || (token.contains('/') && self.top.contains(first))
                || self.top.contains(token.trim_end_matches('/'));
            if pathlike && !token.contains(['*', '{', '<']) {
                if !self.has_path(token) {
                    missing.push(format!("path {token}"));
                }
                continue;
            }
            // Types: capitalized words not called, in code like `Ampc::new` or `Kind`.
            for word in chunk.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                let typelike = word.len() > 1
                    && word.starts_with(|c: char| c.is_ascii_uppercase())
                    && word.chars().any(|c| c.is_ascii_lowercase())
                    && !word.contains('_');
                if typelike && !self.types.contains(word) && !PYTHON.contains(&word) {
                    missing.push(format!("type {word} (in `{chunk}`)"));
                }
            }
        }
        missing
    }
}

#[test]
fn every_path_and_type_the_maps_name_exists() {
    let repo = Repo::read();
    for doc in ["ARCHITECTURE.md", "CONTRIBUTING.md"] {
        let text = std::fs::read_to_string(root().join(doc)).unwrap();
        let missing = repo.unknown(&text);
        assert!(
            missing.is_empty(),
            "{doc} names what is not there: {missing:?}"
        );
    }
}

#[test]
fn a_moved_file_or_a_renamed_type_is_caught() {
    let repo = Repo::read();
    let doc = "see `crates/flexlink/src/scenario/controller_spec.rs`, `control/nope.rs` \
               and `flexlink::control::AmpcController`; `crates/flexlink/src/scenario/controller.rs` \
               and `Ampc::new` are fine";
    let missing = repo.unknown(doc);
    assert_eq!(
        missing,
        [
            "path crates/flexlink/src/scenario/controller_spec.rs",
            "path control/nope.rs",
            "type AmpcController (in `flexlink::control::AmpcController`)",
        ],
        "{missing:?}"
    );
}
