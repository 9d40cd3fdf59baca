//! The guide's Commands page (`docs/guide/src/commands.md`) against the binary: every
//! sub-command `flexlink --help` lists has a row, and every long flag of its `--help`
//! appears in its rows — so that a flag added to a command cannot go undocumented.

mod common;
use common::flexlink;

/// The sub-commands of `flexlink --help` (the lines under "Commands:").
fn commands() -> Vec<String> {
    let help = String::from_utf8(flexlink(&["--help"]).stdout).unwrap();
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|c| c != "help")
        .collect()
}

/// The long flags of `flexlink COMMAND --help`, but `--help`.
fn flags(command: &str) -> Vec<String> {
    let help = String::from_utf8(flexlink(&[command, "--help"]).stdout).unwrap();
    help.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            // "-o, --out <OUT>": the long flag after a short one.
            let l = match l.as_bytes() {
                [b'-', c, b',', ..] if *c != b'-' => &l[4..],
                _ => l,
            };
            l.strip_prefix("--")
                .map(|r| format!("--{}", r.split([' ', '=']).next().unwrap_or("")))
        })
        .filter(|f| f != "--help" && f != "--version")
        .collect()
}

#[test]
fn the_commands_page_has_every_command_and_every_flag() {
    let page = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/guide/src/commands.md"
    ))
    .unwrap();
    let all = commands();
    assert!(all.len() >= 17, "{all:?}");
    let mut missing = Vec::new();
    for c in &all {
        let rows: String = page
            .lines()
            .filter(|l| l.starts_with(&format!("| `flexlink {c}")))
            .collect::<Vec<_>>()
            .join("\n");
        if rows.is_empty() {
            missing.push(format!("no row for `flexlink {c}`"));
            continue;
        }
        for f in flags(c) {
            // `--figure-style` is documented once, below the table, with the commands
            // that take it.
            let documented = if f == "--figure-style" {
                page.contains("`--figure-style paper` of the commands that draw")
            } else {
                rows.contains(&f)
            };
            if !documented {
                missing.push(format!("`flexlink {c}`: {f}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "the Commands page lacks:\n{}",
        missing.join("\n")
    );
}

/// `--figure-style` is offered only by commands that draw figures.
#[test]
fn the_figure_style_is_a_flag_of_the_drawing_commands_only() {
    for c in [
        "check",
        "fmu",
        "sdk",
        "bench",
        "emulate",
        "sweep",
        "montecarlo",
        "animate",
    ] {
        assert!(!flags(c).contains(&"--figure-style".to_string()), "{c}");
    }
    for c in ["paper", "run", "compare", "identify", "tune"] {
        assert!(flags(c).contains(&"--figure-style".to_string()), "{c}");
    }
}
