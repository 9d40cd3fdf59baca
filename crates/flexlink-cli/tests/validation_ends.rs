//! Validation always ends at the command line (issue 38): `flexlink check SCENARIO --set
//! KEY=VALUE` for every numeric key of every shipped scenario at ±1e-300, ±1e300,
//! ±f64::MAX and 5e-324 exits within the time limit with 0 (valid) or 2 and a message
//! that names the key; never a panic (101), a signal or a hang. An entry of an array of
//! tables (`disturbance[0].size_nm`), which `--set` cannot reach, goes in as a file.

#[path = "../../flexlink/tests/support/hostile.rs"]
mod hostile;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `flexlink check` of one case: its exit code and standard error, or `None` on a hang.
fn check(case: &hostile::Case, scratch: &std::path::Path) -> Option<(Option<i32>, String)> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_flexlink"));
    cmd.arg("check");
    let file;
    match case.setting() {
        Some(setting) => {
            file = scratch.join(&case.scenario);
            if !file.exists() {
                std::fs::write(&file, &case.text).unwrap();
            }
            cmd.arg(&file).args(["--set", &setting]);
        }
        None => {
            file = scratch.join(format!("{}-{:e}.toml", case.key, case.value));
            std::fs::write(&file, case.toml()).unwrap();
            cmd.arg(&file);
        }
    }
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return Some((status.code(), err));
        }
        if start.elapsed().as_secs_f64() > hostile::TIME_LIMIT_S {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn check_ends_with_a_named_refusal_or_a_valid_scenario_for_every_hostile_value() {
    let cases = hostile::cases();
    assert!(cases.len() > 1500, "only {} cases", cases.len());
    let scratch = tempfile::tempdir().unwrap();
    let failures = std::sync::Mutex::new(Vec::new());
    let counts = std::sync::Mutex::new((0usize, 0usize));
    let workers = 2;
    std::thread::scope(|s| {
        for w in 0..workers {
            let (cases, scratch, failures, counts) = (&cases, scratch.path(), &failures, &counts);
            s.spawn(move || {
                for case in cases.iter().skip(w).step_by(workers) {
                    let what = format!("{} {} = {:e}", case.scenario, case.key, case.value);
                    let outcome = check(case, scratch);
                    let mut c = counts.lock().unwrap();
                    let failure = match outcome {
                        None => Some(format!("{what}: still running after the limit")),
                        Some((Some(0), _)) => {
                            c.1 += 1;
                            None
                        }
                        Some((Some(2), err)) => {
                            c.0 += 1;
                            (!case.named_in(&err))
                                .then(|| format!("{what}: the refusal does not name it: {err}"))
                        }
                        Some((code, err)) => Some(format!("{what}: exit {code:?}: {err}")),
                    };
                    if let Some(f) = failure {
                        failures.lock().unwrap().push(f);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let (refused, valid) = counts.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(refused > 0 && valid > 0, "{refused} refused, {valid} valid");
}

#[test]
fn check_takes_set_as_run_does() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .args(["check", scenario, "--set", "ampc.np=120"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("120"),
        "the override shows in what it resolves to: {out}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .args(["check", scenario, "--set", "actuator.resistance_ohm=1e-300"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("actuator.resistance_ohm"), "{err}");
}
