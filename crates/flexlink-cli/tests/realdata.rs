//! Against reality: the Quanser Rotary Flexible Link's own logs (`../shared/realdata/`,
//! measured by another lab; read from there, never copied). The identified model must
//! keep beating the manual's lumped model on every validation set and channel, and the
//! documented command must keep producing a model that does.

use std::path::{Path, PathBuf};

mod common;
use common::{flexlink, stderr};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

/// The data directory beside the checkout, or `None` (with a note) when this checkout
/// has none: CI has it; a clone elsewhere may not.
fn realdata() -> Option<PathBuf> {
    let dir = PathBuf::from(repo("../shared/realdata"));
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "note: {} is absent; the real-data checks are skipped",
            dir.display()
        );
        None
    }
}

fn window_fit(
    log: &Path,
    scenario: &str,
    range: Option<&str>,
    windows: &str,
    out: &Path,
) -> (f64, f64) {
    let mut args = vec![
        "validate",
        log.to_str().unwrap(),
        "--scenario",
        scenario,
        "--columns",
        "encoder=theta,strain=alpha",
        "--windows",
        windows,
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    if let Some(r) = range {
        args.extend(["--range", r]);
    }
    let o = flexlink(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("validate.json")).unwrap()).unwrap();
    // The report says what was checked and how to reproduce it.
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Reproduce") && report.contains(scenario.rsplit('/').next().unwrap()));
    std::fs::remove_dir_all(out).unwrap();
    let f = |c: &str| v["window_fit_percent"][c].as_f64().unwrap();
    (f("encoder"), f("strain"))
}

/// The validation sets of the issue: 1-s and 3-s windows of record A's last 20 s (never
/// fitted), and record B (another rig run, 500 Hz, a square wave) in 1-s windows.
fn beats_the_manual(identified: &str, data: &Path, tmp: &Path) {
    let a = data.join("quanser_flexlink_closedloop_random_1khz.csv");
    let b = data.join("quanser_flexlink_closedloop_square_500hz.csv");
    let manual = repo("scenarios/quanser_rfl_manual.toml");
    let sets: [(&Path, Option<&str>, &str, &str); 3] = [
        (&a, Some("40..60"), "20", "A, 1-s windows"),
        (&a, Some("40..58"), "6", "A, 3-s windows"),
        (&b, None, "5", "B, 1-s windows"),
    ];
    for (log, range, windows, what) in sets {
        let m = window_fit(log, &manual, range, windows, &tmp.join("m"));
        let i = window_fit(log, identified, range, windows, &tmp.join("i"));
        assert!(
            i.0 > m.0,
            "{what}: theta {:.1} % identified vs {:.1} % manual",
            i.0,
            m.0
        );
        assert!(
            i.1 > m.1,
            "{what}: alpha {:.1} % identified vs {:.1} % manual",
            i.1,
            m.1
        );
        // The README's headline is these numbers (the shipped model's).
        if what == "A, 1-s windows" && identified.ends_with("quanser_rfl_identified.toml") {
            let readme = std::fs::read_to_string(repo("README.md")).unwrap();
            let claim = format!(
                "at {:.0} % (θ) and {:.0} % (strain) against the manual's\n  parameters' {:.0} % and {:.0} %",
                i.0, i.1, m.0, m.1
            );
            assert!(readme.contains(&claim), "README lacks {claim:?}");
        }
    }
}

#[test]
fn the_shipped_identified_model_beats_the_manuals_on_every_validation_set() {
    let Some(data) = realdata() else { return };
    let tmp = tempfile::tempdir().unwrap();
    beats_the_manual(
        &repo("scenarios/quanser_rfl_identified.toml"),
        &data,
        tmp.path(),
    );
}

#[test]
fn the_documented_command_still_identifies_a_model_that_beats_the_manual() {
    let Some(data) = realdata() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let a = data.join("quanser_flexlink_closedloop_random_1khz.csv");
    let out = tmp.path().join("id");
    // docs/identification.md, "The Quanser link identified".
    let o = flexlink(&[
        "identify",
        a.to_str().unwrap(),
        "--scenario",
        &repo("scenarios/quanser_rfl.toml"),
        "--columns",
        "encoder=theta,strain=alpha",
        "--range",
        "0..40",
        "--windows",
        "40",
        "--fit",
        "plant.beam.ei,plant.beam.hub_inertia,plant.viscous_friction,plant.damping_ratio,plant.coulomb_friction_nm,sensors.strain.gain",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The damping ratio comes out at ~0 with a standard error of ~1e-3: its interval
    // reaches below zero, which the scenario refuses — flagged in identify.json, the
    // report and on standard error; the well-determined stiffness is not.
    let id: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    let crossing = &id["interval_crosses_bound"];
    let damping = crossing["plant.damping_ratio"].as_str().unwrap_or_default();
    assert!(
        damping.contains("lower end") && damping.contains("must not be negative"),
        "{crossing}"
    );
    assert!(crossing["plant.beam.ei"].is_null(), "{crossing}");
    assert!(
        stderr(&o).contains("warning: plant.damping_ratio:"),
        "{}",
        stderr(&o)
    );
    beats_the_manual(
        out.join("identified.toml").to_str().unwrap(),
        &data,
        tmp.path(),
    );
}
