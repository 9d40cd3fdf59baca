//! docs/scenario.md against the parser, both ways: every key a table of the scenario
//! accepts is documented in that table's section, and every key the reference documents
//! is accepted. The parser's own list of a table's keys is serde's: a probe with an
//! unknown key is refused with "unknown field `…`, expected one of …", so the check reads
//! the schema from the code that enforces it and cannot drift from it.

use std::collections::{BTreeMap, BTreeSet};

use flexlink::scenario::Scenario;

const REFERENCE: &str = include_str!("../../../docs/scenario.md");
const PROBE: &str = "zzz_not_a_key";

/// The keys serde lists for the table that `prefix` opens, or `None` if it lists none.
fn accepted(prefix: &str) -> Option<BTreeSet<String>> {
    let text = format!("{prefix}{PROBE} = 1\n");
    let message = match Scenario::from_toml_str(&text) {
        Ok(_) => return None,
        Err(e) => e.to_string(),
    };
    // Only serde's refusal of the probe lists a table's keys (an enum's values are
    // listed in other errors).
    let message = message
        .split(&format!("unknown field `{PROBE}`, "))
        .nth(1)?
        .to_string();
    // "expected `a`", "expected `a` or `b`", "expected one of `a`, `b`, `c`".
    let list = message
        .strip_prefix("expected ")?
        .trim_start_matches("one of ")
        .replace(" or ", ", ");
    let list = list.lines().next().unwrap_or("");
    Some(
        list.split(',')
            .map(|k| k.trim().trim_matches('`').to_string())
            .filter(|k| !k.is_empty())
            .collect(),
    )
}

/// The TOML that opens table `path` (`""` the top level; `[[...]]` for arrays).
fn opener(path: &str, arrays: &BTreeSet<&str>, kind: Option<&str>) -> String {
    let head = if path.is_empty() {
        String::new()
    } else if arrays.contains(path) {
        format!("[[{path}]]\n")
    } else {
        format!("[{path}]\n")
    };
    match kind {
        Some(k) => format!("{head}kind = \"{k}\"\n"),
        None => head,
    }
}

/// Backticked identifiers in a Markdown cell (`a`, `b` / `c`).
fn ticked(cell: &str) -> Vec<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .map(str::to_string)
        .collect()
}

/// The reference's documented keys per table path.
fn documented() -> BTreeMap<String, BTreeSet<String>> {
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut section: Option<String> = None;
    let mut header: Vec<String> = Vec::new();
    let mut sub_table: Option<String> = None;
    for line in REFERENCE.lines() {
        if line.starts_with("## ") || line.starts_with("### ") {
            section = if line.contains("Top level") {
                Some(String::new())
            } else {
                line.split('`')
                    .nth(1)
                    .map(|t| t.trim_matches(|c| c == '[' || c == ']').to_string())
            };
            header.clear();
            continue;
        }
        let Some(path) = &section else { continue };
        if !line.starts_with('|') {
            header.clear();
            continue;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if header.is_empty() {
            header = cells
                .iter()
                .map(|c| c.trim_matches('`').to_string())
                .collect();
            continue;
        }
        if cells.iter().all(|c| c.chars().all(|ch| "-: ".contains(ch))) {
            continue;
        }
        match header[0].as_str() {
            // `| table | key | ...`: sub-tables, the table named once for its rows.
            "table" => {
                if let Some(t) = ticked(cells[0]).first() {
                    sub_table = Some(t.clone());
                }
                let full = cells[0]
                    .split('`')
                    .nth(1)
                    .map(|t| t.trim_matches(|c| c == '[' || c == ']').to_string());
                if let Some(f) = full {
                    sub_table = Some(f);
                }
                if let Some(t) = &sub_table {
                    out.entry(t.clone()).or_default().extend(ticked(cells[1]));
                }
            }
            // `| kind | keys | ...`: one table per kind value.
            "kind" => {
                for kind in cells[0]
                    .split('`')
                    .skip(1)
                    .step_by(2)
                    .map(|k| k.trim_matches('"'))
                {
                    let entry = out.entry(format!("{path}#{kind}")).or_default();
                    entry.insert("kind".into());
                    entry.extend(ticked(cells[1]));
                }
            }
            _ => {
                out.entry(path.clone())
                    .or_default()
                    .extend(ticked(cells[0]));
            }
        }
    }
    out
}

#[test]
fn the_reference_documents_every_key_and_only_keys_that_exist() {
    let docs = documented();
    let arrays: BTreeSet<&str> = ["disturbance", "ampc.constraint"].into();
    let mut undocumented = Vec::new();
    let mut not_accepted = Vec::new();
    let mut checked = 0;
    // Walk the schema from the top: every key that opens a table is probed in turn.
    let mut queue: Vec<String> = vec![String::new()];
    while let Some(path) = queue.pop() {
        // `[model]` takes `[plant]`'s keys (the reference says so in a sentence).
        let doc_path = path.replacen("model", "plant", usize::from(path.starts_with("model")));
        let kinds: Vec<String> = docs
            .keys()
            .filter_map(|k| k.strip_prefix(&format!("{doc_path}#")).map(str::to_string))
            .collect();
        let variants: Vec<(Option<&str>, String)> = if kinds.is_empty() {
            vec![(None, doc_path.clone())]
        } else {
            kinds
                .iter()
                .map(|k| (Some(k.as_str()), format!("{doc_path}#{k}")))
                .collect()
        };
        for (kind, key) in variants {
            let Some(mut keys) = accepted(&opener(&path, &arrays, kind)) else {
                panic!("the parser lists no keys for `{path}`");
            };
            if kind.is_some() {
                // The tag that chose the variant is a key too.
                keys.insert("kind".into());
            }
            let written = docs.get(&key).cloned().unwrap_or_default();
            for k in &keys {
                let child = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                let child_doc =
                    child.replacen("model", "plant", usize::from(child.starts_with("model")));
                let is_table = arrays.contains(child.as_str())
                    || accepted(&opener(&child, &arrays, None)).is_some()
                    || docs.keys().any(|d| d.starts_with(&format!("{child_doc}#")));
                if is_table {
                    let documented_table = docs
                        .keys()
                        .any(|d| d == &child_doc || d.starts_with(&format!("{child_doc}#")));
                    if !documented_table && !written.contains(k) {
                        undocumented.push(child.clone());
                    }
                    if !path.starts_with("model") || child == "model" {
                        queue.push(child);
                    }
                } else if !written.contains(k) {
                    undocumented.push(format!("{key}: {k}"));
                }
                checked += 1;
            }
            for k in &written {
                if !keys.contains(k) {
                    not_accepted.push(format!("{key}: {k}"));
                }
            }
        }
    }
    assert!(checked > 100, "only {checked} keys checked");
    assert!(
        undocumented.is_empty(),
        "accepted but not in docs/scenario.md: {undocumented:?}"
    );
    assert!(
        not_accepted.is_empty(),
        "in docs/scenario.md but not accepted: {not_accepted:?}"
    );
}

#[test]
fn the_probe_reads_serdes_list() {
    let top = accepted("").unwrap();
    assert!(
        top.contains("plant") && top.contains("duration_s"),
        "{top:?}"
    );
    // A table the reference does not know would be found: the probe sees the code.
    let plant = accepted("[plant]\n").unwrap();
    assert!(plant.contains("beam") && !plant.contains(PROBE));
}
