//! A schedule of setpoints (`[reference] steps`), measured move by move: the run's
//! metrics describe the first move (the samples before the first step), and each later
//! step gets its own overshoot, settling time and deflection.

use serde::{Deserialize, Serialize};

use super::Metrics;
use crate::control::ReferenceStep;
use crate::sim::Trajectory;

/// One later move of the schedule, measured on its own samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MoveMetrics {
    /// When the step applied (s).
    pub t_s: f64,
    /// Its setpoint (rad).
    pub theta_rad: f64,
    /// The overshoot past it in the direction of the move, relative to the move, in %
    /// (`None` when the hub already stood there).
    pub overshoot_pct: Option<f64>,
    /// The time from the step to the last entry into the 5 % band (s); `None` if the
    /// move ends outside it.
    pub settling_time_s: Option<f64>,
    /// The largest tip deflection during the move (m).
    pub max_abs_tip_m: f64,
}

/// The run's metrics: of the move to `theta_ref` over the whole run without `steps`,
/// over the samples before the first step with them.
pub fn first_move(traj: &Trajectory, theta_ref: f64, steps: &[ReferenceStep]) -> Metrics {
    match steps.first() {
        None => Metrics::of(traj, theta_ref),
        Some(first) => Metrics::of(&traj.between(f64::NEG_INFINITY, first.t_s), theta_ref),
    }
}

/// Each step's move, from its time to the next step's (or the run's end).
pub fn later_moves(traj: &Trajectory, steps: &[ReferenceStep]) -> Vec<MoveMetrics> {
    steps
        .iter()
        .enumerate()
        .filter_map(|(i, step)| {
            let until = steps.get(i + 1).map_or(f64::INFINITY, |next| next.t_s);
            let part = traj.between(step.t_s, until);
            (part.len() >= 2).then(|| {
                let m = Metrics::of(&part, step.theta_rad);
                MoveMetrics {
                    t_s: step.t_s,
                    theta_rad: step.theta_rad,
                    overshoot_pct: m.overshoot_pct,
                    settling_time_s: m.settling_time_s.map(|t| t - part.t[0]),
                    max_abs_tip_m: m.max_abs_tip_m,
                }
            })
        })
        .collect()
}
