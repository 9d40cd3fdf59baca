//! The prediction-error criterion: each measurement predicted `H` samples ahead from the
//! EKF's estimate of the state `H` samples before, on the scenario's own channels.
//!
//! Output error simulates a window from one initial state, so every effect the model
//! lacks (a friction it has wrong, a disturbance) accumulates over the window; on
//! closed-loop data the controller then feeds that error back into the logged input.
//! The filter corrects the state with every measurement, so a prediction only carries
//! what the model does wrong over `H` samples: `H = 1` is the classic one-step
//! prediction-error method, a large `H` tends to output error. The filter is the one
//! the controllers use ([`crate::control::Ekf`]: process noise on the hub torque, the
//! channels' variances with the encoder's quantization); its noise level is the
//! scenario's `[estimator] torque_noise_nm` and can itself be a fitted key.

use crate::control::Ekf;
use crate::numerics::Rk4;

use super::IdentifyError;
use super::sensitivity::SensedPlant;

/// Longest prediction horizon (samples): a window costs `rows x H` model steps.
pub const MAX_HORIZON: usize = 10_000;

/// How far the sample times of a window may stray from even spacing (a fraction of
/// the interval): the filter is discretized once per interval, on the mean one; logs
/// written with a millisecond's rounding in a text column stay well inside this.
const SPACING_TOLERANCE: f64 = 0.01;

/// The window of the log a prediction runs on: its times, inputs and measurements.
pub struct LogWindow<'a> {
    /// Sample times.
    pub t: &'a [f64],
    /// The input at each sample, held to the next.
    pub u: &'a [f64],
    /// Per channel, the measurements at each sample.
    pub y: Vec<&'a [f64]>,
}

/// The sample interval of `t`, checked to be even.
pub fn even_interval(t: &[f64]) -> Result<f64, IdentifyError> {
    if t.len() < 2 {
        return Err(IdentifyError::Spec {
            reason: "a window of the prediction-error criterion needs at least 2 samples"
                .to_string(),
        });
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    for pair in t.windows(2) {
        if ((pair[1] - pair[0]) - dt).abs() > SPACING_TOLERANCE * dt {
            return Err(IdentifyError::Spec {
                reason: format!(
                    "the prediction-error criterion needs evenly spaced samples (its filter \
                     is sampled at one interval): the log's interval {:.6} s at t = {} s \
                     differs from the mean {dt:.6} s by more than {:.0} %",
                    pair[1] - pair[0],
                    pair[0],
                    SPACING_TOLERANCE * 100.0
                ),
            });
        }
    }
    Ok(dt)
}

/// Predict every measurement of the window `horizon` samples ahead: `y` gets
/// `t.len() * channels` values, row-major. Row `k` is the model's reading after
/// stepping the filtered estimate of row `k - horizon` through the logged input; the
/// first `horizon` rows, which have no such estimate, step from the first row's.
pub fn predict_ahead(
    arm: &SensedPlant,
    horizon: usize,
    w: &LogWindow,
    y: &mut [f64],
) -> Result<(), IdentifyError> {
    let failed = |reason: String| IdentifyError::Model { reason };
    let (n, m, rows) = (arm.plant.n_states(), arm.channels.len(), w.t.len());
    let dt = even_interval(w.t)?;
    let mut ekf = Ekf::new(arm.plant.clone(), &arm.channels, arm.torque_noise_nm, dt)
        .map_err(|e| failed(e.to_string()))?;
    // The filtered estimates of the last `horizon + 1` rows.
    let slots = horizon + 1;
    let mut ring = vec![0.0; slots * n];
    let mut x = vec![0.0; n];
    let mut now = vec![0.0; m];
    let mut rk = Rk4::new(n);
    for k in 0..rows {
        for (c, v) in now.iter_mut().enumerate() {
            *v = w.y[c][k];
        }
        let applied = (k > 0).then(|| w.u[k - 1]);
        ekf.step(&now, applied).map_err(|e| failed(e.to_string()))?;
        let slot = k % slots;
        ring[slot * n..(slot + 1) * n].copy_from_slice(ekf.estimate());
        let from = k.saturating_sub(horizon);
        x.copy_from_slice(&ring[(from % slots) * n..(from % slots + 1) * n]);
        for i in from..k {
            let u = w.u[i];
            let model = &arm.plant;
            rk.step(&mut x, w.t[i + 1] - w.t[i], |s, d| model.dynamics(s, u, d))
                .map_err(|e| failed(e.to_string()))?;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(failed(format!(
                "the {horizon}-step prediction of row {k} went non-finite (state {i})"
            )));
        }
        arm.measure(&x, &mut y[k * m..(k + 1) * m]);
    }
    Ok(())
}
