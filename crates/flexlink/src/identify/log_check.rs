//! A first log against the scenario it is meant for (`flexlink check --log`): its
//! sample rate, the encoder's direction and the strain gauge's sign — the three wirings
//! most likely wrong in the first hour on a new arm, each of which makes an
//! identification or a closed loop fail without saying why.
//!
//! The signs come from equation-error regressions that hold in closed loop too, on
//! smoothed finite differences:
//! - the hub: `theta'' = a u + b theta' + c`; the model's `a` (its input vector's hub
//!   entry at rest) has the sign the log's must have;
//! - the gauge (one mode dominates it): `g'' = -w^2 g - 2 z w g' + k theta'' + c`, the
//!   modal equation `m q'' + c_1 theta'' + k q = 0` read through the gauge; the model's
//!   `k` is the gauge's instantaneous answer to a hub acceleration at rest.

use nalgebra::{DMatrix, DVector};

use super::ExperimentLog;
use crate::scenario::Scenario;
use crate::sensors::{ChannelKind, MeasurementModel};

/// The smoothing window and the difference step (s): well below the flexible modes'
/// periods (0.1 s and more) and above the encoder's count steps at a few hundred Hz.
const SMOOTH_S: f64 = 0.02;
const STEP_S: f64 = 0.01;
/// A sign is called when its coefficient is this many standard errors from zero, the
/// errors widened for the smoothing's correlation (one independent sample per window).
const CONCLUSIVE_T: f64 = 3.0;

/// One sign the log was checked for.
#[derive(Debug, Clone, PartialEq)]
pub struct SignCheck {
    /// The channel (`encoder`, `strain`).
    pub channel: String,
    /// The regression's coefficient on the log.
    pub coefficient: f64,
    /// Its t statistic (coefficient over its widened standard error).
    pub t_statistic: f64,
    /// The sign the scenario's model gives it.
    pub expected_sign: f64,
}

impl SignCheck {
    /// `Some(true)` when the log agrees with the model, `Some(false)` when it has the
    /// opposite sign, `None` when the log cannot tell (too little motion).
    pub fn agrees(&self) -> Option<bool> {
        (self.t_statistic.abs() >= CONCLUSIVE_T)
            .then(|| self.coefficient.signum() == self.expected_sign)
    }
}

/// What `check --log` found.
#[derive(Debug, Clone, PartialEq)]
pub struct LogCheck {
    /// Samples in the log.
    pub samples: usize,
    /// The log's median sample period (s).
    pub period_s: f64,
    /// The scenario's `step_s`.
    pub scenario_period_s: f64,
    /// The relative difference allowed (`[safety] period_tolerance`).
    pub tolerance: f64,
    /// The encoder's direction, if the scenario reads one.
    pub encoder: Option<SignCheck>,
    /// The strain gauge's sign, if the scenario reads one (and an encoder, whose
    /// direction, corrected when it is reversed, it is judged against).
    pub gauge: Option<SignCheck>,
}

impl LogCheck {
    /// Whether the log's rate is the scenario's, within the tolerance.
    pub fn rate_matches(&self) -> bool {
        (self.period_s - self.scenario_period_s).abs() <= self.tolerance * self.scenario_period_s
    }

    /// Everything that disagrees, one sentence each (empty: the log fits the scenario).
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.rate_matches() {
            out.push(format!(
                "the log is sampled every {:.4} ms ({:.1} Hz), the scenario is built for \
                 step_s = {} s ({:.1} Hz): a rig at the log's rate would be stopped \
                 (reason sample_period), as the controller's model, estimator and horizon \
                 assume the scenario's (identify and validate read any rate)",
                self.period_s * 1e3,
                1.0 / self.period_s,
                self.scenario_period_s,
                1.0 / self.scenario_period_s
            ));
        }
        for (check, what) in [
            (
                &self.encoder,
                "the hub turns against the input: the encoder counts the other way (or the motor is wired reversed); flip the encoder's sign in the rig's driver",
            ),
            (
                &self.gauge,
                "the strain gauge reads the deflection with the opposite sign: set sensors.strain.gain negative, or swap the gauge's leads",
            ),
        ] {
            if let Some(c) = check
                && c.agrees() == Some(false)
            {
                out.push(format!(
                    "{}: {what} (coefficient {:.4e}, t = {:.1}; the model's sign is {})",
                    c.channel,
                    c.coefficient,
                    c.t_statistic,
                    if c.expected_sign > 0.0 { "+" } else { "-" }
                ));
            }
        }
        out
    }
}

/// Check `log` against `scenario` (its channels named as the scenario's).
pub fn check_log(scenario: &Scenario, log: &ExperimentLog) -> Result<LogCheck, String> {
    let n = log.len();
    if n < 3 {
        return Err(format!("the log has {n} samples: at least 3 are needed"));
    }
    let mut dts: Vec<f64> = log.t.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    let period_s = dts[dts.len() / 2];
    let model = &scenario.model;
    let nc = model.n_coords();
    let mut g = vec![0.0; model.n_states()];
    model
        .input_vector(&vec![0.0; model.n_states()], &mut g)
        .map_err(|e| e.to_string())?;
    let hub_gain = g[nc];
    let channels = scenario.sensors().map(|s| MeasurementModel::new(s, model));
    let channel = |kind: ChannelKind| -> Option<(usize, [f64; crate::model::MAX_STATES])> {
        let channels = channels.as_ref()?;
        let i = channels.kinds.iter().position(|k| *k == kind)?;
        Some((i, channels.channels[i].row))
    };
    let diff = Differences::new(period_s);
    let encoder = channel(ChannelKind::Encoder).and_then(|(i, row)| {
        let theta = diff.smooth(&log.channels[i]);
        let (rate, accel) = (diff.first(&theta), diff.second(&theta));
        let fit = regress(&accel, &[&log.u, &rate], &diff)?;
        Some(SignCheck {
            channel: log.names[i].clone(),
            coefficient: fit.0[0],
            t_statistic: fit.1[0],
            expected_sign: (hub_gain * row[0]).signum(),
        })
    });
    let gauge = match (channel(ChannelKind::Encoder), channel(ChannelKind::Strain)) {
        (Some((ie, erow)), Some((is, srow))) => {
            let theta = diff.smooth(&log.channels[ie]);
            let gauge = diff.smooth(&log.channels[is]);
            let accel = diff.second(&theta);
            let (rate, gauge_accel) = (diff.first(&gauge), diff.second(&gauge));
            // The gauge's answer to a hub acceleration at rest, per unit of the
            // encoder's reading of that acceleration.
            let gauge_per_hub: f64 = (1..=model.n_modes())
                .map(|m| srow[m] * g[nc + m])
                .sum::<f64>()
                / (hub_gain * erow[0]);
            regress(&gauge_accel, &[&gauge, &rate, &accel], &diff).map(|fit| SignCheck {
                channel: log.names[is].clone(),
                coefficient: fit.0[2],
                t_statistic: fit.1[2],
                expected_sign: gauge_per_hub.signum(),
            })
        }
        _ => None,
    };
    // The gauge is judged against the hub's acceleration as the encoder reads it: with
    // the encoder reversed, so is that, and the gauge's own sign is the other one.
    let encoder_reversed = encoder.as_ref().and_then(SignCheck::agrees) == Some(false);
    let gauge = gauge.map(|g| {
        if encoder_reversed {
            SignCheck {
                coefficient: -g.coefficient,
                t_statistic: -g.t_statistic,
                ..g
            }
        } else {
            g
        }
    });
    Ok(LogCheck {
        samples: n,
        period_s,
        scenario_period_s: scenario.settings.step_s,
        tolerance: scenario.safety_limits().period.tolerance,
        encoder,
        gauge,
    })
}

/// Moving averages and central differences at the log's period.
struct Differences {
    window: usize,
    step: usize,
    h: f64,
}

impl Differences {
    fn new(period_s: f64) -> Self {
        let window = ((SMOOTH_S / period_s).round() as usize).max(1);
        let step = ((STEP_S / period_s).round() as usize).max(1);
        Differences {
            window,
            step,
            h: step as f64 * period_s,
        }
    }

    /// A centred moving average (shorter at the ends).
    fn smooth(&self, x: &[f64]) -> Vec<f64> {
        let half = self.window / 2;
        let mut prefix = vec![0.0; x.len() + 1];
        for (i, v) in x.iter().enumerate() {
            prefix[i + 1] = prefix[i] + v;
        }
        (0..x.len())
            .map(|i| {
                let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
                (prefix[hi] - prefix[lo]) / (hi - lo) as f64
            })
            .collect()
    }

    /// Central first difference (0 where it does not reach).
    fn first(&self, x: &[f64]) -> Vec<f64> {
        let s = self.step;
        (0..x.len())
            .map(|i| {
                if i >= s && i + s < x.len() {
                    (x[i + s] - x[i - s]) / (2.0 * self.h)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Central second difference (0 where it does not reach).
    fn second(&self, x: &[f64]) -> Vec<f64> {
        let s = self.step;
        (0..x.len())
            .map(|i| {
                if i >= s && i + s < x.len() {
                    (x[i + s] - 2.0 * x[i] + x[i - s]) / (self.h * self.h)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Least squares of `y` on `xs` and a constant over the samples every difference
/// reaches: the coefficients of `xs` and their t statistics, the standard errors
/// widened by `sqrt(window)` (the smoothing's samples) for the smoothing's correlation. `None` when the columns
/// are degenerate (no motion).
fn regress(y: &[f64], xs: &[&[f64]], diff: &Differences) -> Option<(Vec<f64>, Vec<f64>)> {
    // Away from the ends, where the averages are short and the differences zero.
    let (window, edge) = (diff.window, diff.window + 2 * diff.step);
    let rows: Vec<usize> = (edge.min(y.len())..y.len().saturating_sub(edge)).collect();
    let p = xs.len() + 1;
    if rows.len() <= p + 1 {
        return None;
    }
    let a = DMatrix::from_fn(rows.len(), p, |r, c| {
        if c < xs.len() { xs[c][rows[r]] } else { 1.0 }
    });
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|&r| y[r]));
    let ata = a.tr_mul(&a);
    let chol = ata.clone().cholesky()?;
    let coef = chol.solve(&a.tr_mul(&b));
    let residual = &b - &a * &coef;
    let dof = (rows.len() - p) as f64;
    let sigma2 = residual.norm_squared() / dof;
    let inv = chol.inverse();
    let t = (0..xs.len())
        .map(|j| coef[j] / (sigma2 * inv[(j, j)] * window as f64).sqrt())
        .collect::<Vec<_>>();
    t.iter()
        .all(|v| v.is_finite())
        .then(|| (coef.iter().take(xs.len()).copied().collect(), t))
}
