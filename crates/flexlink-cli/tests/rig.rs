//! `flexlink rig` and `flexlink emulate --lockstep` as a user runs them, on loopback:
//! the emulated rig's trajectory equals `flexlink run`'s; the watchdog, SIGINT and a
//! refused mode end with their documented exit codes and a whole output directory.

use std::net::UdpSocket;

mod common;
use common::rig::{PATIENT, start_rig, wait};
use common::{flexlink, stderr};

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// `flexlink emulate SCENARIO --controller ADDR --out OUT EXTRA..`.
fn emulate(
    scenario: &str,
    addr: &str,
    out: &std::path::Path,
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "emulate",
        scenario,
        "--controller",
        addr,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    flexlink(&args)
}

fn csv_columns(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn lockstep_emulation_against_the_rig_equals_run() {
    lockstep_equals_run("quanser_rfl.toml");
}

/// The rehearsal of a session on the real arm: the model identified from its logs
/// plays the rig, the controller serves it.
#[test]
fn lockstep_emulation_of_the_identified_quanser_link_equals_run() {
    lockstep_equals_run("quanser_rfl_identified.toml");
}

/// A changing arm (issue 37): the rig's plant picks up 50 g at 2 s, in the emulator
/// exactly as in `flexlink run`.
#[test]
fn lockstep_emulation_with_a_payload_step_equals_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("quanser_rfl.toml")).unwrap()
        + "\n[[disturbance]]\nkind = \"payload-step\"\nt_s = 2.0\ntip_mass_kg = 0.05\n";
    let path = scenario_file(dir.path(), "payload.toml", &text);
    lockstep_equals_run_at(&path);
}

fn lockstep_equals_run(name: &str) {
    lockstep_equals_run_at(&scenario(name));
}

fn lockstep_equals_run_at(s: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let s = s.to_string();
    let (mut rig, addr) = start_rig(&s, &tmp.path().join("rig"), PATIENT);
    let emu = tmp.path().join("emu");
    let o = emulate(&s, &addr, &emu, &["--lockstep"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(wait(&mut rig), 0);
    let run = tmp.path().join("run");
    let o = flexlink(&["run", &s, "--out", run.to_str().unwrap(), "--no-plots"]);
    assert!(o.status.success());
    let (h_emu, r_emu) = csv_columns(&emu.join("trajectory.csv"));
    let (h_run, r_run) = csv_columns(&run.join("trajectory.csv"));
    assert_eq!(r_emu.len(), r_run.len());
    // Every plant column of the run (the estimate lives in the rig's log) to the digit.
    let mut compared = 0;
    for (j, name) in h_run.iter().enumerate() {
        if let Some(i) = h_emu.iter().position(|h| h == name) {
            compared += 1;
            for (a, b) in r_emu.iter().zip(&r_run) {
                assert_eq!(a[i], b[j], "{name}");
            }
        }
    }
    assert!(compared >= 15, "{h_emu:?}");
    // The rig's own log: every sample, its timing, and why it stopped.
    let rig_dir = tmp.path().join("rig");
    let (h_rig, r_rig) = csv_columns(&rig_dir.join("trajectory.csv"));
    assert_eq!(r_rig.len(), r_run.len());
    for c in [
        "y_encoder",
        "y_strain",
        "theta_hat",
        "u",
        "rx_ns",
        "tx_ns",
        "compute_us",
    ] {
        assert!(h_rig.iter().any(|h| h == c), "{c} in {h_rig:?}");
    }
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rig_dir.join("timing.json")).unwrap())
            .unwrap();
    for key in [
        "samples",
        "rejected",
        "lost",
        "late",
        "compute_us",
        "period_us",
        "realtime",
    ] {
        assert!(timing.get(key).is_some(), "{key}: {timing}");
    }
    assert_eq!(timing["samples"], r_run.len());
    let safety = std::fs::read_to_string(rig_dir.join("safety.json")).unwrap();
    assert!(safety.contains("the rig ended the experiment"), "{safety}");
    // The session's metrics are the estimate's; its report and log for identify.
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rig_dir.join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(metrics["computed_on"], "the controller's state estimate");
    assert!(metrics["settling_time_s"].as_f64().is_some(), "{metrics}");
    for f in ["report.html", "log.csv", "rig_u.svg"] {
        assert!(rig_dir.join(f).is_file(), "{f}");
    }
}

#[test]
fn the_watchdog_stops_a_rig_whose_measurements_stop() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rig");
    let (mut rig, addr) = start_rig(
        &scenario("paper_case3.toml"),
        &out,
        &["--watchdog-ms", "100"],
    );
    // Two samples of the full state, then silence: a pulled cable.
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    for k in 0..2 {
        let mut packet = Vec::new();
        for v in [k as f64, k as f64 * 1e-3, 0.0, 0.0, 0.0, 0.0] {
            packet.extend_from_slice(&v.to_le_bytes());
        }
        socket.send_to(&packet, &addr).unwrap();
    }
    assert_eq!(wait(&mut rig), 3, "a safety stop exits 3");
    let (_, rows) = csv_columns(&out.join("trajectory.csv"));
    assert_eq!(rows.len(), 2, "every sample before the stop is logged");
    let safety = std::fs::read_to_string(out.join("safety.json")).unwrap();
    assert!(safety.contains("watchdog"), "{safety}");
}

#[test]
fn sigint_stops_the_rig_with_its_log_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rig");
    let (mut rig, _) = start_rig(&scenario("paper_case3.toml"), &out, &[]);
    // SAFETY: a plain kill(2) of our own child.
    unsafe { libc::kill(rig.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(wait(&mut rig), 130);
    assert!(out.join("trajectory.csv").is_file() && out.join("safety.json").is_file());
}

#[test]
fn bad_emulate_flags_are_refused_naming_the_flag() {
    let s = scenario("paper_case3.toml");
    for (flags, says) in [
        (vec!["--loss", "2"], "--loss"),
        (vec!["--fault", "gremlin@1"], "sensor-nan"),
        (vec!["--fault", "silence@-1"], "seconds"),
        (vec!["--lockstep", "--loss", "0.1"], "--loss"),
    ] {
        let mut args = vec!["emulate", s.as_str(), "--controller", "127.0.0.1:9"];
        args.extend(flags);
        let o = flexlink(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_safety_limit_stops_the_arm_with_a_ramp_and_names_the_limit() {
    let tmp = tempfile::tempdir().unwrap();
    // A 1 rad move with a 0.5 rad fence and a 0.4 N m clip, ramped down over 50 ms.
    let text = "duration_s = 4.0\n[reference]\ntheta_rad = 1.0\n[safety]\ntheta_max_rad = 0.5\n\
                torque_limit_nm = 0.4\nstop = \"ramp\"\nramp_s = 0.05\n";
    let s = &scenario_file(tmp.path(), "fenced.toml", text);
    let out = tmp.path().join("rig");
    let (mut rig, addr) = start_rig(s, &out, PATIENT);
    let emu = tmp.path().join("emu");
    let o = emulate(s, &addr, &emu, &["--lockstep"]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "the controller stopped the emulation: {}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("stopped"), "{}", stderr(&o));
    assert_eq!(wait(&mut rig), 3);
    let safety: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("safety.json")).unwrap()).unwrap();
    assert_eq!(safety["limit_key"], "theta_max_rad", "{safety}");
    assert_eq!(safety["limit"], 0.5);
    assert!(safety["value"].as_f64().unwrap() > 0.5, "{safety}");
    let (h, rows) = csv_columns(&out.join("trajectory.csv"));
    let (iu, it) = (
        h.iter().position(|c| c == "u").unwrap(),
        h.iter().position(|c| c == "t").unwrap(),
    );
    let u: Vec<f64> = rows.iter().map(|r| r[iu].parse().unwrap()).collect();
    let t: Vec<f64> = rows.iter().map(|r| r[it].parse().unwrap()).collect();
    assert!(u.iter().all(|v| v.abs() <= 0.4), "clipped to the limit");
    // The ramp: after the trip every answer shrinks towards zero, within ramp_s.
    let trip = safety["sample"].as_u64().unwrap() as usize;
    assert!(rows.len() > trip + 10, "the ramp's samples are logged");
    for k in trip + 1..rows.len() {
        assert!(u[k].abs() <= u[k - 1].abs() + 1e-15, "ramp rises at {k}");
    }
    assert!(t[rows.len() - 1] - t[trip] <= 0.05 + 1e-9);
    // The emulator wrote every sample it ran, up to the stop.
    let (_, emu_rows) = csv_columns(&emu.join("trajectory.csv"));
    assert!(emu_rows.len() >= rows.len() - 1);
}

#[test]
fn safety_keys_are_checked_like_any_scenario_key() {
    use flexlink::scenario::Scenario;
    for (text, key) in [
        (
            "[safety]\ntheta_min_rad = 1.0\ntheta_max_rad = 0.5\n",
            "safety.theta_max_rad",
        ),
        (
            "[safety]\nwatchdog_samples = 0\n",
            "safety.watchdog_samples",
        ),
        ("[safety]\nstop = \"zero\"\nramp_s = 0.1\n", "safety.ramp_s"),
        (
            "[safety]\nvoltage_limit_v = 5.0\n",
            "safety.voltage_limit_v",
        ),
        (
            "[actuator]\nkind = \"dc-motor\"\n[safety]\ntorque_limit_nm = 1.0\n",
            "safety.torque_limit_nm",
        ),
        ("[safety]\ntip_limit_m = -1.0\n", "safety.tip_limit_m"),
        ("[safety]\nspeed = 1.0\n", "speed"),
    ] {
        let e = Scenario::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains(key), "expected {key} in: {e}");
    }
}

/// Write `text` as a scenario file in `dir`.
fn scenario_file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn real_time_emulation_on_loopback_tracks_run() {
    // 10 s of paper case 3 on the wall clock: commands arrive some µs into their sample
    // and a loaded machine makes some late (the previous command is then held), so the
    // loop is not run's bit for bit — but it must be the same manoeuvre: settling within
    // 2 ms (two samples) and max |q| within 1 %.
    let tmp = tempfile::tempdir().unwrap();
    // The rig rides through a stall of the loaded machine instead of stopping itself
    // after hold_samples late answers (that rule has its own test below).
    let text = std::fs::read_to_string(scenario("paper_case3.toml")).unwrap();
    assert!(!text.contains("[safety]"));
    let s = scenario_file(
        tmp.path(),
        "case3.toml",
        &format!("{text}\n[safety]\nhold_samples = 100000\n"),
    );
    let (mut rig, addr) = start_rig(&s, &tmp.path().join("rig"), PATIENT);
    let emu = tmp.path().join("emu");
    let o = emulate(&s, &addr, &emu, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(wait(&mut rig), 0);
    let run = tmp.path().join("run");
    assert!(
        flexlink(&["run", &s, "--out", run.to_str().unwrap(), "--no-plots"])
            .status
            .success()
    );
    let read = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (m_emu, m_run) = (
        read(emu.join("metrics.json")),
        read(run.join("metrics.json")),
    );
    let ts = |m: &serde_json::Value| m["settling_time_s"].as_f64().unwrap();
    let q = |m: &serde_json::Value| m["max_abs_q"].as_f64().unwrap();
    assert!(
        (ts(&m_emu) - ts(&m_run)).abs() <= 2e-3,
        "{m_emu} vs {m_run}"
    );
    assert!(
        (q(&m_emu) - q(&m_run)).abs() <= 0.01 * q(&m_run),
        "{m_emu} vs {m_run}"
    );
    let timing = read(emu.join("timing.json"));
    for key in [
        "samples",
        "late",
        "lost",
        "round_trip_us",
        "period_us",
        "realtime",
    ] {
        assert!(timing.get(key).is_some(), "{key}: {timing}");
    }
    for key in ["p50", "p99", "p999", "max"] {
        assert!(
            timing["round_trip_us"][key].as_f64().unwrap() > 0.0,
            "{timing}"
        );
    }
}

#[test]
fn a_silent_or_nan_sensor_trips_the_watchdog_and_a_stuck_encoder_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let guarded = scenario_file(
        tmp.path(),
        "guarded.toml",
        "duration_s = 1.0\n[reference]\ntheta_rad = 1.0\n[safety]\nwatchdog_samples = 50\n",
    );
    for (fault, rejected) in [("silence@0.3", false), ("sensor-nan@0.3", true)] {
        let out = tmp.path().join(fault.replace('@', "_"));
        let (mut rig, addr) = start_rig(&guarded, &out, &[]);
        let emu = tmp.path().join(format!("emu-{fault}"));
        let o = emulate(&guarded, &addr, &emu, &["--fault", fault]);
        assert_eq!(wait(&mut rig), 3, "{fault}: a watchdog stop");
        assert!(!o.status.success(), "{fault}: the rig said it stopped");
        let safety = std::fs::read_to_string(out.join("safety.json")).unwrap();
        assert!(safety.contains("watchdog"), "{fault}: {safety}");
        // Every valid sample is logged, none after the fault.
        let (h, rows) = csv_columns(&out.join("trajectory.csv"));
        let it = h.iter().position(|c| c == "t").unwrap();
        let last: f64 = rows.last().unwrap()[it].parse().unwrap();
        assert!(
            last < 0.3 && rows.len() >= 250,
            "{fault}: last {last}, {} rows",
            rows.len()
        );
        let timing: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).unwrap())
                .unwrap();
        assert_eq!(
            timing["rejected_by_reason"]["non_finite"].as_u64().unwrap() > 0,
            rejected,
            "{timing}"
        );
    }
    // A stuck encoder reads the same count from the fault on: measurements keep coming,
    // so no watchdog; the EKF, fighting the gauge, soon estimates a hub rate beyond the
    // shipped [safety] table's 4 rad/s, and that limit stops the arm (the emulator sees
    // the controller's "stopped": exit 4).
    let q = scenario("quanser_rfl.toml");
    let out = tmp.path().join("stuck");
    let (mut rig, addr) = start_rig(&q, &out, PATIENT);
    let emu = tmp.path().join("emu-stuck");
    let o = emulate(
        &q,
        &addr,
        &emu,
        &["--duration", "0.6", "--fault", "stuck-encoder@0.2"],
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert_eq!(wait(&mut rig), 3);
    let safety = std::fs::read_to_string(out.join("safety.json")).unwrap();
    assert!(safety.contains("rate_limit_rad_s"), "{safety}");
    let (h, rows) = csv_columns(&emu.join("trajectory.csv"));
    let (it, ie) = (
        h.iter().position(|c| c == "t").unwrap(),
        h.iter().position(|c| c == "y_encoder").unwrap(),
    );
    let after: Vec<&String> = rows
        .iter()
        .filter(|r| r[it].parse::<f64>().unwrap() >= 0.2)
        .map(|r| &r[ie])
        .collect();
    assert!(
        after.len() > 100 && after.iter().all(|v| *v == after[0]),
        "stuck"
    );
}

/// A rig that never comes: the server gives up after `--wait-s`, exit 1, with its
/// (empty) output directory written whole rather than waiting for ever.
#[test]
fn a_rig_that_never_sends_ends_after_the_wait() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rig");
    let (mut rig, _addr) = start_rig(&scenario("paper_case3.toml"), &out, &["--wait-s", "1"]);
    assert_eq!(wait(&mut rig), 1);
    let safety = std::fs::read_to_string(out.join("safety.json")).unwrap();
    assert!(safety.contains("no rig"), "{safety}");
    assert!(out.join("timing.json").is_file() && out.join("trajectory.csv").is_file());
}

#[test]
fn every_shipped_rig_scenario_shows_its_safety_table() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut shown = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.starts_with("quanser_rfl") && name.ends_with(".toml")) {
            continue;
        }
        let o = flexlink(&["check", path.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        for line in [
            "safety ([safety], enforced by `flexlink rig`):",
            "command clipped to ±10 V",
            "watchdog: 10 samples (20 ms)",
            "at most 2 samples without an answer",
            "within 10 % of 2 ms",
        ] {
            assert!(out.contains(line), "{name}: no {line:?} in\n{out}");
        }
        shown += 1;
    }
    assert!(shown >= 4, "{shown} rig scenarios");
    // Without a table, check says what that leaves.
    let o = flexlink(&["check", &scenario("paper_case3.toml")]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("safety: none; on a rig only"));
}

/// A silent link (nothing reaches the controller from t = 1 s): the rig holds its last
/// command `hold_samples` = 2 samples, then ramps it to zero over `ramp_s` = 0.1 s
/// itself and ends the experiment (exit 3, a safety stop) — the emulator's log shows
/// it. The server's watchdog is made patient here, so that only the rig's own rule acts.
#[test]
fn silence_stops_the_command_within_hold_samples_and_the_ramp() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("quanser_rfl.toml");
    let (mut rig, addr) = start_rig(&s, &tmp.path().join("rig"), PATIENT);
    let emu = tmp.path().join("emu");
    let o = emulate(
        &s,
        &addr,
        &emu,
        &["--duration", "1.5", "--fault", "silence@1.0"],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("stopped itself"), "{}", stderr(&o));
    assert_eq!(wait(&mut rig), 0, "the rig's end packet still arrives");
    let (h, rows) = csv_columns(&emu.join("trajectory.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (it, iu) = (col("t"), col("u_v"));
    let at = |r: &Vec<String>, i: usize| r[i].parse::<f64>().unwrap();
    // step_s = 2 ms: samples at 1.000, 1.002 and 1.004 s go unanswered; the third is
    // one more than hold_samples, and the ramp starts there.
    let (hold_end, ramp_s) = (1.004, 0.1);
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(emu.join("timing.json")).unwrap()).unwrap();
    let began = timing["rig_stop_s"]
        .as_f64()
        .expect("the rig stopped itself");
    assert!(began <= hold_end + 1e-9, "{timing}");
    let after: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (at(r, it), at(r, iu)))
        .filter(|(t, _)| *t >= began)
        .collect();
    assert!(
        after[0].1.abs() > 0.0,
        "a command was on when the link fell silent"
    );
    for w in after.windows(2) {
        assert!(
            w[1].1.abs() <= w[0].1.abs() + 1e-12,
            "the ramp rises at {}",
            w[1].0
        );
    }
    let (t_last, u_last) = *after.last().unwrap();
    assert_eq!(u_last, 0.0, "the command is off at the end");
    // The experiment ends with the ramp, not at --duration.
    assert!(
        (t_last - (began + ramp_s)).abs() < 2.5e-3,
        "ended at {t_last}, the ramp from {began}"
    );
}
