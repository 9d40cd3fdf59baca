//! Numbers that cannot go stale. Every table of the guide between
//! `<!-- generated: COMMAND FILE N -->` (or `COMMAND --flags ; FILE N`) and
//! `<!-- end generated -->` is the N-th table of FILE as `flexlink COMMAND` writes it,
//! and the README's headline numbers are the ones those runs print. Regenerate the tables after a change that moves them:
//!
//!     FLEXLINK_BLESS=1 cargo test --release --test docs_numbers
//!
//! (timings are not checked: they carry the machine and date they were measured on).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;
use common::{flexlink, stderr};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// The `n`-th (1-based) Markdown table of `text`.
fn table(text: &str, n: usize) -> Option<String> {
    let mut tables: Vec<Vec<&str>> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with('|') {
            if !inside {
                tables.push(Vec::new());
                inside = true;
            }
            tables.last_mut()?.push(line);
        } else {
            inside = false;
        }
    }
    tables.get(n.checked_sub(1)?).map(|t| t.join("\n"))
}

/// Run `flexlink COMMAND` (a command and its flags) once into a folder of `dir`,
/// `--no-plots` added where the command draws.
fn output_of(command: &str, dir: &Path) -> PathBuf {
    let name: String = command
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let out = dir.join(name);
    if !out.exists() {
        let mut args: Vec<&str> = command.split_whitespace().collect();
        if matches!(args[0], "paper" | "compare") {
            args.push("--no-plots");
        }
        args.extend(["--out", out.to_str().unwrap()]);
        let o = flexlink(&args);
        assert!(o.status.success(), "{command}: {}", stderr(&o));
    }
    out
}

const START: &str = "<!-- generated: ";
const END: &str = "<!-- end generated -->";

/// `text` with every generated region set to what the commands write; the regions found.
fn regenerate(text: &str, dir: &Path) -> (String, usize) {
    let mut out = String::new();
    let mut rest = text;
    let mut regions = 0;
    while let Some(i) = rest.find(START) {
        let head_end = i + rest[i..].find("-->").expect("a closed marker") + 3;
        // `COMMAND FILE N`, or `COMMAND WITH FLAGS ; FILE N`.
        let marker = rest[i + START.len()..head_end - 3].trim();
        let (command, place) = match marker.split_once(" ; ") {
            Some((c, p)) => (c.trim(), p.trim()),
            None => marker.split_once(' ').expect("COMMAND FILE N"),
        };
        let [file, n] = place.split_whitespace().collect::<Vec<_>>()[..] else {
            panic!("marker {marker:?}: expected COMMAND FILE N");
        };
        let body_end = head_end + rest[head_end..].find(END).expect("an end marker");
        let written = std::fs::read_to_string(output_of(command, dir).join(file)).unwrap();
        let t = table(&written, n.parse().unwrap())
            .unwrap_or_else(|| panic!("{file} has no table {n}"));
        out.push_str(&rest[..head_end]);
        out.push('\n');
        out.push_str(&t);
        out.push('\n');
        rest = &rest[body_end..];
        regions += 1;
    }
    out.push_str(rest);
    (out, regions)
}

fn first_difference(a: &str, b: &str) -> String {
    a.lines()
        .zip(b.lines())
        .find(|(x, y)| x != y)
        .map(|(x, y)| format!("committed: {x}\n  commands: {y}"))
        .unwrap_or_else(|| "a line more or less".into())
}

#[test]
fn the_guides_tables_are_what_the_commands_write() {
    let tmp = tempfile::tempdir().unwrap();
    let bless = std::env::var_os("FLEXLINK_BLESS").is_some();
    let mut stale = Vec::new();
    let mut regions = 0;
    for entry in std::fs::read_dir(repo("docs/guide/src")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains(START) {
            continue;
        }
        let (fresh, n) = regenerate(&text, tmp.path());
        regions += n;
        if fresh != text {
            if bless {
                std::fs::write(&path, fresh).unwrap();
            } else {
                stale.push(format!(
                    "{}: {}",
                    path.display(),
                    first_difference(&text, &fresh)
                ));
            }
        }
    }
    assert!(regions >= 3, "only {regions} generated tables found");
    assert!(
        stale.is_empty(),
        "stale numbers (FLEXLINK_BLESS=1 regenerates them):\n{}",
        stale.join("\n")
    );
}

#[test]
fn the_readmes_headline_numbers_are_what_the_commands_print() {
    let tmp = tempfile::tempdir().unwrap();
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    let json = |p: PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    // Table 3, case 3 (the paper's values are the paper's).
    let case3 = json(output_of("paper", tmp.path()).join("case3/metrics.json"));
    let claim = format!(
        "settles in {:.3} s against the paper's\n  2.219 s, `max |q|` {:.4} against 0.0342",
        case3["settling_time_s"].as_f64().unwrap(),
        case3["max_abs_q"].as_f64().unwrap()
    );
    assert!(readme.contains(&claim), "README lacks {claim:?}");
    // The comparison: tip deflections (mm) by controller and condition.
    let rows = json(output_of("compare", tmp.path()).join("compare.json"));
    let mut tip: BTreeMap<(String, String), f64> = BTreeMap::new();
    for r in rows.as_array().unwrap() {
        let key = (
            r["label"].as_str().unwrap().to_string(),
            r["condition"].as_str().unwrap().to_string(),
        );
        tip.insert(key, 1e3 * r["max_abs_tip_m"].as_f64().unwrap());
    }
    let worst = |label: &str| {
        tip.iter()
            .filter(|((l, _), _)| l == label)
            .map(|(_, v)| *v)
            .fold(0.0, f64::max)
    };
    let nominal = |label: &str| tip[&(label.to_string(), "nominal".to_string())];
    let claims = [
        format!(
            "less ({:.0} vs {:.0} mm)",
            nominal("shaped-pd"),
            nominal("ampc+stismc")
        ),
        format!(
            "worst case is {:.0} mm\n  against the shaped PD's {:.0} mm",
            worst("ampc-tuned"),
            worst("shaped-pd")
        ),
    ];
    for c in claims {
        assert!(readme.contains(&c), "README lacks {c:?}");
    }
}

#[test]
fn a_hand_edited_number_is_caught() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("docs/guide/src/paper.md")).unwrap();
    let (fresh, _) = regenerate(&text, tmp.path());
    let edited = fresh.replacen("| 2.2044 |", "| 2.2045 |", 1);
    assert_ne!(edited, fresh, "the test needs a number to edit");
    assert_ne!(regenerate(&edited, tmp.path()).0, edited);
}
