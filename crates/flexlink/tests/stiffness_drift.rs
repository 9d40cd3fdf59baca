//! `[[disturbance]] kind = "stiffness-drift"`: the true plant's stiffness ramps while the
//! controller's model keeps its own. Checked against the analytic scaling of a clamped
//! mode (`omega = sqrt(k / m)`: a stiffness times `1 + f` is a frequency times
//! `sqrt(1 + f)`), and its composition with a payload step.

use flexlink::scenario::Scenario;

const QUANSER: &str = include_str!("../../../scenarios/quanser_rfl.toml");

fn with(extra: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(&format!("{QUANSER}\n{extra}")).map_err(|e| e.to_string())
}

const DRIFT: &str =
    "[[disturbance]]\nkind = \"stiffness-drift\"\nt_s = 1.0\nduration_s = 2.0\nfraction = -0.19\n";

#[test]
fn the_stiffness_ramps_in_stairs_to_its_fraction_and_the_model_keeps_its_own() {
    let s = with(DRIFT).unwrap();
    let changes = &s.plant_changes;
    assert_eq!(changes.len(), 1000);
    assert_eq!(changes[0].t_s, 1.0 + 2.0 / 1000.0);
    assert_eq!(changes[999].t_s, 3.0);
    let w = |p: &flexlink::model::FlexibleLink| p.clamped_frequencies_rad_s()[0];
    let (start, end) = (w(&s.plant), w(&changes[999].plant));
    // sqrt(1 - 0.19) = 0.9 exactly: one clamped mode scales with sqrt(k).
    assert!((end / start - 0.9).abs() < 1e-12, "{}", end / start);
    // Monotone stairs, each its share of the ramp.
    for (j, c) in changes.iter().enumerate() {
        let share = (j + 1) as f64 / 1000.0;
        let expected = (1.0 - 0.19 * share).sqrt();
        assert!((w(&c.plant) / start - expected).abs() < 1e-12, "stair {j}");
    }
    assert_eq!(w(&s.model), start);
}

#[test]
fn a_drift_composes_with_a_payload_step() {
    let payload = "[[disturbance]]\nkind = \"payload-step\"\nt_s = 2.0\ntip_mass_kg = 0.05\n";
    let s = with(&format!("{DRIFT}{payload}")).unwrap();
    let i = s
        .plant_changes
        .iter()
        .position(|c| c.plant.coefficients().payload.mass_kg > 0.0)
        .expect("the payload step is among the changes");
    let (before, at) = (&s.plant_changes[i - 1], &s.plant_changes[i]);
    // The stair at 2.0 s is written first (disturbance[0]), the payload after it.
    assert_eq!((before.t_s, at.t_s), (2.0, 2.0));
    // The payload joins the drifted plant: its stiffness is the stair's just before it.
    assert_eq!(
        at.plant.coefficients().modes[0].stiffness,
        before.plant.coefficients().modes[0].stiffness
    );
    // And the drift's later stairs keep the payload.
    let last = s.plant_changes.last().unwrap();
    assert_eq!(last.plant.coefficients().payload.mass_kg, 0.05);
}

#[test]
fn a_bad_drift_is_refused_by_name() {
    for (body, field) in [
        (
            "t_s = -1.0\nduration_s = 1.0\nfraction = 0.1",
            "disturbance[0].t_s",
        ),
        (
            "t_s = 1.0\nduration_s = -1.0\nfraction = 0.1",
            "disturbance[0].duration_s",
        ),
        (
            "t_s = 1.0\nduration_s = 1.0\nfraction = -1.0",
            "disturbance[0].fraction",
        ),
        (
            "t_s = 1.0\nduration_s = 1.0\nfraction = nan",
            "disturbance[0].fraction",
        ),
    ] {
        let e = with(&format!(
            "[[disturbance]]\nkind = \"stiffness-drift\"\n{body}\n"
        ))
        .unwrap_err();
        assert!(e.contains(field), "{body}: {e}");
    }
}

/// The run differs from the undrifted one from the first stair's step on, not before.
#[test]
fn the_run_is_unchanged_until_the_drift_begins() {
    let (plain, drifted) = (with("").unwrap(), with(DRIFT).unwrap());
    let (a, b) = (
        plain.run(&mut |_| {}).unwrap(),
        drifted.run(&mut |_| {}).unwrap(),
    );
    let n = a.n_states;
    let first = a
        .states
        .iter()
        .zip(&b.states)
        .position(|(x, y)| x != y)
        .map(|i| i / n);
    let k_first_stair = (drifted.plant_changes[0].t_s / drifted.settings.step_s).round() as usize;
    assert_eq!(first, Some(k_first_stair + 1));
}
