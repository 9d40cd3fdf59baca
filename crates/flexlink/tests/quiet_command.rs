//! The shipped Quanser scenario's command is quiet once the arm has settled (issue 34):
//! with real sensors (a 4096-count encoder, a noisy gauge) the EKF must not pass every
//! encoder count on to the motor. The targets are the issue's, against the scenario as it
//! was shipped before (EKF torque noise 0.05 N m): 88.7 V/s of command variation after
//! settling, settled at 1.43 s, no overshoot.

use flexlink::metrics::Metrics;
use flexlink::scenario::Scenario;

const BEFORE_TV_AFTER_SETTLING_V_PER_S: f64 = 88.66;
const BEFORE_SETTLING_S: f64 = 1.43;

fn metrics(edit: Option<&str>) -> Metrics {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    );
    let mut text = std::fs::read_to_string(path).unwrap();
    if let Some(e) = edit {
        text = text.replace("torque_noise_nm = 0.0028", e);
    }
    let scenario = Scenario::from_toml_str(&text).unwrap();
    let traj = scenario.run(&mut |_| {}).unwrap();
    Metrics::of(&traj, scenario.reference.theta_rad)
}

#[test]
fn the_shipped_quanser_command_is_quiet_after_settling_without_losing_the_move() {
    let m = metrics(None);
    let tv = m.u_total_variation_after_settling.expect("it settles");
    assert!(
        tv <= 0.1 * BEFORE_TV_AFTER_SETTLING_V_PER_S,
        "{tv} V/s after settling"
    );
    let ts = m.settling_time_s.expect("it settles");
    assert!(ts <= 1.2 * BEFORE_SETTLING_S, "settles at {ts} s");
    assert_eq!(m.overshoot_pct, Some(0.0), "no overshoot");
}

/// The test can fail: the scenario as it was shipped misses the target by far.
#[test]
fn the_former_process_noise_chatters() {
    let m = metrics(Some("torque_noise_nm = 0.05"));
    let tv = m.u_total_variation_after_settling.unwrap();
    assert!(
        (tv - BEFORE_TV_AFTER_SETTLING_V_PER_S).abs() < 0.01 * BEFORE_TV_AFTER_SETTLING_V_PER_S,
        "{tv}"
    );
}

/// `flexlink compare`'s default matrix: the quiet tuning's torque variation on noisy
/// sensors is within twice the best baseline's (issue 34), and it keeps the AMPC's
/// lead under the sine disturbance (late hub error below every baseline's).
#[test]
fn the_quiet_tuned_ampc_is_within_twice_the_best_baseline_on_noisy_sensors() {
    use flexlink::studies::compare::{BASE, defaults, run};
    let (controllers, conditions) = defaults();
    let matrix = run(BASE, &controllers, &conditions, &|| {}).unwrap();
    let metric = |label: &str, condition: &str, f: fn(&Metrics) -> f64| {
        let cell = matrix
            .cells
            .iter()
            .find(|c| c.label == label && c.condition == condition)
            .unwrap_or_else(|| panic!("{label} under {condition}"));
        f(cell.metrics.as_ref().unwrap())
    };
    // The best (smallest) of the rule-tuned baselines under a condition.
    let best_baseline = |condition: &str, f: fn(&Metrics) -> f64| {
        ["lqr", "pd+strain", "shaped-pd"]
            .iter()
            .map(|b| metric(b, condition, f))
            .fold(f64::INFINITY, f64::min)
    };
    let noisy = "noisy sensors + EKF";
    let tv = |m: &Metrics| m.u_total_variation;
    let best = best_baseline(noisy, tv);
    let quiet = metric("ampc-quiet", noisy, tv);
    assert!(
        quiet <= 2.0 * best,
        "{quiet} N m against the best baseline's {best}"
    );
    // The paper's tuning is far from it: the test can fail.
    assert!(metric("ampc+stismc", noisy, tv) > 2.0 * best);
    let sine = "sine disturbance";
    let late = |m: &Metrics| m.late_max_abs_theta_error_rad;
    let best_late = best_baseline(sine, late);
    let quiet_late = metric("ampc-quiet", sine, late);
    assert!(
        quiet_late < best_late,
        "{quiet_late} rad against {best_late}"
    );
}
