//! The EKF between the rig's sensors (hub encoder, tip deflection) and the controller.

use flexlink::metrics::Metrics;
use flexlink::scenario::Scenario;

fn run(text: &str) -> (Scenario, flexlink::sim::Trajectory, Metrics) {
    let s = Scenario::from_toml_str(text).unwrap();
    let t = s.run(&mut |_| {}).unwrap();
    let m = Metrics::of(&t, s.reference.theta_rad);
    (s, t, m)
}

#[test]
fn with_noiseless_sensors_the_filter_reproduces_full_state_feedback() {
    // Same model in the filter as in the plant, no disturbance: prediction is exact and
    // the estimate stays on the true state; the loop is the paper's case 3.
    let (_, _, full) = run("");
    let (_, traj, m) = run(
        "[estimator]\nkind = \"ekf\"\ntheta_noise_rad = 1e-9\ntip_noise_m = 1e-9\ntorque_noise_nm = 1e-6\n",
    );
    assert!(m.rmse_theta_estimation_error.unwrap() < 1e-8, "{m:?}");
    assert!(m.rmse_q_estimation_error.unwrap() < 1e-8, "{m:?}");
    let (a, b) = (full.settling_time_s.unwrap(), m.settling_time_s.unwrap());
    assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    assert_eq!(traj.n_estimate, 4);
}

#[test]
fn the_filter_beats_the_raw_sensors_and_the_loop_still_settles() {
    let text = "[estimator]\nkind = \"ekf\"\ntheta_noise_rad = 1e-4\ntip_noise_m = 1e-3\ntorque_noise_nm = 0.1\nseed = 7\n";
    let (s, _, m) = run(text);
    let phi = s.model.coefficients().modes[0].tip_shape.abs();
    // Raw sensors would give theta to 1e-4 rad and q = w(L)/phi_1(L) to 1e-3/phi_1.
    assert!(m.rmse_theta_estimation_error.unwrap() < 1e-4, "{m:?}");
    assert!(m.rmse_q_estimation_error.unwrap() < 1e-3 / phi, "{m:?}");
    // Table 3, case 3 within 1 %: noise costs torque activity, not tracking.
    let ts = m.settling_time_s.unwrap();
    assert!((ts - 2.2044).abs() < 0.01 * 2.2044, "{ts}");
    assert!(m.max_abs_q < 1.01 * 0.0339, "{m:?}");
    // Reproducible for a seed, different for another.
    let (_, _, again) = run(text);
    assert_eq!(again.rmse_q_estimation_error, m.rmse_q_estimation_error);
    let (_, _, other) = run(&text.replace("seed = 7", "seed = 8"));
    assert_ne!(other.rmse_q_estimation_error, m.rmse_q_estimation_error);
}

#[test]
fn a_one_mode_filter_on_a_three_mode_plant() {
    // The tip sensor sees all three modes; the filter models one (spillover).
    let (s, _, m) = run(
        "duration_s = 6.0\n[plant]\npreset = \"beam\"\n[plant.beam]\nmodes = 3\n[model]\n[model.beam]\nmodes = 1\n[estimator]\nkind = \"ekf\"\n",
    );
    assert_eq!((s.plant.n_modes(), s.model.n_modes()), (3, 1));
    assert!(m.settling_time_s.unwrap() < 4.0, "{m:?}");
}

#[test]
fn estimator_input_is_validated() {
    let err = |t: &str| Scenario::from_toml_str(t).unwrap_err().to_string();
    assert!(
        err("[estimator]\nkind = \"ekf\"\ntheta_noise_rad = -1.0\n")
            .contains("estimator.theta_noise_rad")
    );
    assert!(
        err("[estimator]\nkind = \"ekf\"\ntip_noise_m = 0.0\n").contains("estimator.tip_noise_m")
    );
    assert!(
        err("[estimator]\nkind = \"ekf\"\ntorque_noise_nm = nan\n")
            .contains("estimator.torque_noise_nm")
    );
    assert!(err("[estimator]\nkind = \"luenberger\"\n").contains("kind"));
    assert!(err("[estimator]\nkind = \"ekf\"\ngain = 1.0\n").contains("gain"));
}
