//! The verbs every door has: `run --set` edits a scenario before validation, and
//! `simulate SCENARIO --input` drives the scenario's plant with a logged input.

use std::path::Path;

mod common;
use common::{flexlink, stderr};

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The columns `names` of a CSV file, as text (exact: the shortest round-trip floats).
fn columns(path: &Path, names: &[&str]) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().clone();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == *n).unwrap())
        .collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            idx.iter().map(|&i| rec[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn run_set_equals_the_file_that_sets_the_same_key() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("set"), tmp.path().join("file"));
    // Case 3 with np = 500 is case 2 but for its name.
    let o = flexlink(&[
        "run",
        &scenario("paper_case3.toml"),
        "--set",
        "ampc.np=500",
        "--set",
        "name=\"paper case 2 (Np = 500)\"",
        "--no-plots",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = flexlink(&[
        "run",
        &scenario("paper_case2.toml"),
        "--no-plots",
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in ["trajectory.csv", "metrics.json"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
    // A bad edit names the key, exits 2 and writes nothing.
    let bad = tmp.path().join("bad");
    for (set, named) in [
        ("ampc.np=0", "np"),
        ("name.x=1", "name.x"),
        ("ampc", "KEY=VALUE"),
    ] {
        let o = flexlink(&[
            "run",
            &scenario("paper_case3.toml"),
            "--set",
            set,
            "--out",
            bad.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        assert!(stderr(&o).contains(named), "{set}: {}", stderr(&o));
        assert!(!bad.exists());
    }
}

#[test]
fn simulate_with_the_logged_input_of_a_closed_loop_reproduces_its_states() {
    // The closed loop's `u` is the torque held from each sample to the next; replayed
    // open loop on the same plant (no disturbance in case 3), the same RK4 steps see the
    // same inputs: the states agree to the last bit.
    let tmp = tempfile::tempdir().unwrap();
    let (closed, open) = (tmp.path().join("closed"), tmp.path().join("open"));
    let case = scenario("paper_case3.toml");
    let o = flexlink(&[
        "run",
        &case,
        "--no-plots",
        "--out",
        closed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = closed.join("trajectory.csv");
    let o = flexlink(&[
        "simulate",
        &case,
        "--input",
        log.to_str().unwrap(),
        "--no-plots",
        "--out",
        open.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let states = ["t", "theta", "q", "theta_dot", "q_dot"];
    let (a, b) = (
        columns(&log, &states),
        columns(&open.join("trajectory.csv"), &states),
    );
    assert_eq!(a.len(), b.len());
    assert_eq!(a, b);
    // The open-loop file names its input `tau`, and replaying that column reproduces it.
    let again = tmp.path().join("again");
    let o = flexlink(&[
        "simulate",
        &case,
        "--input",
        open.join("trajectory.csv").to_str().unwrap(),
        "--input-column",
        "tau",
        "--no-plots",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(open.join("trajectory.csv")).unwrap(),
        std::fs::read(again.join("trajectory.csv")).unwrap()
    );
}

#[test]
fn simulate_refuses_a_bad_log_by_row_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let case = scenario("paper_case3.toml");
    let out = tmp.path().join("out");
    for (text, named) in [
        ("t,v\n0,1\n1,2\n", "no column `u`"),
        ("t,u\n0,1\n0,2\n", "row 2, column `t`"),
        ("t,u\n0,1\n1,inf\n", "row 2, column `u`"),
        ("t,u\n0,1\n", "at least 2"),
    ] {
        let log = tmp.path().join("log.csv");
        std::fs::write(&log, text).unwrap();
        let o = flexlink(&[
            "simulate",
            &case,
            "--input",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(stderr(&o).contains(named), "{text}: {}", stderr(&o));
        assert!(!out.exists());
    }
    // --input needs a scenario.
    let o = flexlink(&["simulate", "--input", "log.csv"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_failed_run_writes_what_it_did_and_says_why() {
    // A setpoint typed in degrees: the AMPC's problem breaks down within a second.
    let tmp = tempfile::tempdir().unwrap();
    let scenario = tmp.path().join("deg.toml");
    std::fs::write(
        &scenario,
        "name = \"deg\"\nduration_s = 2.0\n[reference]\ntheta_rad = 90.0\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = flexlink(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("in degrees?") && err.contains("1.5708 rad"),
        "{err}"
    );
    assert!(err.contains("small deflections"), "{err}");
    // The directory is whole: the trajectory up to the failure, and failure.json.
    let failure: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("failure.json")).unwrap()).unwrap();
    let samples = failure["samples"].as_u64().unwrap() as usize;
    let rows = std::fs::read_to_string(out.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(
        samples > 0 && rows == samples,
        "{samples} samples, {rows} rows"
    );
    assert!(
        failure["error"]
            .as_str()
            .unwrap()
            .contains("controller failed")
    );
    assert_eq!(failure["warnings"].as_array().unwrap().len(), 2);
    assert!(!out.join("metrics.json").exists());
    // `check` warns too, and still accepts the file (90 rad is a valid setpoint).
    let o = flexlink(&["check", scenario.to_str().unwrap()]);
    assert!(o.status.success() && stderr(&o).contains("in degrees?"));
}

#[test]
fn a_regulation_prints_no_overshoot_percentage() {
    // theta(0) = theta_ref: no move, so no overshoot to speak of (it printed "never %").
    let tmp = tempfile::tempdir().unwrap();
    let scenario = tmp.path().join("hold.toml");
    std::fs::write(
        &scenario,
        "name = \"hold\"\nduration_s = 0.5\ninitial_state = [0.3, 0.0, 0.0, 0.0]\n\
         [reference]\ntheta_rad = 0.3\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = flexlink(&[
        "run",
        scenario.to_str().unwrap(),
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("never %"), "{text}");
    assert!(text.contains("no move"), "{text}");
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
    assert!(metrics["overshoot_pct"].is_null());
}
