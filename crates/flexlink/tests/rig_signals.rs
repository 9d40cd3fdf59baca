//! The rig's channels: quantization, the estimators' accuracy against bounds derived
//! from the noise, refusals of channel sets that cannot observe the arm, and the
//! measured door equal to the simulation.

use std::f64::consts::TAU;

use flexlink::scenario::Scenario;

const ENCODER_STRAIN: &str = "[sensors]\nchannels = [\"encoder\", \"strain\"]\n\
                              [sensors.strain]\nnoise = 1e-4\n[estimator]\nkind = \"ekf\"\n";

fn load(text: &str) -> Scenario {
    Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn err(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for x in v {
        s += x * x;
        n += 1;
    }
    (s / n as f64).sqrt()
}

#[test]
fn a_4096_count_encoder_reads_exact_multiples_of_its_count() {
    let s = load(&format!(
        "duration_s = 2.0\n[reference]\ntheta_rad = 1.0\n{ENCODER_STRAIN}\n\
         [sensors.encoder]\ncounts_per_rev = 4096\nnoise_rad = 1e-3\n"
    ));
    let traj = s.run(&mut |_| {}).unwrap();
    assert_eq!(traj.measurement_names, ["encoder", "strain"]);
    let delta = TAU / 4096.0;
    let readings = traj.measurement_component(0);
    assert_eq!(readings.len(), traj.len());
    for y in &readings {
        let counts = y / delta;
        // A multiple of delta computed as delta * round(.): the quotient is an integer to
        // the rounding of one division.
        assert!(
            (counts - counts.round()).abs() < 1e-9,
            "{y} = {counts} counts"
        );
    }
    // ... and it moved: not a constant.
    assert!(readings.last().unwrap() - readings[0] > 0.9);
}

#[test]
fn the_ekf_on_encoder_and_strain_estimates_within_the_sensors_resolution() {
    // Paper case 3 read by a 4096-count encoder and a strain gauge of 1e-4 rad noise.
    // A Kalman filter's posterior variance in a measured direction is at most that
    // channel's variance (P+ = (P-^-1 + H'R^-1 H)^-1 <= R there), so, with the plant
    // equal to the model, the estimation error is bounded by the sensors themselves:
    //   theta: the encoder's error is at most Delta / 2 (Delta = 2 pi / 4096), and its
    //          variance Delta^2 / 12: RMSE(theta_hat - theta) <= Delta / 2 (its
    //          worst case; quantization is not white near rest, so not Delta / sqrt 12);
    //   q:     the gauge reads w(L)/L = phi(L) q / L, so q's measurement noise is
    //          sigma L / |phi(L)|: RMSE(q_hat - q) <= that.
    let s = load(&format!(
        "[reference]\ntheta_rad = 1.5707963267948966\n{ENCODER_STRAIN}"
    ));
    let traj = s.run(&mut |_| {}).unwrap();
    let delta = TAU / 4096.0;
    let theta_err = rms((0..traj.len()).map(|k| traj.estimates[k * 4] - traj.state(k)[0]));
    assert!(theta_err <= delta / 2.0, "{theta_err} > {}", delta / 2.0);
    let phi_l = s.plant.coefficients().modes[0].tip_shape;
    let q_bound = 1e-4 * s.plant.length_m() / phi_l.abs();
    let q_err = rms((0..traj.len()).map(|k| traj.estimates[k * 4 + 1] - traj.state(k)[1]));
    assert!(q_err <= q_bound, "{q_err} > {q_bound}");
    // And the loop still does what the paper's does: settles without overshoot.
    let m = flexlink::metrics::Metrics::of(&traj, s.reference.theta_rad);
    assert!(m.settling_time_s.unwrap() < 2.5 && m.overshoot_pct == Some(0.0));
}

#[test]
fn the_differentiator_reads_angle_and_deflection_and_settles() {
    // The Quanser lab's practice: PD on differentiated encoder and gauge. (The paper's
    // AMPC does not survive the differentiated 4096-count encoder: its high-frequency
    // gain turns the rate noise into a growing oscillation; the EKF is its estimator.)
    let s = load(
        "[reference]\ntheta_rad = 1.0\n[sensors]\nchannels = [\"encoder\", \"tip\"]\n\
         [estimator]\nkind = \"differentiator\"\n[controller]\nkind = \"pd\"\n",
    );
    let traj = s.run(&mut |_| {}).unwrap();
    // A noiseless tip sensor: the deflection estimate is the first mode's coordinate
    // exactly (one mode: w(L) = phi(L) q), up to the division's rounding.
    for k in 0..traj.len() {
        let (est, x) = (traj.estimates[k * 4 + 1], traj.state(k)[1]);
        assert!((est - x).abs() <= 1e-12 * x.abs().max(1e-9), "k = {k}");
    }
    let m = flexlink::metrics::Metrics::of(&traj, 1.0);
    assert!(m.settling_time_s.is_some(), "{m:?}");
}

#[test]
fn channel_sets_that_cannot_see_the_arm_are_refused_with_the_reason() {
    for sensors in [
        "channels = [\"tachometer\"]\n[sensors.tachometer]\nnoise_rad_s = 1e-3\n",
        "channels = [\"tip\", \"strain\"]\n[sensors.tip]\nnoise_m = 1e-3\n\
         [sensors.strain]\nnoise = 1e-4\n",
    ] {
        let e = err(&format!(
            "[sensors]\n{sensors}[estimator]\nkind = \"ekf\"\n"
        ));
        assert!(
            e.contains("`sensors.channels`") && e.contains("hub angle is unobservable"),
            "{e}"
        );
    }
    // The differentiator needs a deflection channel too.
    let e = err("[sensors]\nchannels = [\"encoder\"]\n[estimator]\nkind = \"differentiator\"\n");
    assert!(e.contains("deflection is unobservable"), "{e}");
    // An encoder alone does observe the one-mode link (its coupling moves the hub).
    load("[sensors]\nchannels = [\"encoder\"]\n[estimator]\nkind = \"ekf\"\n");
}

#[test]
fn bad_sensor_and_motor_settings_name_their_key() {
    for (text, key) in [
        (
            "[sensors]\nchannels = [\"encoder\", \"laser\"]\n[estimator]\nkind = \"ekf\"\n",
            "sensors.channels[1]",
        ),
        (
            "[sensors]\nchannels = [\"encoder\"]\n[sensors.encoder]\ncounts_per_rev = 0\n[estimator]\nkind = \"ekf\"\n",
            "sensors.encoder.counts_per_rev",
        ),
        (
            &ENCODER_STRAIN.replace("noise = 1e-4", "noise = 1e-4\ngain = 0.0"),
            "sensors.strain.gain",
        ),
        (
            "[actuator]\nkind = \"dc-motor\"\nvoltage_limit_v = 0.0\n",
            "actuator.voltage_limit_v",
        ),
        (
            "[actuator]\nkind = \"dc-motor\"\ngear_efficiency = 1.5\n",
            "actuator.gear_efficiency",
        ),
        (
            "[actuator]\nkind = \"dc-motor\"\ntorque_limit_nm = 1.0\n",
            "actuator.torque_limit_nm",
        ),
        (
            "[actuator]\nresistance_ohm = 1.0\n",
            "actuator.resistance_ohm",
        ),
        (
            "[sensors]\nchannels = [\"encoder\", \"encoder\"]\n[estimator]\nkind = \"ekf\"\n",
            "sensors.channels",
        ),
        (
            "[sensors]\nchannels = [\"encoder\"]\n[sensors.tip]\nnoise_m = 1e-3\n[estimator]\nkind = \"ekf\"\n",
            "sensors.tip",
        ),
        (
            "[sensors]\nchannels = [\"encoder\", \"strain\"]\n[estimator]\nkind = \"ekf\"\n",
            "sensors.strain.noise",
        ),
        ("[sensors]\nchannels = [\"encoder\"]\n", "sensors"),
        (
            &format!("{ENCODER_STRAIN}theta_noise_rad = 1e-3\n"),
            "estimator.theta_noise_rad",
        ),
        (
            "[sensors]\nchannels = [\"encoder\"]\n[estimator]\nkind = \"full-state\"\n",
            "estimator.kind",
        ),
        (
            "[controller]\ndelay_samples = 100000\n",
            "controller.delay_samples",
        ),
    ] {
        let e = err(text);
        assert!(
            e.contains(&format!("`{key}`")),
            "expected `{key}` in: {e}\n{text}"
        );
    }
}

#[test]
fn the_measured_door_reproduces_the_simulation_bit_for_bit() {
    // What the run's controller received (the y_* columns), fed to the measured
    // controller a rig drives, gives the run's commands exactly: the simulation and a
    // rig's loop are the same controller. With a command delay of d the run applies
    // each command d samples later; the rig's door answers at once (the delay is the
    // rig's).
    for (extra, d) in [
        ("", 0),
        ("[actuator]\nkind = \"dc-motor\"\n", 0),
        ("[controller]\ndelay_samples = 2\n", 2),
    ] {
        let s = load(&format!(
            "duration_s = 1.0\n[reference]\ntheta_rad = 1.0\n{ENCODER_STRAIN}{extra}"
        ));
        let traj = s.run(&mut |_| {}).unwrap();
        let mut c = s.measured_controller().unwrap();
        assert_eq!(c.measurement_names(), ["encoder", "strain"]);
        for k in 0..traj.len() - d {
            let y = &traj.measurements[2 * k..2 * k + 2];
            let cmd = c.step_measured(traj.t[k], y).unwrap();
            let applied = traj.u[k + d];
            assert_eq!(cmd.torque().to_bits(), applied.to_bits(), "{extra} k = {k}");
        }
        // A wrong-length y is refused, naming the lengths.
        let e = c.step_measured(1.0, &[0.0]).unwrap_err().to_string();
        assert!(e.contains("1 values, expected 2"), "{e}");
        let e = c
            .step_measured(1.0, &[0.0, f64::NAN])
            .unwrap_err()
            .to_string();
        assert!(e.contains("y[1]"), "{e}");
    }
}

#[test]
fn a_command_delay_applies_each_command_d_samples_later() {
    let base = "duration_s = 1.0\n[reference]\ntheta_rad = 1.0\n";
    let now = load(base).run(&mut |_| {}).unwrap();
    let late = load(&format!("{base}[controller]\ndelay_samples = 2\n"))
        .run(&mut |_| {})
        .unwrap();
    // Nothing is applied before the first command arrives; the first one is the
    // undelayed run's first (same state at t = 0).
    assert!(late.u[..2].iter().all(|u| *u == 0.0));
    assert_eq!(late.u[2].to_bits(), now.u[0].to_bits());
    assert!(late.u[10] != now.u[10]);
}

#[test]
fn a_delayed_channel_arrives_late_and_the_ekf_refuses_it() {
    let s = load(
        "duration_s = 0.5\n[reference]\ntheta_rad = 1.0\n[sensors]\nchannels = [\"encoder\", \"tip\"]\n\
         [sensors.encoder]\ndelay_samples = 4\n[estimator]\nkind = \"differentiator\"\n\
         [controller]\nkind = \"pd\"\n",
    );
    let traj = s.run(&mut |_| {}).unwrap();
    let delta = TAU / 4096.0;
    let y = traj.measurement_component(0);
    for (k, got) in y.iter().enumerate().skip(4) {
        let read_then = delta * (traj.state(k - 4)[0] / delta).round();
        assert_eq!(*got, read_then, "k = {k}");
    }
    let e = err(
        "[sensors]\nchannels = [\"encoder\", \"tip\"]\n[sensors.encoder]\ndelay_samples = 1\n\
                 [sensors.tip]\nnoise_m = 1e-3\n[estimator]\nkind = \"ekf\"\n",
    );
    assert!(e.contains("sensors.encoder.delay_samples"), "{e}");
}
