//! `flexlink bench ekf`: the EKF step (predict + correct on encoder + tip) by mode
//! count, along the beam model's closed loop, in the active and the portable kernel.

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

use serde::Serialize;

use flexlink::control::Ekf;
use flexlink::numerics::kernel::Kernel;
use flexlink::sensors::{MeasurementModel, SensorConfig, SensorSet};

use super::ampc::{beam_scenario, mode_step, with_portable};
use super::{Effort, median};

/// The EKF part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct EkfBench {
    /// Median EKF step (µs: predict + correct) per mode count, keys "1".."5".
    pub ekf_step_modes_us: BTreeMap<String, f64>,
    /// The same with the portable kernel (what a CPU without AVX2 + FMA gets).
    pub ekf_step_modes_portable_us: BTreeMap<String, f64>,
}

/// Median EKF step (µs) of a `modes`-mode beam along its AMPC closed loop.
fn ekf_step(modes: usize, max_steps: usize) -> f64 {
    let scenario = beam_scenario(modes);
    let (_, traj) = mode_step(modes, max_steps);
    let sensors_cfg = SensorConfig::encoder_and_tip(1e-4, 1e-3, 0);
    let channels = MeasurementModel::new(&sensors_cfg, &scenario.model);
    let mut ekf = Ekf::new(
        scenario.model.clone(),
        &channels,
        0.1,
        scenario.settings.step_s,
    )
    .expect("valid filter");
    let mut sensors = SensorSet::new(&sensors_cfg, &scenario.plant);
    let mut y = [0.0; 4];
    let mut ekf_us = Vec::with_capacity(traj.len());
    for k in 0..traj.len() {
        sensors.measure(traj.state(k), &mut y);
        let applied = (k > 0).then(|| traj.u[k - 1]);
        let t0 = Instant::now();
        black_box(ekf.step(black_box(&y[..2]), applied)).expect("filter step");
        ekf_us.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    median(ekf_us)
}

fn per_mode(max_steps: usize) -> BTreeMap<String, f64> {
    (1..=5)
        .map(|m| (m.to_string(), ekf_step(m, max_steps)))
        .collect()
}

/// Run the EKF part.
pub fn run(effort: Effort) -> EkfBench {
    let steps = effort.pick(1000, 200);
    let ekf_step_modes_us = per_mode(steps);
    let ekf_step_modes_portable_us = if Kernel::active() == Kernel::Portable {
        ekf_step_modes_us.clone()
    } else {
        with_portable(|| per_mode(steps))
    };
    EkfBench {
        ekf_step_modes_us,
        ekf_step_modes_portable_us,
    }
}
