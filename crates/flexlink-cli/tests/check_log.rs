//! `flexlink check SCENARIO --log LOG.csv`: a first log against its scenario — the
//! rate, the encoder's direction and the gauge's sign (issue 34's first hour). The logs
//! are the shipped Quanser scenario's own closed loop (its sensors' readings and its
//! volts), with one wiring reversed at a time, and the real record A.

use std::path::{Path, PathBuf};

mod common;
use common::{flexlink, stderr};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

/// The shipped scenario's 5 s move as a rig would log it, `t` stretched by `time_scale`
/// and the named channels negated.
fn log(dir: &Path, name: &str, time_scale: f64, negate: &[&str]) -> PathBuf {
    let run = dir.join("run");
    if !run.exists() {
        let o = flexlink(&[
            "run",
            &repo("scenarios/quanser_rfl.toml"),
            "--no-plots",
            "--out",
            run.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let text = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).unwrap();
    let (it, iu, ie, is) = (col("t"), col("u_v"), col("y_encoder"), col("y_strain"));
    let sign = |ch: &str| if negate.contains(&ch) { -1.0 } else { 1.0 };
    let mut out = String::from("t,u,encoder,strain\n");
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        out.push_str(&format!(
            "{},{},{},{}\n",
            v[it] * time_scale,
            v[iu],
            sign("encoder") * v[ie],
            sign("strain") * v[is]
        ));
    }
    let path = dir.join(name);
    std::fs::write(&path, out).unwrap();
    path
}

fn check(log: &Path) -> (Option<i32>, String, String) {
    let o = flexlink(&[
        "check",
        &repo("scenarios/quanser_rfl.toml"),
        "--log",
        log.to_str().unwrap(),
    ]);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr(&o),
    )
}

#[test]
fn a_healthy_log_agrees_and_each_reversed_wiring_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, out, err) = check(&log(tmp.path(), "ok.csv", 1.0, &[]));
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("the same rate"), "{out}");
    assert_eq!(out.matches("as the model").count(), 2, "{out}");

    let (code, out, err) = check(&log(tmp.path(), "encoder.csv", 1.0, &["encoder"]));
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(
        err.contains("encoder: the hub turns against the input"),
        "{err}"
    );
    // The gauge is judged against the corrected hub: it is not blamed too.
    assert!(!err.contains("strain:"), "{err}");

    let (code, out, err) = check(&log(tmp.path(), "gauge.csv", 1.0, &["strain"]));
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(err.contains("strain: the strain gauge reads"), "{err}");
    assert!(!err.contains("encoder:"), "{err}");
}

#[test]
fn a_log_at_another_rate_is_named_with_both_rates() {
    // Time stamps stretched by two: the log looks sampled at 250 Hz (the motion is
    // slower too, which the signs survive).
    let tmp = tempfile::tempdir().unwrap();
    let (code, out, err) = check(&log(tmp.path(), "slow.csv", 2.0, &[]));
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(out.contains("A DIFFERENT RATE"), "{out}");
    assert!(
        err.contains("250.0 Hz") && err.contains("500.0 Hz") && err.contains("sample_period"),
        "{err}"
    );
}

#[test]
fn the_real_record_a_has_the_models_signs_and_its_own_rate() {
    let data = PathBuf::from(repo(
        "../shared/realdata/quanser_flexlink_closedloop_random_1khz.csv",
    ));
    if !data.exists() {
        eprintln!("note: {} is absent; skipped", data.display());
        return;
    }
    let o = flexlink(&[
        "check",
        &repo("scenarios/quanser_rfl_identified.toml"),
        "--log",
        data.to_str().unwrap(),
        "--columns",
        "encoder=theta,strain=alpha",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    // Logged at 1 kHz for a 500 Hz scenario: the likeliest mistake, named (exit 2).
    assert_eq!(o.status.code(), Some(2), "{out}{}", stderr(&o));
    assert!(stderr(&o).contains("1000.0 Hz"), "{}", stderr(&o));
    assert_eq!(out.matches("as the model").count(), 2, "{out}");
}
