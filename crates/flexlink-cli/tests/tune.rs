//! `flexlink tune` as a user runs it: a small search improves on the paper's weights
//! under its constraint, is the same for one worker and two, and bad specs are refused
//! naming the field.

use std::path::Path;

mod common;
use common::{flexlink, stderr};

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

const SPEC: &str = r#"
[[param]]
key = "ampc.q_weights[1]"
range = [10.0, 1e6]
scale = "log"
[[param]]
key = "ampc.r_weight"
range = [0.01, 100.0]
scale = "log"
[[objective]]
metric = "max_abs_tip_m"
over = "max"
[[constraint]]
metric = "overshoot_pct"
max = 1.0
[conditions]
builtin = ["nominal", "sine-disturbance"]
"#;

fn write_spec(dir: &Path, extra: &str) -> String {
    let text = format!(
        "scenario = {:?}\n{SPEC}{extra}",
        scenario("paper_case3.toml")
    );
    let p = dir.join("tune.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_search_improves_on_the_start_and_does_not_depend_on_the_workers() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), "");
    let run = |workers: &str, out: &str| {
        let out = tmp.path().join(out);
        let o = flexlink(&[
            "tune",
            &spec,
            "--budget",
            "16",
            "--seed",
            "3",
            "--workers",
            workers,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let (one, two) = (run("1", "w1"), run("2", "w2"));
    let (a, b) = (json(&one.join("tune.json")), json(&two.join("tune.json")));
    for key in ["best", "history", "evaluations"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // 16 in whole generations of 4 + floor(3 ln 2) = 6 candidates.
    assert_eq!(a["evaluations"], 12);
    let best = a["best"]["objective"].as_f64().unwrap();
    let start = a["start"]["objective"].as_f64().unwrap();
    assert!(
        a["best"]["feasible"] == true && best < start,
        "best {best}, start {start}"
    );
    // The best's objective is its metric: the worst tip deflection over both conditions.
    let worst = ["nominal", "sine disturbance"]
        .iter()
        .map(|c| a["best"]["metrics"][c]["max_abs_tip_m"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!((worst - best).abs() < 1e-12, "{worst} vs {best}");
    for c in ["nominal", "sine disturbance"] {
        assert!(a["best"]["metrics"][c]["overshoot_pct"].as_f64().unwrap() <= 1.0);
    }
    // tuned.toml is a scenario that reproduces the best candidate's metrics.
    let tuned = one.join("tuned.toml");
    let run_dir = tmp.path().join("run");
    let o = flexlink(&[
        "run",
        tuned.to_str().unwrap(),
        "--no-plots",
        "--out",
        run_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = json(&run_dir.join("metrics.json"));
    assert_eq!(
        m["max_abs_tip_m"],
        a["best"]["metrics"]["nominal"]["max_abs_tip_m"]
    );
    assert!(m["overshoot_pct"].as_f64().unwrap() <= 1.0);
    // And under the sine disturbance, rerun from its own condition file's table.
    let sine = std::fs::read_to_string(scenario("compare/conditions/sine-disturbance.toml"))
        .unwrap()
        .replace("name = \"sine disturbance\"\n", "");
    let with_sine = tmp.path().join("tuned_sine.toml");
    let text = std::fs::read_to_string(&tuned).unwrap();
    std::fs::write(&with_sine, format!("{text}\n{sine}")).unwrap();
    let sine_dir = tmp.path().join("run_sine");
    let o = flexlink(&[
        "run",
        with_sine.to_str().unwrap(),
        "--no-plots",
        "--out",
        sine_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = json(&sine_dir.join("metrics.json"));
    assert!(m["overshoot_pct"].as_f64().unwrap() <= 1.0);
    assert_eq!(
        m["max_abs_tip_m"],
        a["best"]["metrics"]["sine disturbance"]["max_abs_tip_m"]
    );
    for f in [
        "report.html",
        "objective.svg",
        "tip_nominal.svg",
        "theta_sine_disturbance.png",
    ] {
        assert!(one.join(f).is_file(), "{f}");
    }
}

#[test]
fn bad_specs_are_refused_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = [
        (
            SPEC.replace("max_abs_tip_m", "tip_wobble"),
            "objective[0].metric",
        ),
        (SPEC.replace("[10.0, 1e6]", "[1e6, 10.0]"), "param[0].range"),
        (
            SPEC.replace("[0.01, 100.0]", "[0.0, 100.0]"),
            "param[1].range",
        ),
        (
            SPEC.replace("\"nominal\", ", "\"nominal\", \"moon-gravity\", "),
            "moon-gravity",
        ),
        (
            SPEC.replace("ampc.r_weight", "ampc.no_such_key"),
            "param[1].key",
        ),
        (SPEC.replace("max = 1.0", ""), "constraint[0]"),
        (
            SPEC.replace("max = 1.0", "max = 1.0\nconditions = [\"windy\"]"),
            "constraint[0].conditions",
        ),
        (
            SPEC.replace(
                "builtin = [\"nominal\", \"sine-disturbance\"]",
                "builtin = []",
            ),
            "no condition",
        ),
    ];
    for (i, (spec, needle)) in bad.iter().enumerate() {
        let p = tmp.path().join(format!("bad{i}.toml"));
        std::fs::write(
            &p,
            format!("scenario = {:?}\n{spec}", scenario("paper_case3.toml")),
        )
        .unwrap();
        let out = tmp.path().join("o");
        let o = flexlink(&[
            "tune",
            p.to_str().unwrap(),
            "--budget",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{needle}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle),
            "expected {needle:?} in {}",
            stderr(&o)
        );
        assert!(!out.exists());
    }
    let spec = write_spec(tmp.path(), "");
    for (flag, value) in [
        ("--budget", "0"),
        ("--budget", "100001"),
        ("--workers", "0"),
    ] {
        let o = flexlink(&[
            "tune",
            &spec,
            flag,
            value,
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(stderr(&o).contains(flag), "{flag}: {}", stderr(&o));
    }
}

#[test]
fn the_shipped_quanser_tuning_meets_the_session_limits_at_nearby_gains() {
    // scenarios/quanser_rfl_identified_tuned.toml is the tuned.toml of
    // scenarios/tune/quanser_identified.toml. That spec's bounds are tighter than the
    // session's limits by the scatter that friction, quantization and the sliding mode
    // put between runs whose gains differ in the ninth digit (0.3 % of overshoot, 2 mrad
    // of final hub error; measured, docs/identification.md). Judged by the spec at the
    // session's limits (the tip's and the peak voltage's, smooth in the gains, 1 % over
    // the spec's for other machines' floating point; 9 V/s of variation after settling),
    // the tuning must be feasible at its own gains and at
    // gains a few parts in a billion away: a search's lucky run would not be.
    let tmp = tempfile::tempdir().unwrap();
    let spec = std::fs::read_to_string(scenario("tune/quanser_identified.toml")).unwrap();
    let line = "scenario = \"../quanser_rfl_identified.toml\"";
    assert!(
        spec.contains(line),
        "the spec tunes the identified scenario"
    );
    let mut session = spec.clone();
    for (from, to) in [
        ("max = 0.7\n", "max = 1.0\n"),
        ("max = 0.006 ", "max = 0.008 "),
        ("max = 0.022 ", "max = 0.02222 "),
        ("max = 5.0 ", "max = 9.0 "),
        ("max = 4.0 ", "max = 4.04 "),
    ] {
        assert!(session.contains(from), "the spec's bound {from:?}");
        session = session.replace(from, to);
    }
    let tuned_text =
        std::fs::read_to_string(scenario("quanser_rfl_identified_tuned.toml")).unwrap();
    let recorded: f64 = tuned_text
        .lines()
        .find_map(|l| l.strip_prefix("# objective "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("the header records the objective");
    let mut table: toml::Table = toml::from_str(&tuned_text).unwrap();
    let r = table["ampc"]["r_weight"].as_float().unwrap();
    for k in 0..4 {
        let nearby = r * (1.0 + k as f64 * 1e-9);
        table["ampc"]
            .as_table_mut()
            .unwrap()
            .insert("r_weight".into(), toml::Value::Float(nearby));
        let file = tmp.path().join(format!("tuned{k}.toml"));
        std::fs::write(&file, toml::to_string(&table).unwrap()).unwrap();
        let spec_path = tmp.path().join(format!("spec{k}.toml"));
        std::fs::write(
            &spec_path,
            session.replace(line, &format!("scenario = {:?}", file.to_str().unwrap())),
        )
        .unwrap();
        let out = tmp.path().join(format!("t{k}"));
        let o = flexlink(&[
            "tune",
            spec_path.to_str().unwrap(),
            "--budget",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let j = json(&out.join("tune.json"));
        assert_eq!(
            j["start"]["feasible"], true,
            "r_weight {nearby}: {}",
            j["start"]
        );
        // The objective is the worst settling time: one 2-ms sample is 0.12 % of it, so
        // 1 % allows a few samples between nearby gains and machines.
        let now = j["start"]["objective"].as_f64().unwrap();
        assert!(
            (now - recorded).abs() < 0.01 * recorded,
            "{now} vs {recorded}"
        );
    }
    // And the arm is the identified one: the same plant, actuator and sensors.
    let identified: toml::Table =
        toml::from_str(&std::fs::read_to_string(scenario("quanser_rfl_identified.toml")).unwrap())
            .unwrap();
    for key in ["plant", "actuator", "sensors", "estimator", "step_s"] {
        assert_eq!(table.get(key), identified.get(key), "{key}");
    }
}
