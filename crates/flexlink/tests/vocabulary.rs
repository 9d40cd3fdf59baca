//! `docs/vocabulary.md` lists every name the code gives a trajectory signal or a plant
//! coefficient: adding one to the tables without documenting it fails here.

use flexlink::model::{BeamParameters, COEFFICIENTS, FlexibleLink};
use flexlink::sim::{closed_loop_columns, open_loop_columns};

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/vocabulary.md");
    std::fs::read_to_string(path).expect("docs/vocabulary.md exists")
}

/// Whether the page names `name` as code (`` `name` ``), or as a family (`` `q2` ``
/// covers `q3`, ...; `` `q2_hat` `` covers `q3_hat`).
fn documented(doc: &str, name: &str) -> bool {
    let family = name
        .chars()
        .map(|c| if c.is_ascii_digit() { '2' } else { c })
        .collect::<String>();
    doc.contains(&format!("`{name}`")) || doc.contains(&format!("`{family}`"))
}

#[test]
fn every_trajectory_column_is_documented() {
    // Three modes in the plant, two in the model, with an estimator: every kind of
    // column appears (the other modes, their rates, the estimates of the model's modes).
    let text = "name = \"v\"\nduration_s = 0.01\n[plant]\npreset = \"beam\"\n[plant.beam]\n\
                modes = 3\n[model.beam]\nmodes = 2\n[estimator]\nkind = \"ekf\"\n";
    let scenario = flexlink::scenario::Scenario::from_toml_str(text).unwrap();
    let traj = scenario.run(&mut |_| {}).unwrap();
    let doc = doc();
    let mut names: Vec<String> = closed_loop_columns(&traj, &scenario.plant)
        .into_iter()
        .map(|c| c.name)
        .collect();
    let plant = FlexibleLink::new(
        BeamParameters {
            modes: 3,
            ..BeamParameters::default()
        }
        .coefficients()
        .unwrap(),
    )
    .unwrap();
    names.extend(open_loop_columns(&traj, &plant).into_iter().map(|c| c.name));
    assert!(names.iter().any(|n| n == "q2_dot_hat"), "{names:?}");
    let missing: Vec<&String> = names.iter().filter(|n| !documented(&doc, n)).collect();
    assert!(missing.is_empty(), "not in docs/vocabulary.md: {missing:?}");
}

#[test]
fn every_plant_coefficient_is_documented() {
    let doc = doc();
    for c in COEFFICIENTS {
        assert!(
            documented(&doc, c.key),
            "{} is not in docs/vocabulary.md",
            c.key
        );
    }
    // The check can fail: a name the page does not hold is reported.
    assert!(!documented(&doc, "no_such_signal"));
}

#[test]
fn every_metric_is_documented_with_its_unit_and_meaning() {
    let doc = doc();
    for m in flexlink::metrics::METRICS {
        let row = format!("| `{}` | {} | {} |", m.key, m.unit.described(), m.meaning);
        assert!(doc.contains(&row), "docs/vocabulary.md lacks the row {row}");
    }
    // The check can fail: a row with another meaning is not found.
    assert!(!doc.contains("| `max_abs_u` | m | peak applied input |"));
}
