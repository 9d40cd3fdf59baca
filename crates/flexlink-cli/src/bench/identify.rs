//! `identify_20s_6params_s`: the grey-box fit of the paper preset's six coefficients
//! from a 20 s, 1 kHz log (20 000 samples of encoder + strain), started 30 % off.

use flexlink::identify::{
    self, Criterion, ExcitationSpec, IdentifySpec, Signal, simulate_experiment,
};
use flexlink::scenario::Scenario;
use serde::Serialize;

/// The paper's plant on a rig's channels, sampled at 1 kHz; `start` adds plant keys.
fn scenario(start: &str) -> String {
    format!(
        "name = \"bench: identify\"\nstep_s = 0.001\n[plant]\npreset = \"paper\"\n{start}\n\
         [sensors]\nchannels = [\"encoder\", \"strain\"]\nseed = 3\n\
         [sensors.encoder]\ncounts_per_rev = 4096\n[sensors.strain]\nnoise = 1e-4\n\
         [estimator]\nkind = \"ekf\"\n"
    )
}

/// What the bench reports.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyBench {
    /// Median wall time of the fit (s), one thread.
    pub seconds: f64,
    /// Levenberg–Marquardt iterations (Jacobians).
    pub iterations: usize,
    /// Model simulations (residual evaluations and sensitivity runs).
    pub simulations: usize,
    /// Simulations per second (each 20 000 RK4 steps; a sensitivity run carries six
    /// more right-hand sides per parameter).
    pub simulations_per_s: f64,
    /// Largest relative error of the six estimates against the truth.
    pub worst_relative_error: f64,
}

/// Fit `repeats` times; the median.
pub fn identify_20s_6params(
    duration_s: f64,
    repeats: usize,
    median: fn(Vec<f64>) -> f64,
) -> IdentifyBench {
    let truth = Scenario::from_toml_str(&scenario("")).expect("the bench scenario is valid");
    let spec = ExcitationSpec {
        duration_s,
        amplitude: 0.5,
        band_hz: (0.1, 10.0),
        closed_loop_kp: Some(2.0),
        ..ExcitationSpec::defaults_for(&truth, Signal::Prbs)
    };
    let (t, u) = spec.profile(&truth).expect("the bench design is valid");
    let log = simulate_experiment(&truth, &t, &u, spec.closed_loop_kp).expect("it simulates");
    let start = "rigid_inertia = 0.169\nviscous_friction = 0.665\ncoupling = 0.151\n\
                 modal_mass = 0.195\nstiffness = 29.8\ndamping_ratio = 0.0585";
    let table: toml::Table = toml::from_str(&scenario(start)).expect("valid TOML");
    let fit = IdentifySpec {
        fit: [
            "plant.rigid_inertia",
            "plant.viscous_friction",
            "plant.coupling",
            "plant.modal_mass",
            "plant.stiffness",
            "plant.damping_ratio",
        ]
        .map(String::from)
        .to_vec(),
        ..IdentifySpec::default()
    };
    let truth_values = [0.13, 0.95, 0.1162, 0.2783, 22.94, 0.045];
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let started = std::time::Instant::now();
        let id = identify::identify(&table, &log, &fit).expect("the bench fit runs");
        times.push(started.elapsed().as_secs_f64());
        last = Some(id);
    }
    let id = last.expect("at least one repeat");
    let seconds = median(times);
    IdentifyBench {
        seconds,
        iterations: id.iterations,
        simulations: id.simulations,
        simulations_per_s: id.simulations as f64 / seconds,
        worst_relative_error: id
            .estimates
            .iter()
            .zip(truth_values)
            .map(|(e, t)| ((e - t) / t).abs())
            .fold(0.0, f64::max),
    }
}

/// Record A of the real Quanser logs, read from beside the checkout this binary was
/// built from (`../shared/realdata/`); absent on a machine without it.
const RECORD_A: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/realdata/quanser_flexlink_closedloop_random_1khz.csv"
);

/// `identify_quanser_record_a_s`: the documented identification of the real link (40 s
/// at 1 kHz, 40 windows with estimated initial states, 6 parameters): median wall
/// time (s), or `None` when the data are not on this machine.
pub fn identify_quanser_record_a(
    span_s: f64,
    repeats: usize,
    median: fn(Vec<f64>) -> f64,
) -> Option<f64> {
    // One window per second, as documented.
    let windows = span_s.round() as usize;
    time_record_a(span_s, windows, Criterion::OutputError, repeats, median)
}

/// `identify_quanser_prediction_error_s`: the same six keys on the same 40 s by the
/// one-step prediction error (one window, the EKF along it; the Jacobian by differences
/// of whole predictions): median wall time (s), or `None` without the data.
pub fn identify_quanser_prediction_error(
    span_s: f64,
    repeats: usize,
    median: fn(Vec<f64>) -> f64,
) -> Option<f64> {
    time_record_a(
        span_s,
        1,
        Criterion::PredictionError { horizon: 1 },
        repeats,
        median,
    )
}

fn time_record_a(
    span_s: f64,
    windows: usize,
    criterion: Criterion,
    repeats: usize,
    median: fn(Vec<f64>) -> f64,
) -> Option<f64> {
    let text = std::fs::read_to_string(RECORD_A).ok()?;
    let table: toml::Table = toml::from_str(flexlink::identify::DEFAULT_SCENARIO_TOML).ok()?;
    let map = vec![
        ("encoder".to_string(), "theta".to_string()),
        ("strain".to_string(), "alpha".to_string()),
    ];
    let log =
        flexlink::identify::ExperimentLog::from_csv(&text, &["encoder", "strain"], &map).ok()?;
    let spec = IdentifySpec {
        fit: [
            "plant.beam.ei",
            "plant.beam.hub_inertia",
            "plant.viscous_friction",
            "plant.damping_ratio",
            "plant.coulomb_friction_nm",
            "sensors.strain.gain",
        ]
        .map(String::from)
        .to_vec(),
        range_s: Some((0.0, span_s)),
        windows,
        criterion,
        ..IdentifySpec::default()
    };
    let mut times = Vec::new();
    for _ in 0..repeats.max(1) {
        let started = std::time::Instant::now();
        identify::identify(&table, &log, &spec).ok()?;
        times.push(started.elapsed().as_secs_f64());
    }
    Some(median(times))
}

/// The identify part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyBenches {
    /// The synthetic log's length (s): 20, or 4 with --quick.
    pub identify_synthetic_log_s: f64,
    /// The span of record A fitted (s): 40, or 4 with --quick.
    pub identify_record_a_span_s: f64,
    /// The grey-box fit of the paper preset's six coefficients from a 20 s log at 1 kHz
    /// (encoder + strain), from a start 30 % off: median wall time on one thread
    /// (with --quick, a 4 s log).
    pub identify_20s_6params_s: IdentifyBench,
    /// The documented identification of the real Quanser link from record A (40 s at
    /// 1 kHz, 40 windows, 6 parameters), median wall time (s); null without the data
    /// (with --quick, its first 4 s in 4 windows).
    pub identify_quanser_record_a_s: Option<f64>,
    /// The same six keys from the same 40 s by the one-step prediction error (one
    /// window, through the EKF), median wall time (s); null without the data.
    pub identify_quanser_prediction_error_s: Option<f64>,
}

/// Run the identify part.
pub fn run(effort: super::Effort) -> IdentifyBenches {
    // --quick fits a fifth of the synthetic log and a tenth of record A.
    let repeats = effort.pick(3, 1);
    let median = super::median;
    let record_a_s = effort.pick(40.0, 4.0);
    let synthetic_s = effort.pick(20.0, 4.0);
    IdentifyBenches {
        identify_synthetic_log_s: synthetic_s,
        identify_record_a_span_s: record_a_s,
        identify_20s_6params_s: identify_20s_6params(synthetic_s, repeats, median),
        identify_quanser_record_a_s: identify_quanser_record_a(record_a_s, repeats, median),
        identify_quanser_prediction_error_s: identify_quanser_prediction_error(
            record_a_s, repeats, median,
        ),
    }
}
