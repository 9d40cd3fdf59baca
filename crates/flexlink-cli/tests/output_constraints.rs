//! `[[ampc.constraint]]` as a user meets it: bad tables refused by name, the logged
//! slack and violation, and a hard bound the plant cannot meet reported with its time.

use std::path::Path;

mod common;
use common::{flexlink, listing, stderr};

/// A short paper-case run with the given extra TOML after `[ampc]`.
fn scenario(extra: &str) -> String {
    format!(
        "name = \"bounded\"\nduration_s = 1.0\n[plant]\npreset = \"paper\"\n\
         [ampc]\nnp = 500\n{extra}"
    )
}

fn run(dir: &Path, text: &str) -> (std::path::PathBuf, std::process::Output) {
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let o = flexlink(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (out, o)
}

#[test]
fn bad_constraint_tables_exit_2_naming_the_key() {
    let c = "[[ampc.constraint]]\n";
    let cases = [
        (
            format!("{c}output = \"tip\"\nmin = 0.1\nmax = -0.1\n"),
            "ampc.constraint[0].min",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\npoints = 0\n"),
            "ampc.constraint[0].points",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\npoints = 501\n"),
            "ampc.constraint[0].points",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\nat = [1, 501]\n"),
            "ampc.constraint[0].at",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\nat = [0]\n"),
            "ampc.constraint[0].at",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\npoints = 5\nat = [3]\n"),
            "ampc.constraint[0].at",
        ),
        (
            format!("{c}output = \"elbow\"\nmax = 0.1\n"),
            "ampc.constraint[0].output",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\npenalty = -5.0\n"),
            "ampc.constraint[0].penalty",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\nsoft = false\npenalty = 5.0\n"),
            "ampc.constraint[0].penalty",
        ),
        (
            format!("{c}output = \"q3\"\nmax = 0.1\n"),
            "ampc.constraint[0].output",
        ),
        (format!("{c}output = \"tip\"\n"), "ampc.constraint[0].max"),
        (
            format!("{c}output = \"tip\"\nmax = nan\n"),
            "ampc.constraint[0].max",
        ),
        (
            format!(
                "{c}output = \"tip\"\nmax = 0.1\n{c}output = \"theta\"\nmin = 2.0\nmax = 1.0\n"
            ),
            "ampc.constraint[1].min",
        ),
        (
            format!("{c}output = \"tip\"\nmax = 0.1\nbogus = 1\n"),
            "bogus",
        ),
    ];
    for (extra, field) in &cases {
        let tmp = tempfile::tempdir().unwrap();
        let (out, o) = run(tmp.path(), &scenario(extra));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}: {err}");
        assert!(err.contains(field), "{extra}: `{err}` lacks `{field}`");
        assert!(!err.contains("panicked"), "{err}");
        assert!(listing(&out).is_empty());
    }
}

#[test]
fn a_soft_tip_bound_is_logged_in_the_csv_the_metrics_and_a_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tip_constrained.toml"
    );
    let text = std::fs::read_to_string(shipped)
        .unwrap()
        .replace("duration_s = 10.0", "duration_s = 1.0");
    let (out, o) = run(tmp.path(), &text);
    assert!(o.status.success(), "{}", stderr(&o));
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
    let violation = metrics["max_constraint_violation"].as_array().unwrap();
    assert_eq!(violation.len(), 1);
    let active = metrics["active_fraction"].as_f64().unwrap();
    assert!(active > 0.0 && active <= 1.0, "{active}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (slack, tip) = (col("slack"), col("tip_deflection"));
    let mut worst_tip = 0.0f64;
    let mut any_slack = false;
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(v[slack] >= 0.0);
        any_slack |= v[slack] > 0.0;
        worst_tip = worst_tip.max(v[tip].abs() - 0.05);
    }
    // The metric is the plant's excess over the bound, recomputed here from the CSV
    // (printed exactly: shortest round-trip text).
    let reported = violation[0].as_f64().unwrap();
    assert!(
        (reported - worst_tip.max(0.0)).abs() < 1e-9,
        "{reported} vs {worst_tip}"
    );
    assert!(
        any_slack,
        "the torque limit makes the bound give way: slack expected"
    );
    assert!(out.join("constraint_0_tip.svg").exists() && out.join("constraint_0_tip.png").exists());
}

#[test]
fn a_hard_bound_the_plant_cannot_meet_names_the_constraint_and_the_time() {
    let tmp = tempfile::tempdir().unwrap();
    // The torque limit cannot stop the tip in time at the next sample.
    let extra = "u_min_nm = -2.5\nu_max_nm = 2.5\n[[ampc.constraint]]\noutput = \"tip\"\n\
                 min = -0.05\nmax = 0.05\nsoft = false\n";
    let text = scenario(extra).replace("np = 500", "np = 2000");
    let (out, o) = run(tmp.path(), &text);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("ampc.constraint[0]") && err.contains("t = 0."),
        "{err}"
    );
    // The run up to the infeasible sample is kept, marked as failed.
    assert_eq!(
        listing(&out),
        [".flexlink-manifest", "failure.json", "trajectory.csv"]
    );
}

#[test]
fn check_prints_the_constraints_readably() {
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tip_constrained.toml"
    );
    let o = flexlink(&["check", shipped]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        text.contains("ampc.constraint[0]: -0.05 <= tip <= 0.05 at 20"),
        "{text}"
    );
    assert!(text.contains("-2.5 <= u_nom <= 2.5 N m"), "{text}");
    assert!(!text.contains("Some("), "Debug output leaked: {text}");
}
