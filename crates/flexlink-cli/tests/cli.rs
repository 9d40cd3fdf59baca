//! The command line as a user meets it: outputs, error messages, exit codes, and no
//! partial results left behind.

use std::path::Path;
use std::process::Output;

mod common;
use common::{flexlink, listing, stderr};

fn write_scenario(dir: &Path, text: &str) -> String {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// `flexlink run` on a scenario given as text, in a fresh temporary directory: the
/// directory (kept alive by the caller), the output path and the process output.
fn run_text(text: &str, extra: &[&str]) -> (tempfile::TempDir, std::path::PathBuf, Output) {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = write_scenario(tmp.path(), text);
    let out = tmp.path().join("out");
    let mut args = vec!["run", &scenario, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = flexlink(&args);
    (tmp, out, o)
}

const SHORT: &str = r#"
name = "short"
duration_s = 1.0
[ampc]
np = 500
[ism]
kind = "super-twisting"
form = "eq34"
[[disturbance]]
kind = "sine"
amplitude_nm = 0.4
frequency_hz = 1.0
"#;

#[test]
fn run_writes_trajectory_metrics_and_figures() {
    let (_tmp, out, o) = run_text(SHORT, &["--compare-nominal"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("t,theta,q,theta_dot,q_dot,u_nom,u_ism,u,disturbance,s")
    );
    assert_eq!(lines.count(), 1001, "one row per sample, t = 0..=1 s");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "overshoot_pct",
        "paper_overshoot_pct",
        "settling_time_s",
        "max_abs_q",
        "rmse_q",
        "max_abs_u",
        "max_abs_s",
        "ism_total_variation_per_s",
        "max_abs_theta_deviation",
        "max_abs_q_deviation",
        "gain_check",
    ] {
        assert!(json.get(key).is_some(), "metrics.json lacks {key}");
    }
    for fig in ["theta", "q", "torque", "sliding_variable"] {
        for ext in ["svg", "png"] {
            let f = out.join(format!("{fig}.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
    // No hidden staging or partial files; the manifest of what this run wrote.
    assert!(
        listing(&out)
            .iter()
            .all(|f| !f.starts_with('.') || f == ".flexlink-manifest"),
        "{:?}",
        listing(&out)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("settling time") && stdout.contains("gain check"));
}

#[test]
fn no_plots_skips_figures() {
    let (_tmp, out, o) = run_text(SHORT, &["--no-plots"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        listing(&out),
        [
            ".flexlink-manifest",
            "metrics.json",
            "report.html",
            "trajectory.csv"
        ]
    );
}

#[test]
fn invalid_scenarios_exit_2_naming_the_field_and_write_nothing() {
    let cases = [
        ("duration_s = 10.0\nbogus = 1\n", "bogus"),
        ("duration_s = [1.0\n", "malformed"),
        ("[ampc]\nnp = 1\nnc = 2\n", "ampc.np"),
        ("[ampc]\nnc = 0\n", "ampc.nc"),
        ("[ampc]\nnp = 0\n", "ampc.np"),
        ("[ampc]\nnp = -5\n", "np"),
        ("[ampc]\nr_weight = 0.0\n", "ampc.r_weight"),
        ("[ampc]\nq_weights = [10.0, nan]\n", "ampc.q_weights[1]"),
        ("[ampc]\nq_weights = [10.0]\n", "ampc.q_weights"),
        ("step_s = 0.0\n", "step_s"),
        ("step_s = 1.0\n", "step_s"),
        ("duration_s = -1.0\n", "duration_s"),
        ("duration_s = inf\n", "duration_s"),
        ("[plant]\nmodal_mass = -0.3\n", "plant.modal_mass"),
        ("[plant]\ndamping_ratio = -0.01\n", "plant.damping_ratio"),
        (
            "[plant]\npreset = \"beam\"\n[plant.beam]\nlength_m = 0.0\n",
            "plant.beam.length_m",
        ),
        (
            "[plant]\npreset = \"beam\"\n[plant.beam]\nmodes = 9\n",
            "plant.beam.modes",
        ),
        ("[plant]\nbeam = { modes = 2 }\n", "plant.beam"),
        ("[model]\nrigid_inertia = -1.0\n", "model.rigid_inertia"),
        ("initial_state = [0.0, 0.0]\n", "initial_state"),
        ("[reference]\ntheta_rad = nan\n", "reference.theta_rad"),
        ("[ampc]\nu_min_nm = 0.5\n", "ampc.u_min_nm"),
        ("[ampc]\nnp = 100000000\n", "ampc.np"),
        ("[ampc]\nhorizon = \"dense\"\nnp = 200000\n", "ampc.np"),
        ("[ampc]\nnc = 5000\nnp = 10000\n", "ampc.nc"),
        ("duration_s = 3600.0\nstep_s = 1e-6\n", "duration_s"),
        (
            "[ampc]\nu_max_nm = 1.0\nu_min_nm = -2.0\ndu_max_nm = 0.0\n",
            "ampc.du_max_nm",
        ),
        ("[ampc]\nu_max_nm = inf\n", "ampc.u_max_nm"),
    ];
    for (text, field) in cases {
        let (_tmp, out, o) = run_text(text, &[]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(field),
            "{text}: message `{}` lacks `{field}`",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"));
        assert!(listing(&out).is_empty(), "{text}: left {:?}", listing(&out));
    }
}

#[test]
fn unreadable_file_and_unwritable_output_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let o = flexlink(&["run", tmp.path().join("missing.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.toml"));

    // An output "directory" below a regular file cannot be created.
    let scenario = write_scenario(tmp.path(), SHORT);
    let blocker = tmp.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let out = blocker.join("out");
    let o = flexlink(&["run", &scenario, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("out"));
    let o = flexlink(&["paper", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_diverging_run_says_when_and_why_and_leaves_only_its_failure() {
    // A divergence bound of 1 rad is crossed on the way to theta_ref = pi/2.
    let (_tmp, out, o) = run_text("divergence_bound = 1.0\n", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("diverged at t =") && msg.contains("|theta_dot|"),
        "{msg}"
    );
    assert!(msg.contains("divergence_bound"), "{msg}");
    // What it did up to the divergence, marked as failed; no results to mistake for a
    // run's (no metrics, no figures).
    assert_eq!(
        listing(&out),
        [".flexlink-manifest", "failure.json", "trajectory.csv"],
        "{:?}",
        listing(&out)
    );

    // A genuinely unstable loop: the controller's model has the coupling's sign wrong.
    let (_tmp, out, o) = run_text("[model]\ncoupling = -0.1162\n", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("diverged at t = 0.0"), "{}", stderr(&o));
    assert!(!listing(&out).contains(&"metrics.json".to_string()));
    assert!(listing(&out).contains(&"failure.json".to_string()));
}

#[test]
fn simulate_writes_the_open_loop_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sim");
    let o = flexlink(&[
        "simulate",
        "--torque-step",
        "0.1",
        "--duration",
        "0.5",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.starts_with("t,theta,q,theta_dot,q_dot,tau,tip_deflection,energy\n"));
    assert_eq!(csv.lines().count(), 502);
    let o = flexlink(&[
        "simulate",
        "--preset",
        "beam",
        "--modes",
        "3",
        "--duration",
        "0.2",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    // One state-column order everywhere: that of `run`'s trajectory.csv.
    assert!(csv.starts_with("t,theta,q,theta_dot,q_dot,q2,q3,q2_dot,q3_dot,tau"));
    let o = flexlink(&[
        "simulate",
        "--damping-ratio",
        "-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("damping_ratio"), "{}", stderr(&o));
    let o = flexlink(&["simulate", "--step", "0", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn paper_command_needs_no_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let o = flexlink(&["paper", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(out.join("table3.md")).unwrap();
    assert!(table.contains("| 3 | 2000 |"));
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table3.json")).unwrap()).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 3);
    assert_eq!(rows[2]["np"], 2000);
    assert!(rows[0]["paper_settling_time_s"].is_null());
    for f in [
        "robustness.md",
        "robustness.json",
        "fig3_theta.png",
        "fig4_q.svg",
        "fig5_torque.png",
        "fig6_torque_disturbed.png",
        "fig7_ism_vs_disturbance.png",
        "fig8_theta_disturbed.svg",
        "fig9_q_disturbed.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
}

#[test]
fn paper_takes_another_damping_ratio() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let o = flexlink(&[
        "paper",
        "--no-plots",
        "--damping-ratio",
        "0.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(out.join("table3.md")).unwrap();
    assert!(table.contains("xi = 0 "), "{table}");
    // Case 2's overshoot at xi = 0 is 11.05 (README sweep), not 9.53.
    assert!(table.contains("| 2 | 500 | 9.54 | 11.05 |"), "{table}");
    let o = flexlink(&[
        "paper",
        "--damping-ratio",
        "-0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bench_runs_only_the_parts_named() {
    let o = flexlink(&["bench", "--quick", "--json", "ekf", "compare"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["parts"], serde_json::json!(["ekf", "compare"]));
    assert_eq!(v["quick"], true);
    assert!(v["ekf_step_modes_us"]["5"].as_f64().unwrap() > 0.0);
    assert!(v["compare_default_matrix_s"].as_f64().unwrap() > 0.0);
    for absent in ["ampc_step_us", "tune_evaluations_per_s", "rig_loopback"] {
        assert!(
            v.get(absent).is_none(),
            "{absent} measured but not asked for"
        );
    }
    let bad = flexlink(&["bench", "--quick", "amcp"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("amcp") && stderr(&bad).contains("ampc"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn bench_json_has_the_documented_shape() {
    let o = flexlink(&["bench", "--quick", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for np in ["100", "500", "2000", "20000"] {
        for kind in ["fast", "dense"] {
            assert!(
                v["ampc_step_us"][np][kind].as_f64().unwrap() > 0.0,
                "{np} {kind}"
            );
        }
    }
    assert!(v["closed_loop_10s_np2000_s"].as_f64().unwrap() > 0.0);
    assert!(v["compare_default_matrix_s"].as_f64().unwrap() > 0.0);
    assert!(v["tune_evaluations_per_s"].as_f64().unwrap() > 0.0);
    // The real-data fits: numbers beside ../shared, null without it.
    for key in [
        "identify_quanser_record_a_s",
        "identify_quanser_prediction_error_s",
    ] {
        assert!(v[key].is_null() || v[key].as_f64().unwrap() > 0.0, "{key}");
    }
    // --quick: one generation (9 candidates for 6 parameters), the start and the 4
    // points beside the best, under the 6 conditions.
    let search = &v["tune_ampc_vs_baselines"];
    assert_eq!(search["evaluations"], 9);
    assert_eq!(search["closed_loops"], (9 + 1 + 4) * 6);
    assert!(search["seconds"].as_f64().unwrap() > 0.0);
    for modes in ["1", "5"] {
        let p = &v["ampc_step_phases"][modes];
        for phase in ["jacobian", "zoh", "horizon", "solve"] {
            assert!(p[phase]["ns"].as_f64().unwrap() > 0.0, "{modes} {phase}");
        }
        for phase in ["zoh", "horizon", "solve"] {
            assert!(p[phase]["flops"].as_u64().unwrap() > 0, "{modes} {phase}");
        }
        assert!(p["gflops"].as_f64().unwrap() > 0.0);
    }
    // The horizon does more work at 5 modes than at 1.
    assert!(
        v["ampc_step_phases"]["5"]["horizon"]["flops"].as_u64()
            > v["ampc_step_phases"]["1"]["horizon"]["flops"].as_u64()
    );
    assert!(
        v["ampc_step_output_constrained_np2000_us"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // The kernel measured, and the per-mode steps with both kernels.
    let kernel = v["kernel"].as_str().unwrap();
    assert!(kernel == "portable" || kernel == "avx2+fma", "{kernel}");
    assert!(v["kernel_product_12x12_ns"][kernel].as_f64().unwrap() > 0.0);
    assert!(v["kernel_product_12x12_ns"]["portable"].as_f64().unwrap() > 0.0);
    assert!(v["peak_gflops"][kernel].as_f64().unwrap() > 0.0);
    assert!(v["peak_gflops"]["portable"].as_f64().unwrap() > 0.0);
    for key in [
        "ampc_step_modes_us",
        "ekf_step_modes_us",
        "ampc_step_modes_portable_us",
        "ekf_step_modes_portable_us",
    ] {
        for modes in ["1", "2", "3", "4", "5"] {
            assert!(v[key][modes].as_f64().unwrap() > 0.0, "{key} {modes}");
        }
    }
}

#[test]
fn a_malformed_kernel_variable_is_refused_and_portable_gives_the_same_run() {
    let o = common::bin()
        .env("FLEXLINK_KERNEL", "fastest")
        .args([
            "check",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/paper_case3.toml"
            ),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("FLEXLINK_KERNEL") && stderr(&o).contains("portable"));
    // Pinned to the portable kernel, a run equals the default one to rounding: the two
    // copies of the products differ by one rounding per multiply-add, which the stable
    // closed loop does not amplify beyond 1e-9 over 1 s.
    let tmp = tempfile::tempdir().unwrap();
    let scenario = write_scenario(tmp.path(), SHORT);
    let theta = |kernel: &str, dir: &str| {
        let out = tmp.path().join(dir);
        let o = common::bin()
            .env("FLEXLINK_KERNEL", kernel)
            .args([
                "run",
                &scenario,
                "--no-plots",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .collect::<Vec<_>>()
    };
    let (auto, portable) = (theta("auto", "auto"), theta("portable", "portable"));
    assert_eq!(auto.len(), portable.len());
    let worst = auto
        .iter()
        .zip(&portable)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn help_is_available_for_every_subcommand() {
    for sub in ["paper", "run", "check", "simulate", "bench"] {
        let o = flexlink(&[sub, "--help"]);
        assert!(o.status.success(), "{sub}");
    }
    assert_eq!(flexlink(&["frobnicate"]).status.code(), Some(2));
}

#[test]
fn sweep_and_montecarlo_write_their_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = write_scenario(tmp.path(), "duration_s = 0.5\n[ampc]\nnp = 200\n");
    let out = tmp.path().join("sweep");
    let o = flexlink(&[
        "sweep",
        &scenario,
        "--set",
        "plant.damping_ratio=0,0.05",
        "--set",
        "ampc.np=100,200",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    assert!(out.join("sweep.md").exists());

    let out = tmp.path().join("mc");
    let o = flexlink(&[
        "montecarlo",
        &scenario,
        "--vary",
        "plant.rigid_inertia=0.13+-20%",
        "--samples",
        "5",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("montecarlo.md")).unwrap();
    assert!(
        md.contains("| settling time (s) |") || md.contains("settling"),
        "{md}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("montecarlo.csv"))
            .unwrap()
            .lines()
            .count(),
        6
    );
    // Bad ranges are invalid input.
    let o = flexlink(&[
        "montecarlo",
        "--vary",
        "plant.rigid_inertia=1..0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("plant.rigid_inertia"), "{}", stderr(&o));
    let o = flexlink(&[
        "sweep",
        "--set",
        "ampc.np=abc",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn animate_writes_a_looping_gif_and_refuses_bad_flags() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper_case3.toml"
    );
    let gif = tmp.path().join("link.gif");
    let o = flexlink(&[
        "animate",
        scenario,
        "--out",
        gif.to_str().unwrap(),
        "--seconds",
        "1",
        "--fps",
        "10",
        "--size",
        "120",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"));
    // 1 s at 10 fps, both ends: 11 frames, each a graphic-control block (0x21 0xF9).
    let frames = bytes.windows(2).filter(|w| w == &[0x21, 0xF9]).count();
    assert!(frames >= 11, "{frames} frames");
    for (flag, value) in [("--fps", "0"), ("--size", "100000"), ("--seconds", "-1")] {
        let o = flexlink(&[
            "animate",
            scenario,
            "--out",
            gif.to_str().unwrap(),
            flag,
            value,
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(&gif).unwrap(),
        bytes,
        "a refused run left the GIF alone"
    );
}

#[test]
fn fmu_delegates_to_the_packager() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fmus");
    let packager =
        std::path::Path::new(env!("CARGO_BIN_EXE_flexlink")).with_file_name("flexlink-fmu");
    if !packager.exists() {
        // Building it from here would nest cargo in the test run; .ci/run builds it first.
        return;
    }
    // The packager refuses a missing scenario by name, and its exit code comes through.
    let o = flexlink(&[
        "fmu",
        "--out",
        out.to_str().unwrap(),
        "/no/such/scenario.toml",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("scenario.toml"), "{}", stderr(&o));
    let o = flexlink(&["fmu", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        listing(&out),
        [
            ".flexlink-manifest",
            "flexlink_controller.fmu",
            "flexlink_plant.fmu"
        ]
    );
}

/// A typo in `--set` is reported as the setting it is, not at a line of the scenario
/// file (the parser saw an edited copy, whose lines the user never wrote).
#[test]
fn a_malformed_set_is_named_as_the_setting_not_a_file_line() {
    let s = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    );
    for (set, says) in [
        ("ampc.nq=5", "`ampc.nq=5`"),
        ("plant.rigid_inertia=abc", "`plant.rigid_inertia=\"abc\"`"),
    ] {
        for cmd in [&["check"][..], &["run", "--no-plots"]] {
            let mut args = cmd.to_vec();
            args.extend([s, "--set", set]);
            let o = flexlink(&args);
            assert_eq!(o.status.code(), Some(2), "{cmd:?} --set {set}");
            let e = stderr(&o);
            assert!(
                e.contains(says) && !e.contains("line "),
                "{cmd:?} --set {set}: {e}"
            );
        }
    }
}

#[test]
fn firmware_writes_a_whole_project_or_refuses_by_key() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fw");
    let scenarios = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let o = flexlink(&[
        "firmware",
        &format!("{scenarios}/paper_case3.toml"),
        "--target",
        "cortex-m4f",
        "--precision",
        "f32",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [
        "Cargo.toml",
        "Cargo.lock",
        ".cargo/config.toml",
        "src/main.rs",
        "src/controller.rs",
        "src/replay.rs",
        "flexlink-core/lib.rs",
        "flexlink-core/Cargo.toml",
        "README.md",
    ] {
        assert!(out.join(file).is_file(), "{file}: {:?}", listing(&out));
    }
    // Without a replay: one step at the initial state, and the host core's line of it.
    let expected = std::fs::read_to_string(out.join("expected_output.txt")).unwrap();
    assert_eq!(expected.lines().count(), 1, "{expected}");
    assert!(
        std::fs::read_to_string(out.join(".cargo/config.toml"))
            .unwrap()
            .contains("cortex-m4")
    );
    let refused = tmp.path().join("refused");
    let o = flexlink(&[
        "firmware",
        &format!("{scenarios}/quanser_rfl.toml"),
        "--target",
        "cortex-m7",
        "--precision",
        "f64",
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`ism`"), "{}", stderr(&o));
    assert!(!refused.exists(), "a refused project leaves nothing");
}
