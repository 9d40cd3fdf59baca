//! `[reference] steps`: a schedule of hub-angle setpoints. Until the first step a run is
//! the one-move run bit for bit; the return move of the paper's link is the first move
//! mirrored (the dynamics do not depend on the hub angle, and the arm is at rest when
//! the step comes); refusals name the entry.

use flexlink::scenario::Scenario;

const MOVE: &str =
    "name = \"move\"\nduration_s = 10.0\n[reference]\ntheta_rad = 0.7853981633974483\n";
const RETURN: &str = "steps = [{ t_s = 5.0, theta_rad = 0.0 }]\n";

fn with(controller: &str, steps: &str) -> Scenario {
    Scenario::from_toml_str(&format!("{MOVE}{steps}{controller}")).unwrap()
}

#[test]
fn a_return_move_is_the_first_move_mirrored() {
    for controller in ["", "[controller]\nkind = \"shaped-pd\"\n"] {
        let (one, two) = (with(controller, ""), with(controller, RETURN));
        let (a, b) = (one.run(&mut |_| {}).unwrap(), two.run(&mut |_| {}).unwrap());
        let k = a.t.partition_point(|t| *t < 5.0);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let n = a.n_states;
        assert_eq!(
            bits(&a.states[..k * n]),
            bits(&b.states[..k * n]),
            "{controller}"
        );
        // The run's metrics are the first move's: the same as without the schedule.
        let first = one.metrics_of(&a).settling_time_s.unwrap();
        assert_eq!(two.metrics_of(&b).settling_time_s, Some(first));
        let report = flexlink::studies::run::RunReport::new(&two, &b, None);
        let back = report.moves[0].settling_time_s.unwrap();
        // At rest to within what is left at 5 s: the mirror settles within a sample.
        assert!(
            (back - first).abs() <= 1e-3,
            "{controller}: {back} vs {first}"
        );
        let end = b.state(b.len() - 1)[0];
        assert!(end.abs() < 0.05 * 0.785, "{controller}: ends at {end}");
        // The figure's setpoint follows the schedule.
        assert_eq!(two.theta_reference_at(4.999), std::f64::consts::FRAC_PI_4);
        assert_eq!(two.theta_reference_at(5.0), 0.0);
    }
}

#[test]
fn bad_steps_are_refused_by_entry() {
    for (steps, says) in [
        (
            "steps = [{ t_s = 5.0, theta_rad = 0.0 }, { t_s = 4.0, theta_rad = 1.0 }]\n",
            "reference.steps[1].t_s",
        ),
        (
            "steps = [{ t_s = 12.0, theta_rad = 0.0 }]\n",
            "before the run's end",
        ),
        (
            "steps = [{ t_s = 0.0, theta_rad = 0.0 }]\n",
            "after the start",
        ),
        (
            "steps = [{ t_s = 1.0, theta_rad = nan }]\n",
            "reference.steps[0].theta_rad",
        ),
        ("steps = [{ t_s = 1.0 }]\n", "theta_rad"),
    ] {
        let e = Scenario::from_toml_str(&format!("{MOVE}{steps}"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{steps}: {e}");
    }
    let many: Vec<String> = (1..=65)
        .map(|i| format!("{{ t_s = {}, theta_rad = 0.0 }}", i as f64 * 0.1))
        .collect();
    let e = Scenario::from_toml_str(&format!("{MOVE}steps = [{}]\n", many.join(", ")))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("reference.steps") && e.contains("at most 64"),
        "{e}"
    );
}
