//! The prediction-error criterion against known truth: closed-loop data where an
//! unmeasured random torque drives the hub. The controller feeds that torque's effect
//! back into the logged input, so the input is correlated with what output error
//! calls noise, and output error is biased; the prediction-error fit, whose filter
//! assumes that very torque, is not.

use flexlink::identify::{self, Criterion, ExperimentLog, IdentifySpec};
use flexlink::numerics::Rk4;
use flexlink::scenario::Scenario;
use flexlink::sensors::SensorSet;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Standard deviation of the hub-torque noise (N m), white and held over each sample:
/// what the EKF's `torque_noise_nm` assumes.
const TORQUE_NOISE_NM: f64 = 0.05;
/// Gain of the hub loop (V/rad): the log is closed-loop, about a volt of command.
const KP: f64 = 4.0;
/// The truth, and the keys fitted.
const KEYS: [&str; 3] = [
    "plant.beam.ei",
    "plant.beam.hub_inertia",
    "plant.viscous_friction",
];
const TRUTH: [f64; 3] = [0.15, 0.0023, 0.025];

fn scenario(values: [f64; 3]) -> String {
    format!(
        "[plant]\npreset = \"quanser-rfl\"\nviscous_friction = {:?}\n\
         [plant.beam]\nei = {:?}\nhub_inertia = {:?}\n\
         [actuator]\nkind = \"dc-motor\"\n\
         [sensors]\nchannels = [\"encoder\", \"strain\"]\nseed = 5\n\
         [sensors.encoder]\ncounts_per_rev = 4096\n\
         [sensors.strain]\nnoise = 2e-4\n\
         [estimator]\nkind = \"ekf\"\ntorque_noise_nm = {TORQUE_NOISE_NM:?}\n",
        values[2], values[0], values[1]
    )
}

/// 12 s at 1 kHz: a reference of three sines under `u = KP (r - theta_encoder)`, the hub
/// pushed by the torque noise, read by the quantized encoder and the noisy gauge.
fn closed_loop_log() -> ExperimentLog {
    let s = Scenario::from_toml_str(&scenario(TRUTH)).unwrap();
    let mut sensors = SensorSet::new(s.sensors().unwrap(), &s.plant);
    let k_u = s.plant.coefficients().actuator.torque_per_input;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let dt = 1e-3;
    let n = 12_001;
    let mut x = s.initial_state.clone();
    let mut rk = Rk4::new(x.len());
    let mut log = ExperimentLog {
        t: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        names: vec!["encoder".into(), "strain".into()],
        channels: vec![Vec::new(), Vec::new()],
    };
    let mut y = [0.0; 2];
    for k in 0..n {
        let t = k as f64 * dt;
        sensors.measure(&x, &mut y);
        let r = 0.15 * (1.3 * t).sin() + 0.08 * (7.0 * t).sin() + 0.04 * (19.0 * t).sin();
        let u = KP * (r - y[0]);
        log.t.push(t);
        log.u.push(u);
        log.channels[0].push(y[0]);
        log.channels[1].push(y[1]);
        // The torque noise enters as the voltage that makes it.
        let w: f64 = StandardNormal.sample(&mut rng);
        let felt = u + TORQUE_NOISE_NM * w / k_u;
        let plant = &s.plant;
        rk.step(&mut x, dt, |x, d| plant.dynamics(x, felt, d))
            .unwrap();
    }
    log
}

fn fit(log: &ExperimentLog, criterion: Criterion, windows: usize) -> identify::Identification {
    // Started 20 % off.
    let start = [TRUTH[0] * 1.2, TRUTH[1] * 0.8, TRUTH[2] * 1.2];
    let table: toml::Table = toml::from_str(&scenario(start)).unwrap();
    let spec = IdentifySpec {
        fit: KEYS.iter().map(|k| k.to_string()).collect(),
        windows,
        criterion,
        ..IdentifySpec::default()
    };
    identify::identify(&table, log, &spec).unwrap()
}

#[test]
fn prediction_error_is_unbiased_on_closed_loop_data_where_output_error_is_not() {
    let log = closed_loop_log();
    let pe = fit(&log, Criterion::PredictionError { horizon: 1 }, 1);
    assert!(pe.converged, "{}", pe.termination);
    let se = pe.std_errors.clone().expect("identifiable");
    // Output error on the same data, with its windows' initial states estimated (the
    // way real logs are fitted), so that the drift does not simply accumulate.
    let oe = fit(&log, Criterion::OutputError, 12);
    for i in 0..3 {
        let e = (pe.estimates[i] - TRUTH[i]).abs();
        // Consistent: within three of its own standard errors; and those under a tenth
        // of the value, so that the check is not passed by a fit too vague to miss.
        assert!(
            e < 3.0 * se[i],
            "{}: {} ± {}",
            KEYS[i],
            pe.estimates[i],
            se[i]
        );
        assert!(se[i] < 0.1 * TRUTH[i], "{}: ± {}", KEYS[i], se[i]);
    }
    // And closer than output error over the three (relative errors summed).
    let miss = |id: &identify::Identification| -> f64 {
        (0..3)
            .map(|i| ((id.estimates[i] - TRUTH[i]) / TRUTH[i]).abs())
            .sum()
    };
    assert!(
        miss(&pe) < miss(&oe),
        "prediction error {:?} vs output error {:?}",
        pe.estimates,
        oe.estimates
    );
    assert_eq!(pe.criterion, Criterion::PredictionError { horizon: 1 });
    assert_eq!(pe.prediction.criterion.horizon(), Some(1));
}

#[test]
fn a_longer_horizon_predicts_worse_and_output_error_is_its_limit() {
    let log = closed_loop_log();
    let table: toml::Table = toml::from_str(&scenario(TRUTH)).unwrap();
    let at = |criterion| {
        let spec = IdentifySpec {
            criterion,
            ..IdentifySpec::default()
        };
        identify::validate(&table, &log, &spec).unwrap().fit_percent
    };
    let one = at(Criterion::PredictionError { horizon: 1 });
    let fifty = at(Criterion::PredictionError { horizon: 50 });
    let simulated = at(Criterion::OutputError);
    // The filter corrects with every measurement: one sample ahead is nearly the
    // measurement; further ahead the torque noise accumulates.
    for c in 0..2 {
        assert!(one[c] > fifty[c], "channel {c}: {one:?} vs {fifty:?}");
        assert!(
            one[c] > simulated[c],
            "channel {c}: {one:?} vs {simulated:?}"
        );
    }
}

#[test]
fn bad_criteria_are_refused_by_name() {
    use identify::Door;
    for (name, horizon, field) in [
        ("output-error", Some(3), "horizon"),
        ("prediction-error", Some(0), "horizon"),
        (
            "prediction-error",
            Some(identify::MAX_HORIZON + 1),
            "horizon",
        ),
        ("least-squares", None, "criterion"),
    ] {
        let e = Criterion::parse(name, horizon).unwrap_err();
        // Each door spells the field its own way; the core spells no flag.
        assert!(e.to_string().starts_with(&format!("{field}: ")), "{e}");
        assert!(
            e.spelled(Door::Cli).starts_with(&format!("--{field}: ")),
            "{e}"
        );
        assert!(
            e.spelled(Door::Python).starts_with(&format!("{field}=: ")),
            "{e}"
        );
    }
    assert_eq!(
        Criterion::parse("prediction-error", None).unwrap(),
        Criterion::PredictionError { horizon: 1 }
    );
    // The filter estimates the states itself.
    let log = closed_loop_log();
    let table: toml::Table = toml::from_str(&scenario(TRUTH)).unwrap();
    let spec = IdentifySpec {
        fit: vec!["plant.beam.ei".into()],
        criterion: Criterion::PredictionError { horizon: 1 },
        initial_state: identify::InitialState::Estimate,
        ..IdentifySpec::default()
    };
    let e = identify::identify(&table, &log, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("initial_state: "), "{e}");
    // A delayed channel is not what the filter reads.
    let delayed: toml::Table = toml::from_str(
        &scenario(TRUTH).replace("noise = 2e-4\n", "noise = 2e-4\ndelay_samples = 2\n"),
    )
    .unwrap();
    let spec = IdentifySpec {
        criterion: Criterion::PredictionError { horizon: 1 },
        ..IdentifySpec::default()
    };
    let e = identify::validate(&delayed, &log, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sensors.strain.delay_samples"), "{e}");
    // Unevenly sampled logs cannot be filtered at one interval.
    let mut uneven = log.clone();
    uneven.t[100] += 0.0005;
    let spec = IdentifySpec {
        criterion: Criterion::PredictionError { horizon: 1 },
        ..IdentifySpec::default()
    };
    let e = identify::validate(&table, &uneven, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("evenly spaced"), "{e}");
}
