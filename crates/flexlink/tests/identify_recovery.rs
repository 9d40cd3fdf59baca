//! Identification recovers parameters from logs simulated with known truth.

use flexlink::identify::{self, Arm, ExperimentLog, IdentifySpec, Window};
use flexlink::scenario::Scenario;
use flexlink::sensors::MeasurementModel;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

const PAPER_WITH_SENSORS: &str = r#"
name = "paper plant, encoder + strain"
[plant]
preset = "paper"
[sensors]
channels = ["encoder", "strain"]
[sensors.encoder]
noise_rad = 1e-4
[sensors.strain]
noise = 1e-5
[estimator]
kind = "ekf"
"#;

fn arm(text: &str) -> (Scenario, Arm) {
    let s = Scenario::from_toml_str(text).unwrap();
    let channels = MeasurementModel::new(s.sensors().unwrap(), &s.plant);
    let arm = Arm {
        plant: s.plant.clone(),
        channels,
    };
    (s, arm)
}

/// A log of `truth` under a sum of sines, with white noise of the declared sizes.
fn log_of(truth: &str, seconds: f64, dt: f64, seed: u64) -> ExperimentLog {
    let (s, arm) = arm(truth);
    let n = (seconds / dt).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let u: Vec<f64> = t
        .iter()
        .map(|t| 0.3 * (2.0 * t).sin() + 0.2 * (9.0 * t).sin() + 0.15 * (23.0 * t).sin())
        .collect();
    let x0 = s.initial_state.clone();
    let m = arm.channels.len();
    let mut y = vec![0.0; n * m];
    identify::simulate(
        &arm,
        &Window {
            t: &t,
            u: &u,
            x0: &x0,
        },
        &mut y,
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = [1e-4, 1e-5];
    let channels = (0..m)
        .map(|c| {
            (0..n)
                .map(|k| {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    y[k * m + c] + noise[c] * e
                })
                .collect()
        })
        .collect();
    ExperimentLog {
        t,
        u,
        names: vec!["encoder".into(), "strain".into()],
        channels,
    }
}

#[test]
fn paper_parameters_are_recovered_from_a_30_percent_start() {
    let truth = PAPER_WITH_SENSORS.to_string();
    let log = log_of(&truth, 5.0, 1e-3, 1);
    let start = PAPER_WITH_SENSORS.replace(
        "preset = \"paper\"",
        "preset = \"paper\"\nrigid_inertia = 0.169\nviscous_friction = 0.7\nstiffness = 29.8\ndamping_ratio = 0.03",
    );
    let table: toml::Table = toml::from_str(&start).unwrap();
    let spec = IdentifySpec {
        fit: [
            "plant.rigid_inertia",
            "plant.viscous_friction",
            "plant.stiffness",
            "plant.damping_ratio",
        ]
        .map(String::from)
        .to_vec(),
        ..IdentifySpec::default()
    };
    let t0 = std::time::Instant::now();
    let id = identify::identify(&table, &log, &spec).unwrap();
    eprintln!(
        "{:?} {:?} {:?} it={} sims={} {:?} {:?}",
        id.estimates,
        id.std_errors,
        id.termination,
        id.iterations,
        id.simulations,
        id.prediction.fit_percent,
        t0.elapsed()
    );
    let truth = [0.13, 0.95, 22.94, 0.045];
    let se = id.std_errors.clone().unwrap();
    for i in 0..4 {
        assert!((id.estimates[i] - truth[i]).abs() < 3.0 * se[i], "{i}");
    }
}
