//! The core names fields; each door spells them (issue 33): no string in the core
//! library's sources spells a command-line flag (`--windows`), which a Python or Rust
//! user never typed. The tables of flag spellings are `identify/field.rs` and
//! `rig/field.rs`, one per request kind.

use std::path::Path;

#[path = "support/tree.rs"]
mod tree;

/// The `--flag`s spelled inside string literals of `code` (comments and test modules
/// left out), with their line numbers.
fn flags_in(code: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in code.lines().enumerate() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break; // test modules sit at the end of a file
        }
        let code_part = line.split("//").next().unwrap_or("");
        // Inside a literal: an odd number of quotes before the match.
        let mut quotes = 0;
        let bytes = code_part.as_bytes();
        for i in 0..bytes.len() {
            match bytes[i] {
                b'"' if i == 0 || bytes[i - 1] != b'\\' => quotes += 1,
                b'-' if quotes % 2 == 1
                    && bytes.get(i + 1) == Some(&b'-')
                    && bytes.get(i + 2).is_some_and(u8::is_ascii_lowercase)
                    && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) =>
                {
                    let flag: String = code_part[i..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                        .collect();
                    found.push((n + 1, flag));
                }
                _ => {}
            }
        }
    }
    found
}

#[test]
fn the_core_spells_no_command_line_flag() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut spelled = Vec::new();
    for f in tree::entries(&src)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
    {
        if f.ends_with("identify/field.rs") || f.ends_with("rig/field.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for (line, flag) in flags_in(&text) {
            spelled.push(format!("{}:{line}: {flag}", f.display()));
        }
    }
    assert!(spelled.is_empty(), "{spelled:#?}");
}

#[test]
fn a_flag_in_a_message_is_found_and_one_in_a_comment_is_not() {
    let code = "// see --windows\nlet e = format!(\"--windows {n}: too many\");\n\
                let x = a--b; let s = \"a range 1--2\";\n#[cfg(test)]\nmod t { \"--fit\" }\n";
    assert_eq!(flags_in(code), [(2, "--windows".to_string())]);
}
