//! `flexlink bench`'s figures of the rig's door: the step from measurements (the
//! estimator, then the AMPC) against the step from the state, and the C ABI's call
//! against the Rust call, each pair measured in the same run on the same inputs.

use std::hint::black_box;
use std::time::Instant;

use flexlink::scenario::Scenario;
use serde::Serialize;

/// Medians (µs) of one mode count's steps.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MeasuredStep {
    /// AMPC (Np = 2000) on the true state, no estimator.
    pub state_us: f64,
    /// EKF on a 4096-count encoder + strain gauge, then the AMPC: `step_measured`.
    pub measured_us: f64,
    /// `measured_us / state_us`.
    pub ratio: f64,
}

/// A 1 s move of a `modes`-mode beam, read by encoder + strain through the EKF or not.
fn scenario_text(modes: usize, sensors: bool) -> String {
    let channels = if sensors {
        "[sensors]\nchannels = [\"encoder\", \"strain\"]\n[sensors.strain]\nnoise = 1e-4\n\
         [estimator]\nkind = \"ekf\"\n"
    } else {
        ""
    };
    format!(
        "duration_s = 1.0\n[reference]\ntheta_rad = 1.0\n[plant]\npreset = \"beam\"\n\
         [plant.beam]\nmodes = {modes}\n{channels}"
    )
}

fn scenario(modes: usize, sensors: bool) -> Scenario {
    Scenario::from_toml_str(&scenario_text(modes, sensors)).expect("bench scenario")
}

/// Per-call times (µs) of `step` over the inputs `ys`.
fn times(ys: &[Vec<f64>], dt: f64, mut step: impl FnMut(f64, &[f64])) -> Vec<f64> {
    ys.iter()
        .enumerate()
        .map(|(k, y)| {
            let t0 = Instant::now();
            step(k as f64 * dt, black_box(y));
            t0.elapsed().as_secs_f64() * 1e6
        })
        .collect()
}

/// The encoder + strain scenario of `modes` modes, and the first `steps` samples of its
/// closed loop: the measurements and the states.
fn recorded(modes: usize, steps: usize) -> (Scenario, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let with = scenario(modes, true);
    let traj = with.run(&mut |_| {}).expect("bench run");
    let n = traj.len().min(steps);
    let ys = (0..n)
        .map(|k| traj.measurements[2 * k..2 * k + 2].to_vec())
        .collect();
    let xs = (0..n).map(|k| traj.state(k).to_vec()).collect();
    (with, ys, xs)
}

/// The measured door against the state door, `modes` modes, over `steps` samples of
/// the closed loop's own measurements and states.
pub fn measured_step(modes: usize, steps: usize, median: fn(Vec<f64>) -> f64) -> MeasuredStep {
    let (with, ys, xs) = recorded(modes, steps);
    let dt = with.settings.step_s;
    let mut measured = with.measured_controller().expect("bench controller");
    let measured_us = median(times(&ys, dt, |t, y| {
        black_box(measured.step_measured(t, y)).expect("bench step");
    }));
    let mut state = scenario(modes, false)
        .measured_controller()
        .expect("bench controller");
    let state_us = median(times(&xs, dt, |t, x| {
        black_box(state.step_measured(t, x)).expect("bench step");
    }));
    MeasuredStep {
        state_us,
        measured_us,
        ratio: (measured_us / state_us * 1e3).round() / 1e3,
    }
}

/// The C ABI's `flexlink_controller_step` against the Rust `step_measured` on the same
/// controller and inputs (1 mode, encoder + strain): the difference of the medians (µs).
pub fn c_api_overhead(steps: usize, median: fn(Vec<f64>) -> f64) -> f64 {
    let (with, ys, _) = recorded(1, steps);
    let dt = with.settings.step_s;
    let text = scenario_text(1, true);
    let mut err = [0 as std::ffi::c_char; 256];
    // SAFETY: the text and the error buffer outlive the call; lengths are theirs.
    let ctrl = unsafe {
        flexlink_c::flexlink_controller_new(
            text.as_ptr().cast(),
            text.len(),
            err.as_mut_ptr(),
            err.len(),
        )
    };
    assert!(!ctrl.is_null(), "bench controller through the C ABI");
    let mut u = 0.0;
    let c_us = median(times(&ys, dt, |t, y| {
        // SAFETY: ctrl is live; y has y.len() doubles; u is writable.
        let status =
            unsafe { flexlink_c::flexlink_controller_step(ctrl, t, y.as_ptr(), y.len(), &mut u) };
        assert_eq!(status, 0);
        black_box(u);
    }));
    // SAFETY: ctrl came from flexlink_controller_new and is freed once.
    unsafe { flexlink_c::flexlink_controller_free(ctrl) };
    let mut rust = with.measured_controller().expect("bench controller");
    let rust_us = median(times(&ys, dt, |t, y| {
        black_box(rust.step_measured(t, y)).expect("bench step");
    }));
    ((c_us - rust_us) * 1e3).round() / 1e3
}

/// Keys a bench controller adapts, in order: the first `k` of them for `k` keys.
const ADAPTED: [&str; 3] = [
    "\"disturbance.input_bias\"",
    "\"plant.tip_mass_kg\"",
    "\"plant.beam.ei\"",
];

/// The whole measured step (EKF on encoder + strain with `keys` adapted keys, then the
/// AMPC at Np = 2000), 1 mode, over the closed loop's own measurements (µs, median).
pub fn adapt_step(keys: usize, steps: usize, median: fn(Vec<f64>) -> f64) -> f64 {
    // A tip mass of 0 needs its initial uncertainty.
    let std = if keys >= 2 {
        "adapt_std = { plant.tip_mass_kg = 0.01 }\n"
    } else {
        ""
    };
    let adapt = format!("adapt = [{}]\n{std}", ADAPTED[..keys].join(", "));
    let text = scenario_text(1, true).replace(
        "kind = \"ekf\"\n",
        &format!(
            "kind = \"ekf\"\n{}",
            if keys > 0 { adapt } else { String::new() }
        ),
    );
    let s = Scenario::from_toml_str(&text).expect("bench scenario");
    // Its own closed loop's measurements: the replay is that loop again, sample for
    // sample (another loop's would drive the estimates where no arm goes).
    let traj = s.run(&mut |_| {}).expect("bench run");
    let ys: Vec<Vec<f64>> = (0..traj.len().min(steps))
        .map(|k| traj.measurements[2 * k..2 * k + 2].to_vec())
        .collect();
    let mut measured = s.measured_controller().expect("bench controller");
    median(times(&ys, s.settings.step_s, |t, y| {
        black_box(measured.step_measured(t, y)).expect("bench step");
    }))
}

/// The measured part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct MeasuredBench {
    /// The step a rig drives, from measurements (EKF on encoder + strain, then the AMPC
    /// at Np = 2000), against the step from the state, keys "1" and "5" (modes).
    pub controller_step_measured_us: std::collections::BTreeMap<String, MeasuredStep>,
    /// The C ABI's step minus the Rust step on the same controller and inputs (µs per
    /// call, difference of medians in the same run; 1 mode).
    pub c_api_step_overhead_us: f64,
    /// The whole measured step (EKF + AMPC, 1 mode, encoder + strain) with 0 to 3 keys
    /// adapted (`[estimator] adapt`: the input bias, the tip mass, the beam's EI), keys
    /// "0".."3" (µs, medians in the same run).
    pub ekf_adapt_step_us: std::collections::BTreeMap<String, f64>,
    /// `ekf_adapt_step_us["2"] / ekf_adapt_step_us["0"]` (the target: at most 2).
    pub ekf_adapt_two_keys_ratio: f64,
}

/// Run the measured part.
pub fn run(effort: super::Effort) -> MeasuredBench {
    let steps = effort.pick(1000, 300);
    let adapt: Vec<f64> = (0..=3)
        .map(|k| adapt_step(k, steps, super::median))
        .collect();
    MeasuredBench {
        controller_step_measured_us: [1, 5]
            .into_iter()
            .map(|m| (m.to_string(), measured_step(m, steps, super::median)))
            .collect(),
        c_api_step_overhead_us: c_api_overhead(steps, super::median),
        ekf_adapt_two_keys_ratio: (adapt[2] / adapt[0] * 1e3).round() / 1e3,
        ekf_adapt_step_us: adapt
            .iter()
            .enumerate()
            .map(|(k, us)| (k.to_string(), *us))
            .collect(),
    }
}
