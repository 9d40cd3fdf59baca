//! Arbitrary mutations of the shipped scenarios never panic and never hang: each is
//! refused with a named error, or runs (shortened) to a result or a runtime error within
//! a bound; and `check` and `run` agree on which it is.

use std::sync::mpsc;
use std::time::Duration;

use flexlink::scenario::{PAPER_SCENARIOS, Scenario, ScenarioError};
use flexlink::studies::paper::ROBUST_STISMC_SCENARIO;
use proptest::prelude::*;
use proptest::strategy::ValueTree;

/// Values that have broken parsers and numerical kernels before.
fn edge_value() -> impl Strategy<Value = toml::Value> {
    use toml::Value::*;
    prop_oneof![
        Just(Float(0.0)),
        Just(Float(-1.0)),
        Just(Float(1e308)),
        Just(Float(-1e308)),
        Just(Float(5e-324)),
        Just(Float(f64::NAN)),
        Just(Float(f64::INFINITY)),
        Just(Integer(0)),
        Just(Integer(-1)),
        Just(Integer(i64::MAX)),
        Just(String("zoh".into())),
        Just(Boolean(true)),
        Just(Array(vec![Float(1.0), Float(2.0), Float(3.0)])),
        Just(Array(Vec::new())),
        (-1e3f64..1e3).prop_map(Float),
        (0i64..5000).prop_map(Integer),
    ]
}

/// Every `(path, key)` of a table, tables of arrays included.
fn keys(table: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in table {
        prefix.push(k.clone());
        out.push(prefix.clone());
        match v {
            toml::Value::Table(t) => keys(t, prefix, out),
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::Value::Table(t) = item {
                        prefix.push(i.to_string());
                        keys(t, prefix, out);
                        prefix.pop();
                    }
                }
            }
            _ => {}
        }
        prefix.pop();
    }
}

fn slot<'a>(table: &'a mut toml::Table, path: &[String]) -> Option<&'a mut toml::Value> {
    let (first, rest) = path.split_first()?;
    let mut here = table.get_mut(first)?;
    for part in rest {
        here = match here {
            toml::Value::Table(t) => t.get_mut(part)?,
            toml::Value::Array(a) => a.get_mut(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(here)
}

const SHIPPED: [&str; 5] = [
    PAPER_SCENARIOS[0].1,
    PAPER_SCENARIOS[1].1,
    PAPER_SCENARIOS[2].1,
    ROBUST_STISMC_SCENARIO,
    include_str!("../../../scenarios/tip_constrained.toml"),
];

/// Extra keys a mutation may add (valid and invalid).
const ADDITIONS: [(&str, &str); 6] = [
    ("plant", "preset"),
    ("plant", "beam"),
    ("ampc", "u_max_nm"),
    ("ampc", "du_max_nm"),
    ("ism", "lambda"),
    ("estimator", "kind"),
];

fn mutate(base: usize, picks: &[(usize, toml::Value)], adds: &[(usize, toml::Value)]) -> String {
    let mut table: toml::Table = toml::from_str(SHIPPED[base]).unwrap();
    let mut all = Vec::new();
    keys(&table, &mut Vec::new(), &mut all);
    for (i, value) in picks {
        let path = &all[i % all.len()];
        if let Some(v) = slot(&mut table, path) {
            *v = value.clone();
        }
    }
    for (i, value) in adds {
        let (t, k) = ADDITIONS[i % ADDITIONS.len()];
        if let toml::Value::Table(sub) = table
            .entry(t)
            .or_insert_with(|| toml::Value::Table(Default::default()))
        {
            sub.insert(k.to_string(), value.clone());
        }
    }
    toml::to_string(&table).unwrap_or_default()
}

/// Validate, then run at most 0.05 s of the scenario (the bound is on the work per
/// step, which a hang would exceed by orders of magnitude).
fn outcome(text: &str) -> Result<Result<(), String>, ScenarioError> {
    let mut scenario = Scenario::from_toml_str(text)?;
    scenario.settings.duration_s = scenario.settings.duration_s.min(0.05);
    if scenario.settings.duration_s < scenario.settings.step_s {
        scenario.settings.duration_s = scenario.settings.step_s;
    }
    Ok(scenario
        .run(&mut |_| {})
        .map(|_| ())
        .map_err(|e| e.to_string()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenarios_are_refused_by_name_or_run_within_a_bound(
        base in 0usize..SHIPPED.len(),
        picks in proptest::collection::vec((any::<usize>(), edge_value()), 1..4),
        adds in proptest::collection::vec((any::<usize>(), edge_value()), 0..2),
    ) {
        let text = mutate(base, &picks, &adds);
        let (tx, rx) = mpsc::channel();
        let job = text.clone();
        std::thread::spawn(move || {
            let r = std::panic::catch_unwind(|| outcome(&job).map_err(|e| e.to_string()));
            let _ = tx.send(r.map_err(|_| ()));
        });
        // 60 s for at most 50 steps of a 5-mode model: only a hang or a runaway loop
        // could exceed it, not a slow machine.
        let result = rx.recv_timeout(Duration::from_secs(60));
        prop_assert!(result.is_ok(), "hung on:\n{}", text);
        let result = result.unwrap();
        prop_assert!(result.is_ok(), "panicked on:\n{}", text);
        if let Err(message) = result.unwrap() {
            // A refusal names a field or says what did not parse.
            prop_assert!(
                message.contains("field `") || message.starts_with("malformed scenario"),
                "unnamed refusal `{}` for\n{}", message, text
            );
        }
    }
}

#[test]
fn check_and_run_agree_on_validity() {
    // The CLI's `check` and `run` on the same mutated files: both refuse (exit 2) or
    // both accept (check 0; run 0 or a runtime failure 1).
    let tmp = tempfile::tempdir().unwrap();
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = (
        0usize..3,
        proptest::collection::vec((any::<usize>(), edge_value()), 1..3),
    );
    let (mut accepted, mut refused) = (0, 0);
    for n in 0..24 {
        let (base, picks) = strategy.new_tree(&mut runner).unwrap().current();
        let mut table: toml::Table = toml::from_str(&mutate(base, &picks, &[])).unwrap();
        // Keep each run short, whatever was mutated.
        table.insert("duration_s".into(), toml::Value::Float(0.05));
        let path = tmp.path().join(format!("m{n}.toml"));
        std::fs::write(&path, toml::to_string(&table).unwrap()).unwrap();
        let p = path.to_str().unwrap();
        let out = tmp.path().join(format!("out{n}"));
        let bin = env!("CARGO_BIN_EXE_flexlink");
        let check = std::process::Command::new(bin)
            .args(["check", p])
            .output()
            .unwrap();
        let run = std::process::Command::new(bin)
            .args(["run", p, "--no-plots", "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        let (c, r) = (check.status.code(), run.status.code());
        match c {
            Some(0) => accepted += 1,
            _ => refused += 1,
        }
        let agree = match c {
            Some(0) => matches!(r, Some(0) | Some(1)),
            Some(2) => r == Some(2),
            _ => false,
        };
        assert!(
            agree,
            "check {c:?} vs run {r:?} on {}:\n{}\n{}",
            p,
            String::from_utf8_lossy(&check.stderr),
            String::from_utf8_lossy(&run.stderr)
        );
    }
    // Both outcomes occur, so that the agreement means something.
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
}
