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
