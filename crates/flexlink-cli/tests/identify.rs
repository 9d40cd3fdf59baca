//! `flexlink excite` and `flexlink identify` as a user runs them: an experiment on the
//! Quanser scenario identified back, the identified scenario run, validation on a second
//! log, and bad input refused with the field named.

use std::path::{Path, PathBuf};

mod common;
use common::{flexlink, stderr};

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The Quanser scenario with its beam's stiffness and hub inertia and the damping 25 %
/// off: the model to be identified.
fn perturbed_quanser(dir: &Path, extra_plant: &str) -> PathBuf {
    let text = std::fs::read_to_string(scenario("quanser_rfl.toml")).unwrap();
    let text = text.replace(
        "preset = \"quanser-rfl\"",
        &format!(
            "preset = \"quanser-rfl\"\ndamping_ratio = 0.015\n{extra_plant}\n[plant.beam]\nei = 0.14\nhub_inertia = 0.0026"
        ),
    );
    let path = dir.join("start.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn excite(dir: &Path, name: &str, scenario: &str, seed: &str) -> PathBuf {
    excite_band(dir, name, scenario, seed, "0.1..10")
}

fn excite_band(dir: &Path, name: &str, scenario: &str, seed: &str, band: &str) -> PathBuf {
    let out = dir.join(name);
    let o = flexlink(&[
        "excite",
        scenario,
        "--signal",
        "prbs",
        "--duration",
        "10",
        "--closed-loop-kp",
        "5",
        "--seed",
        seed,
        "--band",
        band,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    out.join("log.csv")
}

#[test]
fn an_experiment_on_the_quanser_arm_is_identified_back_and_the_result_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let truth = scenario("quanser_rfl.toml");
    let log = excite(tmp.path(), "ex", &truth, "1");
    let second = excite(tmp.path(), "ex2", &truth, "2");
    let start = perturbed_quanser(tmp.path(), "");
    let out = tmp.path().join("id");
    let o = flexlink(&[
        "identify",
        log.to_str().unwrap(),
        "--scenario",
        start.to_str().unwrap(),
        "--fit",
        "plant.beam.ei,plant.beam.hub_inertia,plant.damping_ratio",
        "--validate",
        second.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let id = json(&out.join("identify.json"));
    // The truth: the quanser-rfl preset (BeamParameters::quanser_rfl, damping 0.02).
    let truth_values = [
        ("plant.beam.ei", 0.1864),
        ("plant.beam.hub_inertia", 0.00208),
        ("plant.damping_ratio", 0.02),
    ];
    for (k, v) in truth_values {
        let est = id["estimates"][k].as_f64().unwrap();
        let se = id["std_errors"][k].as_f64().unwrap();
        assert!((est - v).abs() < 3.0 * se, "{k}: {est} +- {se} vs {v}");
        let ci = &id["ci95"][k];
        assert!(ci[0].as_f64().unwrap() < est && est < ci[1].as_f64().unwrap());
    }
    assert_eq!(id["identifiable"], true);
    assert_eq!(id["correlation"].as_array().unwrap().len(), 3);
    for ch in ["encoder", "strain"] {
        let fit = id["fit_percent"][ch].as_f64().unwrap();
        let val = id["validation"]["fit_percent"][ch].as_f64().unwrap();
        // A correct model fits a second experiment as well as the first: the two
        // differ only by their noise realizations.
        assert!(
            fit > 90.0 && (fit - val).abs() < 3.0,
            "{ch}: fit {fit}, validation {val}"
        );
    }
    for f in [
        "identified.toml",
        "report.html",
        "fit_encoder.svg",
        "residuals_strain.png",
        "autocorrelation_encoder.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // identified.toml is a scenario: its run follows the true plant's run.
    let (a, b) = (tmp.path().join("run_id"), tmp.path().join("run_truth"));
    let identified = out.join("identified.toml");
    for (s, dir) in [(identified.to_str().unwrap(), &a), (truth.as_str(), &b)] {
        let o = flexlink(&["run", s, "--no-plots", "--out", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let theta = |dir: &Path| -> Vec<f64> {
        let mut r = csv::Reader::from_path(dir.join("trajectory.csv")).unwrap();
        let i = r
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == "theta")
            .unwrap();
        r.records()
            .map(|rec| rec.unwrap()[i].parse().unwrap())
            .collect()
    };
    let (ta, tb) = (theta(&a), theta(&b));
    let worst = ta
        .iter()
        .zip(&tb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // The estimates are within about 1e-3 (relative) of the truth; a 45° move under
    // such parameter errors moves by well under a milliradian (the encoder's count is
    // 1.5 mrad).
    assert!(
        worst < 1.5e-3,
        "identified vs true closed loop: {worst} rad"
    );
}

#[test]
fn a_model_missing_a_mode_validates_visibly_worse() {
    let tmp = tempfile::tempdir().unwrap();
    // The truth has two modes; the model to fit one.
    let text = std::fs::read_to_string(scenario("quanser_rfl.toml")).unwrap();
    let two = text.replace(
        "preset = \"quanser-rfl\"",
        "preset = \"quanser-rfl\"\nbeam = { modes = 2 }",
    );
    let truth = tmp.path().join("two_modes.toml");
    std::fs::write(&truth, &two).unwrap();
    // A band that reaches the second mode (about 20 Hz clamped): what the one-mode
    // model cannot follow.
    let log = excite_band(tmp.path(), "ex", truth.to_str().unwrap(), "1", "0.1..60");
    let second = excite_band(tmp.path(), "ex2", truth.to_str().unwrap(), "2", "0.1..60");
    let fit_with = |model: &str, name: &str| {
        let out = tmp.path().join(name);
        let o = flexlink(&[
            "identify",
            log.to_str().unwrap(),
            "--scenario",
            model,
            "--fit",
            "plant.beam.ei,plant.damping_ratio",
            "--validate",
            second.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ]);
        assert!(o.status.code() == Some(0), "{}", stderr(&o));
        json(&out.join("identify.json"))["validation"]["fit_percent"]["strain"]
            .as_f64()
            .unwrap()
    };
    let right = fit_with(truth.to_str().unwrap(), "two");
    let wrong = fit_with(&scenario("quanser_rfl.toml"), "one");
    assert!(
        right > wrong + 5.0,
        "two modes {right} %, one mode {wrong} %"
    );
}

#[test]
fn bad_logs_and_keys_are_refused_naming_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("quanser_rfl.toml");
    let write = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good =
        "t,u,encoder,strain\n0,0,0,0\n0.002,1,0,0\n0.004,1,0.0015,0.001\n0.006,1,0.003,0.002\n";
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        (
            write("no_t.csv", "u,encoder,strain\n0,0,0\n"),
            vec!["plant.damping_ratio"],
            "no column `t`",
        ),
        (
            write(
                "back.csv",
                "t,u,encoder,strain\n0,0,0,0\n0.002,0,0,0\n0.001,0,0,0\n",
            ),
            vec!["plant.damping_ratio"],
            "time must increase",
        ),
        (
            write("nan.csv", "t,u,encoder,strain\n0,0,0,0\n0.002,NaN,0,0\n"),
            vec!["plant.damping_ratio"],
            "row 2, column `u`",
        ),
        (
            write("no_strain.csv", "t,u,encoder\n0,0,0\n0.002,0,0\n"),
            vec!["plant.damping_ratio"],
            "no column `strain`",
        ),
        (
            write("good.csv", good),
            vec!["plant.nonsense"],
            "plant.nonsense",
        ),
        (
            write("good2.csv", good),
            vec!["plant.preset"],
            "not a number",
        ),
        (write("good3.csv", good), vec![""], "--fit"),
        (
            write(
                "short.csv",
                "t,u,encoder,strain\n0,0,0,0\n0.002,1,0,0\n0.004,1,0.0015,0.001\n",
            ),
            vec![
                "plant.beam.ei,plant.beam.hub_inertia,plant.damping_ratio,plant.viscous_friction,plant.coulomb_friction_nm,sensors.strain.gain,sensors.strain.offset",
            ],
            "too short",
        ),
    ];
    for (log, fit, needle) in cases {
        let out = tmp.path().join("o");
        let o = flexlink(&[
            "identify",
            &log,
            "--scenario",
            &s,
            "--fit",
            fit[0],
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{log} {fit:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle),
            "{log}: expected {needle:?} in {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"));
        assert!(!out.exists(), "no output directory for refused input");
    }
    let log = write("good4.csv", good);
    for (flags, needle) in [
        (
            vec!["--horizon", "3"],
            "--horizon: applies to the prediction-error criterion",
        ),
        (vec!["--criterion", "pem"], "--criterion: `pem`"),
        (
            vec!["--criterion", "prediction-error", "--horizon", "0"],
            "--horizon: 0",
        ),
    ] {
        let out = tmp.path().join("o");
        let mut args = vec![
            "identify",
            &log,
            "--scenario",
            &s,
            "--fit",
            "plant.damping_ratio",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(flags);
        let o = flexlink(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{needle:?} in {}", stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn a_fit_that_does_not_converge_says_so_and_exits_1_with_the_last_iterate() {
    let tmp = tempfile::tempdir().unwrap();
    let log = excite(tmp.path(), "ex", &scenario("quanser_rfl.toml"), "1");
    let start = perturbed_quanser(tmp.path(), "");
    let out = tmp.path().join("id");
    let o = flexlink(&[
        "identify",
        log.to_str().unwrap(),
        "--scenario",
        start.to_str().unwrap(),
        "--fit",
        "plant.beam.ei,plant.beam.hub_inertia,plant.damping_ratio",
        "--max-evaluations",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("did not converge"), "{}", stderr(&o));
    let id = json(&out.join("identify.json"));
    assert_eq!(id["converged"], false);
    assert!(
        std::fs::read_to_string(out.join("identified.toml"))
            .unwrap()
            .contains("DID NOT CONVERGE")
    );
}

#[test]
fn excite_refuses_an_amplitude_beyond_the_limits() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ex");
    let o = flexlink(&[
        "excite",
        &scenario("quanser_rfl.toml"),
        "--signal",
        "chirp",
        "--amplitude",
        "12",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--amplitude") && stderr(&o).contains("limit"),
        "{}",
        stderr(&o)
    );
    for (flag, value) in [
        ("--band", "5..1"),
        ("--duration", "0"),
        ("--closed-loop-kp", "-1"),
    ] {
        let o = flexlink(&[
            "excite",
            &scenario("quanser_rfl.toml"),
            "--signal",
            "multisine",
            flag,
            value,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(stderr(&o).contains(flag), "{flag}: {}", stderr(&o));
    }
    assert!(!out.exists());
}

/// `flexlink rig --play` runs the designed experiment through the rig loop: against the
/// lockstep emulator of the same scenario its `log.csv` is `excite`'s, value for value.
#[test]
fn rig_play_reproduces_the_designed_experiment_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("quanser_rfl.toml");
    let log = excite(tmp.path(), "ex", &s, "4");
    let excitation = log.with_file_name("excitation.csv");
    let rig_out = tmp.path().join("rig");
    // A patient watchdog: lockstep on a loaded machine may pause past the scenario's 20 ms.
    let (mut rig, addr) = common::rig::start_rig(
        &s,
        &rig_out,
        &[
            "--closed-loop-kp",
            "5",
            "--watchdog-ms",
            "5000",
            "--play",
            excitation.to_str().unwrap(),
        ],
    );
    let em = tmp.path().join("em");
    let o = flexlink(&[
        "emulate",
        &s,
        "--controller",
        &addr,
        "--lockstep",
        "--duration",
        "10",
        "--out",
        em.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(rig.wait().unwrap().success());
    let read = |p: &Path| -> Vec<Vec<f64>> {
        let mut r = csv::Reader::from_path(p).unwrap();
        r.records()
            .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let (played, designed) = (read(&rig_out.join("log.csv")), read(&log));
    assert_eq!(played.len(), designed.len());
    assert!(
        played == designed,
        "the played experiment differs from the designed one"
    );
}

#[test]
fn validate_reports_the_fit_of_the_true_model_with_its_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let truth = scenario("quanser_rfl.toml");
    let log = excite(tmp.path(), "exp", &truth, "4");
    let out = tmp.path().join("val");
    let o = flexlink(&[
        "validate",
        log.to_str().unwrap(),
        "--scenario",
        &truth,
        "--windows",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&out.join("validate.json"));
    // The model that made the log, up to the sensors' noise and quantization.
    for c in ["encoder", "strain"] {
        let fit = v["window_fit_percent"][c].as_f64().unwrap();
        assert!(fit > 90.0, "{c}: {fit}");
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Reproduce") && report.contains("quanser_rfl.toml"));
    // The series behind the figures, for a user's own analysis (a residual spectrum).
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t,encoder,encoder_model,strain,strain_model")
    );
    assert_eq!(lines.count() as u64, v["samples"].as_u64().unwrap());
    // Where the residual's power lies: the bands hold all of it, and the spectra's CSV
    // runs from 0 to the Nyquist frequency in steps of one over a window's length.
    for c in ["encoder", "strain"] {
        let bands = v["residual_bands"][c].as_array().unwrap();
        for key in ["residual_percent", "measured_percent"] {
            let total: f64 = bands.iter().map(|b| b[key].as_f64().unwrap()).sum();
            assert!((total - 100.0).abs() < 1e-9, "{c} {key}: {total}");
        }
    }
    let spectrum = std::fs::read_to_string(out.join("validation_spectrum.csv")).unwrap();
    let mut rows = spectrum.lines();
    assert_eq!(
        rows.next(),
        Some("frequency_hz,encoder_residual,encoder_measured,strain_residual,strain_measured")
    );
    let freqs: Vec<f64> = rows
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    let samples = v["samples"].as_f64().unwrap();
    let dt = 1.0 / 500.0; // the Quanser scenario's step
    let window = (samples / 2.0).floor();
    assert_eq!(freqs.len() as f64, (window / 2.0).floor() + 1.0);
    assert!((freqs[1] - 1.0 / (window * dt)).abs() < 1e-6 * freqs[1]);
    assert!(report.contains("Where the residual is"));
    for stem in [
        "validation_encoder",
        "validation_residuals_strain",
        "validation_autocorrelation_encoder",
        "validation_spectrum_strain",
    ] {
        for ext in ["svg", "png", "pdf"] {
            assert!(out.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
        assert!(
            report.contains(&format!("fig-{stem}")),
            "{stem} not in the report"
        );
    }
    // One sample ahead through the filter: the true model predicts as well as it
    // simulates (the same bound), and the report says which was compared.
    let ahead = tmp.path().join("ahead");
    let o = flexlink(&[
        "validate",
        log.to_str().unwrap(),
        "--scenario",
        &truth,
        "--criterion",
        "prediction-error",
        "--no-plots",
        "--out",
        ahead.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = json(&ahead.join("validate.json"));
    assert_eq!(p["criterion"], "prediction-error");
    assert_eq!(p["horizon"], 1);
    for c in ["encoder", "strain"] {
        let one = p["fit_percent"][c].as_f64().unwrap();
        assert!(one > 90.0, "{c}: {one}");
    }
    let report = std::fs::read_to_string(ahead.join("report.html")).unwrap();
    assert!(report.contains("predicted 1 sample(s) ahead"));
}
