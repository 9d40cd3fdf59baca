//! The house's size rules (issue 33), checked on the workspace's sources: no non-test
//! source file over 700 lines, and no more functions over 80 lines outside tests than
//! the count this file records — a ratchet: lower `MOST_LONG_FUNCTIONS` as functions are
//! shortened, never raise it.
//!
//! A function's length is from its `fn` line to its closing brace, counted by matching
//! braces outside strings, characters and comments; a file's test module (from its
//! `#[cfg(test)]` line) and the `tests/` and `benches/` folders are left out.

use std::path::{Path, PathBuf};

#[path = "support/tree.rs"]
mod tree;

/// Most lines in a non-test source file.
const MOST_FILE_LINES: usize = 700;
/// Most lines in a function before it counts as long.
const LONG_FUNCTION_LINES: usize = 80;
/// Long functions allowed: the goal, met at this commit (33 a session before).
const MOST_LONG_FUNCTIONS: usize = 8;

/// The workspace's non-test Rust sources.
fn sources() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    tree::entries(&root)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .filter(|p| {
            !p.components().any(|c| {
                matches!(
                    c.as_os_str().to_str(),
                    Some("tests" | "benches" | "examples" | "target" | ".ci")
                )
            })
        })
        .collect()
}

/// The lines of `text` before its test module.
fn before_tests(text: &str) -> Vec<&str> {
    text.lines()
        .take_while(|l| l.trim() != "#[cfg(test)]")
        .collect()
}

/// `text` with string and character literals and comments blanked, so that their
/// braces do not count (line breaks kept).
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c == '/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if b.get(i) == Some(&b'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && b.get(i + 2) == Some(&b'\'') {
            i += 3;
        } else if c == '\'' && b.get(i + 1) == Some(&b'\\') {
            // An escaped character ('\n', '\'', '\u{7f}'): to the quote after the escape.
            i += 3;
            while i < b.len() && b[i] != b'\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// `(name, lines)` of every function in `lines` with a body.
fn functions(lines: &[&str]) -> Vec<(String, usize)> {
    let code = code_only(&lines.join("\n"));
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let Some(at) = line.find("fn ") else { continue };
        let head = line[..at].trim();
        let words_ok = head.split_whitespace().all(|w| {
            matches!(w, "pub" | "const" | "async" | "unsafe" | "extern" | "\"\"")
                || w.starts_with("pub(")
        });
        if !words_ok || !(at == 0 || line.as_bytes()[at - 1] == b' ') {
            continue;
        }
        let name: String = line[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let mut depth = 0i64;
        let mut opened = false;
        for (k, l) in lines.iter().enumerate().skip(start) {
            for ch in l.chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                out.push((name.clone(), k - start + 1));
                break;
            }
            if !opened && l.trim_end().ends_with(';') {
                break;
            }
        }
    }
    out
}

#[test]
fn no_source_file_is_over_its_limit_and_long_functions_only_shrink() {
    let mut big = Vec::new();
    let mut long = Vec::new();
    for path in sources() {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines = before_tests(&text);
        if lines.len() > MOST_FILE_LINES {
            big.push(format!("{}: {} lines", path.display(), lines.len()));
        }
        for (name, n) in functions(&lines) {
            if n > LONG_FUNCTION_LINES {
                long.push(format!("{}: {name} {n} lines", path.display()));
            }
        }
    }
    assert!(
        big.is_empty(),
        "files over {MOST_FILE_LINES} lines: {big:#?}"
    );
    assert!(
        long.len() <= MOST_LONG_FUNCTIONS,
        "{} functions over {LONG_FUNCTION_LINES} lines, at most {MOST_LONG_FUNCTIONS}: {long:#?}",
        long.len()
    );
}

#[test]
fn the_counter_sees_a_long_function_and_ignores_braces_in_text() {
    let body = "    let x = 1;\n".repeat(LONG_FUNCTION_LINES);
    let text = format!(
        "pub(crate) fn long() {{\n{body}}}\n\nfn short(s: &str) -> char {{\n    let _ = \"}}}}{{\";\n    '}}'\n}}\n// fn commented() {{\n"
    );
    let lines: Vec<&str> = text.lines().collect();
    let found = functions(&lines);
    assert_eq!(
        found,
        vec![
            ("long".to_string(), LONG_FUNCTION_LINES + 2),
            ("short".to_string(), 4)
        ]
    );
    let with_tests = "fn a() {}\n#[cfg(test)]\nmod tests {}\n";
    assert_eq!(before_tests(with_tests).len(), 1);
}
