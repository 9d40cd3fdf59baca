//! Validation always ends (issue 38): every numeric key of every shipped scenario set to
//! ±1e-300, ±1e300, ±f64::MAX and 5e-324 is validated within the time limit, and is either
//! refused by a message that names the key, or accepted and then runs its first samples
//! (or fails cleanly). The same cases go through the CLI, C, Python and FMI doors in
//! their own tests.

#[path = "support/hostile.rs"]
mod hostile;

use flexlink::scenario::Scenario;
use hostile::Ended;

/// Samples an accepted case runs: enough for the controller and estimator to step.
const RUN_STEPS: f64 = 20.0;

#[test]
fn every_numeric_key_of_every_shipped_scenario_validates_within_the_limit() {
    let cases = hostile::cases();
    // 15 scenarios of 20-odd numeric keys each, 7 values.
    assert!(cases.len() > 1500, "only {} cases", cases.len());
    let mut failures = Vec::new();
    let (mut refused, mut accepted) = (0, 0);
    for case in &cases {
        let table = case.table();
        let ended = hostile::within_limit(move || match Scenario::from_table(table) {
            Err(e) => Err(e.to_string()),
            Ok(mut s) => {
                s.settings.duration_s = s.settings.duration_s.min(RUN_STEPS * s.settings.step_s);
                // A run may fail (diverge); it must do so with an error, not a panic.
                Ok(s.run(&mut |_| {}).err().map(|e| e.to_string()))
            }
        });
        let what = format!("{} {} = {:e}", case.scenario, case.key, case.value);
        match ended {
            Ended::Hung => failures.push(format!("{what}: still validating after the limit")),
            Ended::Panicked => failures.push(format!("{what}: panicked")),
            Ended::Done(Err(message)) => {
                refused += 1;
                if !case.named_in(&message) {
                    failures.push(format!("{what}: the refusal does not name it: {message}"));
                }
            }
            Ended::Done(Ok(_)) => accepted += 1,
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases ({refused} refused, {accepted} accepted):\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // Both outcomes occur: the test sees refusals and runs.
    assert!(
        refused > 0 && accepted > 0,
        "{refused} refused, {accepted} accepted"
    );
}

#[test]
fn the_reproducers_of_the_issue_end_refused_by_their_key() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    ))
    .unwrap();
    for (key, value) in [
        ("actuator.resistance_ohm", 1e-300),
        ("plant.viscous_friction", 1e300),
        ("plant.coulomb_friction_nm", 1e308),
        ("sensors.strain.gain", -1e308),
        ("plant.beam.ei", 1e300),
        ("actuator.gear_ratio", 1e15),
        ("actuator.resistance_ohm", 1e-12),
        ("plant.beam.ei", 1e15),
        ("plant.beam.length_m", 1e-12),
        ("actuator.gear_ratio", 1e308),
    ] {
        let case = hostile::Case {
            scenario: "quanser_rfl.toml".into(),
            text: text.clone(),
            key: key.into(),
            value,
        };
        let table = case.table();
        match hostile::within_limit(move || Scenario::from_table(table).map(|_| ())) {
            Ended::Done(Err(e)) => {
                let message = e.to_string();
                assert!(
                    message.starts_with(&format!("invalid scenario field `{key}`")),
                    "{key} = {value:e}: {message}"
                );
                // Numerical causes say so, never "add a deflection channel".
                assert!(!message.contains("add a deflection"), "{message}");
            }
            other => panic!("{key} = {value:e}: {other:?}"),
        }
    }
}
