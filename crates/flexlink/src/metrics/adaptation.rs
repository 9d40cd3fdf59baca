//! What `metrics.json` says of each adapted key (`[estimator] adapt`): where the estimate
//! ended, and — when the simulation knows the truth (a tip mass) — how far from it, how
//! soon after the last change it came within 5 % to stay, and whether its error is as
//! large as its standard deviation claims (the NEES).

use serde::Serialize;

use crate::sim::Trajectory;

/// Relative band an estimate must enter and stay in to count as arrived.
pub const ARRIVAL_BAND: f64 = 0.05;

/// One adapted key's run, for `metrics.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdaptationMetrics {
    /// The key.
    pub key: String,
    /// Its estimate at the last sample.
    pub final_estimate: f64,
    /// That estimate's standard deviation.
    pub final_std: f64,
    /// The true value at the last sample, when the simulation knows it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<f64>,
    /// `final_estimate - truth`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_bias: Option<f64>,
    /// Time from the truth's last change (or the start) until the estimate is within
    /// 5 % of it and stays there to the end (s); absent if it never does.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_to_within_5_percent_s: Option<f64>,
    /// Mean of `(estimate - truth)^2 / std^2` from that arrival to the end: about 1 for a
    /// consistent filter (a chi-square of one degree of freedom).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nees_mean: Option<f64>,
}

/// The metrics of every adapted key; `truth(key)` gives the true value at each sample
/// when it is known.
pub fn adaptation_metrics(
    traj: &Trajectory,
    truth: impl Fn(&str) -> Option<Vec<f64>>,
) -> Vec<AdaptationMetrics> {
    traj.parameter_names
        .iter()
        .enumerate()
        .filter_map(|(k, key)| {
            let (p, std) = traj.parameter_component(k);
            let end = p.len().checked_sub(1)?;
            let mut m = AdaptationMetrics {
                key: key.clone(),
                final_estimate: p[end],
                final_std: std[end],
                truth: None,
                final_bias: None,
                time_to_within_5_percent_s: None,
                nees_mean: None,
            };
            if let Some(truth) = truth(key).filter(|v| v.len() == p.len()) {
                m.truth = Some(truth[end]);
                m.final_bias = Some(p[end] - truth[end]);
                let changed = (1..truth.len()).rev().find(|&i| truth[i] != truth[i - 1]);
                let from = changed.unwrap_or(0);
                let outside = |i: usize| {
                    (p[i] - truth[i]).abs() > ARRIVAL_BAND * truth[i].abs().max(f64::MIN_POSITIVE)
                };
                let last_out = (from..p.len()).rev().find(|&i| outside(i));
                let arrival = match last_out {
                    None => Some(from),
                    Some(i) if i < end => Some(i + 1),
                    Some(_) => None,
                };
                if let Some(a) = arrival {
                    m.time_to_within_5_percent_s = Some(traj.t[a] - traj.t[from]);
                    let nees: f64 = (a..=end)
                        .map(|i| ((p[i] - truth[i]) / std[i]).powi(2))
                        .sum();
                    m.nees_mean = Some(nees / (end - a + 1) as f64);
                }
            }
            Some(m)
        })
        .collect()
}
