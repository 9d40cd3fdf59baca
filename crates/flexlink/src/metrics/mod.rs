//! Performance metrics of a run, as the paper's Table 3 defines them, and more.

use serde::{Deserialize, Serialize};

mod adaptation;
mod moves;
mod table;

pub use adaptation::{ARRIVAL_BAND, AdaptationMetrics, adaptation_metrics};
pub use moves::{MoveMetrics, first_move, later_moves};
pub use table::{METRICS, Metric, UnitClass};

use crate::control::OutputConstraint;
use crate::model::FlexibleLink;
use crate::sim::Trajectory;

/// Width of the settling band, relative to the size of the move `|theta_ref - theta(0)|`.
pub const SETTLING_BAND: f64 = 0.05;

/// Metrics of one closed-loop run. Angles in rad, times in s, the input in its own unit
/// (N m, or V for a motor): [`unit_of`] names each key's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Standard overshoot: the excursion past `theta_ref` in the direction of the move,
    /// relative to the move `|theta_ref - theta(0)|`, in % (0 if none; `None` for a
    /// regulation, where there is no move).
    /// `None` if `theta_ref = 0`.
    pub overshoot_pct: Option<f64>,
    /// The paper's Table 3 convention, `(max theta - theta_ref) / (2 pi)`, in %.
    pub paper_overshoot_pct: f64,
    /// Last entry into the 5 % band around `theta_ref` (linear interpolation between
    /// samples); `None` if the run ends outside the band.
    pub settling_time_s: Option<f64>,
    /// `max |q_1|` over the run (the first modal coordinate; Table 3).
    pub max_abs_q: f64,
    /// `max |theta - theta_ref|` over the second half of the run (rad): what is left of
    /// the tracking error once the manoeuvre is over (a disturbance not rejected).
    pub late_max_abs_theta_error_rad: f64,
    /// Peak tip deflection `max |w(L)|` (m), all of the plant's modes.
    pub max_abs_tip_m: f64,
    /// `sqrt(mean q(k)^2)` over all samples.
    pub rmse_q: f64,
    /// Peak applied input `max |u|`.
    pub max_abs_u: f64,
    /// Peak of the sliding variable, `max |s|` (0 without a sliding-mode layer).
    pub max_abs_s: f64,
    /// Chattering of `u_ism`: its total variation per second, `sum |du_ism| / T`.
    pub ism_total_variation_per_s: f64,
    /// Total variation per second of the applied input.
    pub u_total_variation_per_s: f64,
    /// Total variation of the applied input, `sum |du|`.
    pub u_total_variation: f64,
    /// Energy of the input, `∫ u^2 dt` (trapezoidal; the input's unit squared times s).
    pub input_energy: f64,
    /// RMS of the input from the settling time on: what the motor still receives once
    /// the arm is where it should be (`None` without a settling, or under 2 samples).
    pub u_rms_after_settling: Option<f64>,
    /// Total variation per second of the input from the settling time on: the
    /// chatter an amplifier and a motor hear at rest (`None` as above).
    pub u_total_variation_after_settling: Option<f64>,
    /// Deprecated (kept for one release): `u_total_variation`, named when the input was
    /// always a torque.
    #[serde(default)]
    pub u_total_variation_nm: f64,
    /// Deprecated (kept for one release): `input_energy`.
    #[serde(default)]
    pub input_energy_n2m2s: f64,
    /// With a state estimator: RMS of `theta_hat - theta` (rad) and `q_hat - q` (first
    /// mode) over all samples.
    pub rmse_theta_estimation_error: Option<f64>,
    /// RMSE of the estimate of `q_1` (with an estimator).
    pub rmse_q_estimation_error: Option<f64>,
}

fn total_variation(v: &[f64]) -> f64 {
    v.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

fn total_variation_per_s(v: &[f64], duration: f64) -> f64 {
    if duration > 0.0 {
        total_variation(v) / duration
    } else {
        0.0
    }
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Settling time: the last time `|y - reference|` enters the band `tolerance` for good.
pub fn settling_time(t: &[f64], y: &[f64], reference: f64, tolerance: f64) -> Option<f64> {
    let outside = |v: f64| (v - reference).abs() > tolerance;
    match y.iter().rposition(|v| outside(*v)) {
        None => Some(t.first().copied().unwrap_or(0.0)),
        Some(k) if k + 1 == y.len() => None,
        Some(k) => {
            // Interpolate the crossing of the band edge between samples k and k+1.
            let (e0, e1) = ((y[k] - reference).abs(), (y[k + 1] - reference).abs());
            let frac = if e0 > e1 {
                ((e0 - tolerance) / (e0 - e1)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            Some(t[k] + frac * (t[k + 1] - t[k]))
        }
    }
}

impl Metrics {
    /// The metrics of `traj` for the hub setpoint `theta_ref` (rad).
    pub fn of(traj: &Trajectory, theta_ref: f64) -> Metrics {
        let theta = traj.theta();
        let q = traj.q();
        let duration = traj.t.last().copied().unwrap_or(0.0) - traj.t[0];
        // The move is from theta(0) to theta_ref; overshoot is the excursion past the
        // reference in the direction of the move, relative to the move's size.
        let theta0 = theta.first().copied().unwrap_or(0.0);
        let step = theta_ref - theta0;
        let excess = if step >= 0.0 {
            theta.iter().copied().fold(f64::NEG_INFINITY, f64::max) - theta_ref
        } else {
            theta_ref - theta.iter().copied().fold(f64::INFINITY, f64::min)
        }
        .max(0.0);
        let settling_time_s = settling_time(&traj.t, &theta, theta_ref, SETTLING_BAND * step.abs());
        let settled = settling_time_s.and_then(|ts| {
            let from = traj.t.partition_point(|t| *t < ts);
            let (t, u) = (&traj.t[from..], &traj.u[from..]);
            let span = t.last()? - t.first()?;
            (u.len() >= 2 && span > 0.0).then(|| {
                let rms = (u.iter().map(|v| v * v).sum::<f64>() / u.len() as f64).sqrt();
                (rms, total_variation(u) / span)
            })
        });
        let u_total_variation = total_variation(&traj.u);
        let input_energy = traj
            .t
            .windows(2)
            .zip(traj.u.windows(2))
            .map(|(t, u)| 0.5 * (t[1] - t[0]) * (u[0] * u[0] + u[1] * u[1]))
            .sum();
        Metrics {
            overshoot_pct: (step != 0.0).then(|| 100.0 * excess / step.abs()),
            paper_overshoot_pct: 100.0 * excess / (2.0 * std::f64::consts::PI),
            settling_time_s,
            max_abs_q: max_abs(q.iter().copied()),
            max_abs_tip_m: max_abs(traj.tip_deflection.iter().copied()),
            late_max_abs_theta_error_rad: max_abs(
                traj.t
                    .iter()
                    .zip(&theta)
                    .filter(|(t, _)| **t >= traj.t[0] + 0.5 * duration)
                    .map(|(_, th)| th - theta_ref),
            ),
            rmse_q: (q.iter().map(|v| v * v).sum::<f64>() / q.len() as f64).sqrt(),
            max_abs_u: max_abs(traj.u.iter().copied()),
            max_abs_s: max_abs(traj.s.iter().copied()),
            ism_total_variation_per_s: total_variation_per_s(&traj.u_ism, duration),
            u_total_variation_per_s: total_variation_per_s(&traj.u, duration),
            u_total_variation,
            input_energy,
            u_rms_after_settling: settled.map(|(rms, _)| rms),
            u_total_variation_after_settling: settled.map(|(_, tv)| tv),
            u_total_variation_nm: u_total_variation,
            input_energy_n2m2s: input_energy,
            rmse_theta_estimation_error: rms_error(&traj.estimate_component(0), &theta),
            rmse_q_estimation_error: rms_error(&traj.estimate_component(1), &q),
        }
    }
}

/// The unit of a `metrics.json` key for a plant whose input is in `input` (`"N m"` or
/// `"V"`); `None` for a key that is not a metric. From [`METRICS`], so that no door guesses
/// a unit from a name; `active_fraction` (compare's share of binding samples) besides.
pub fn unit_of(key: &str, input: &str) -> Option<String> {
    match Metric::named(key) {
        Some(m) => Some(m.unit.unit(input)),
        None => (key == "active_fraction").then(|| "of samples".to_string()),
    }
}

/// Constraint `c`'s output along the plant's trajectory, computed from the plant's own
/// state (its tip shape, all its modes); `None` if the plant lacks the output.
pub fn constrained_output(
    traj: &Trajectory,
    plant: &FlexibleLink,
    c: &OutputConstraint,
) -> Option<Vec<f64>> {
    let mut row = vec![0.0; plant.n_states()];
    c.output.row(plant, &mut row, "output").ok()?;
    Some(
        (0..traj.len())
            .map(|k| row.iter().zip(traj.state(k)).map(|(e, x)| e * x).sum())
            .collect(),
    )
}

/// The largest violation of output constraint `c` along the plant's trajectory,
/// `max_k max(0, z_k - max, min - z_k)`: the bound on the prediction is judged by what
/// the plant did.
pub fn constraint_violation(traj: &Trajectory, plant: &FlexibleLink, c: &OutputConstraint) -> f64 {
    let Some(z) = constrained_output(traj, plant, c) else {
        return f64::NAN;
    };
    z.iter()
        .map(|z| {
            let above = c.max.map_or(0.0, |hi| z - hi);
            let below = c.min.map_or(0.0, |lo| lo - z);
            above.max(below).max(0.0)
        })
        .fold(0.0, f64::max)
}

/// The share of samples at which a constraint of the MPC move was binding.
pub fn active_fraction(traj: &Trajectory) -> f64 {
    let active = traj.constraint_active.iter().filter(|a| **a).count();
    active as f64 / traj.constraint_active.len().max(1) as f64
}

/// RMS of `estimate - truth`, `None` without an estimate.
fn rms_error(estimate: &[f64], truth: &[f64]) -> Option<f64> {
    (!estimate.is_empty()).then(|| {
        let sum: f64 = estimate
            .iter()
            .zip(truth)
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        (sum / estimate.len() as f64).sqrt()
    })
}

/// `max_k |a_k - b_k|` over the common length.
pub fn max_abs_deviation(a: &[f64], b: &[f64]) -> f64 {
    max_abs(a.iter().zip(b).map(|(x, y)| x - y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_time_interpolates_the_last_entry() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 0.5, 1.2, 0.98, 1.0];
        // Band 0.05 around 1: last outside sample is t = 2 (error 0.2), next error 0.02;
        // the edge 0.05 is crossed at 2 + (0.2 - 0.05) / (0.2 - 0.02) = 2.8333.
        let ts = settling_time(&t, &y, 1.0, 0.05).unwrap();
        assert!((ts - (2.0 + 0.15 / 0.18)).abs() < 1e-12);
        assert_eq!(
            settling_time(&t, &[0.0, 0.0, 0.0, 0.0, 0.5], 1.0, 0.05),
            None
        );
    }

    #[test]
    fn total_variation_counts_every_reversal() {
        let v = [0.0, 1.0, -1.0, 1.0];
        assert!((total_variation_per_s(&v, 2.0) - 2.5).abs() < 1e-15);
    }
}
