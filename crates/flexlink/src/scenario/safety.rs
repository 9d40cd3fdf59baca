//! The `[safety]` table: limits `flexlink rig` enforces whatever the controller says —
//! the command clipped, the arm's estimated state bounded, a watchdog on the rig's
//! measurements, and how to stop.

use serde::Deserialize;

use super::error::{ScenarioError, invalid};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
enum StopSpec {
    #[default]
    Ramp,
    Zero,
}

/// The `[safety]` table as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SafetySpec {
    torque_limit_nm: Option<f64>,
    voltage_limit_v: Option<f64>,
    theta_min_rad: Option<f64>,
    theta_max_rad: Option<f64>,
    rate_limit_rad_s: Option<f64>,
    tip_limit_m: Option<f64>,
    watchdog_samples: Option<usize>,
    hold_samples: Option<usize>,
    period_tolerance: Option<f64>,
    period_trip_samples: Option<usize>,
    #[serde(default)]
    stop: StopSpec,
    ramp_s: Option<f64>,
}

/// How a safety stop brings the command to zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SafeStop {
    /// At once.
    Zero,
    /// Linearly from the last command to zero over this long (s).
    Ramp(f64),
}

/// The limits of `[safety]`, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// Every command is clipped to `±input_limit` (the plant's input unit).
    pub input_limit: Option<f64>,
    /// The hub angle the arm may reach (rad), on the estimate.
    pub theta_range: (Option<f64>, Option<f64>),
    /// The largest hub rate (rad/s), on the estimate.
    pub rate_limit_rad_s: Option<f64>,
    /// The largest tip deflection (m), on the estimate.
    pub tip_limit_m: Option<f64>,
    /// Samples without a valid measurement before a stop.
    pub watchdog_samples: Option<usize>,
    /// Sample times a rig may hold its last command without an answer before it
    /// ramps it down itself (the emulator does; `docs/rig-protocol.md`).
    pub hold_samples: usize,
    /// How far the rig's sample period may stray from `step_s`.
    pub period: PeriodCheck,
    /// How to stop.
    pub stop: SafeStop,
}

/// The rig's clock against the scenario's: a rig whose period differs from `step_s` by
/// more than `tolerance` (a fraction) for `trip_samples` samples in a row is stopped,
/// because the controller's model, estimator and horizon were built for `step_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodCheck {
    /// The largest relative difference, `|period - step_s| / step_s`.
    pub tolerance: f64,
    /// Consecutive samples beyond it before the stop.
    pub trip_samples: usize,
}

impl PeriodCheck {
    /// 10 % for 5 samples: a rig at twice or half the rate is stopped within 10 ms at
    /// 500 Hz, while a jitter of a tenth of a period passes.
    pub const DEFAULT: PeriodCheck = PeriodCheck {
        tolerance: 0.1,
        trip_samples: 5,
    };
}

/// Most samples the watchdog may wait.
pub const MAX_WATCHDOG_SAMPLES: usize = 1_000_000;

/// Sample times a rig holds its last command without an answer, by default: one lost
/// answer is ridden through, a silent link is ramped down within three samples.
pub const DEFAULT_HOLD_SAMPLES: usize = 2;

/// The ramp's length (s) when `ramp_s` is not given.
pub const DEFAULT_RAMP_S: f64 = 0.5;

/// How soon a silent rig (a pulled cable) is caught by default (s).
pub const DEFAULT_WATCHDOG_S: f64 = 0.020;

impl SafetyLimits {
    /// The watchdog in samples of `step_s`: `watchdog_samples`, else
    /// [`DEFAULT_WATCHDOG_S`] in whole samples, never fewer than `hold_samples + 1` (a
    /// rig may hold that many without it being silence).
    pub fn watchdog_samples_at(&self, step_s: f64) -> usize {
        self.watchdog_samples.unwrap_or_else(|| {
            // Less a part in a billion, so that 20 ms / 1 ms is 20 samples, not 21.
            let samples = (DEFAULT_WATCHDOG_S / step_s * (1.0 - 1e-9)).ceil();
            (samples as usize).max(self.hold_samples + 1)
        })
    }

    /// The limits in words, one per line, for `flexlink check` (`unit`: the input's).
    pub fn describe(&self, unit: &str, step_s: f64) -> Vec<String> {
        let mut lines = Vec::new();
        if let Some(l) = self.input_limit {
            lines.push(format!("command clipped to ±{l} {unit}"));
        }
        match self.theta_range {
            (None, None) => {}
            (lo, hi) => lines.push(format!(
                "hub angle within [{}, {}] rad",
                lo.map_or("-inf".into(), |v| v.to_string()),
                hi.map_or("inf".into(), |v| v.to_string())
            )),
        }
        if let Some(r) = self.rate_limit_rad_s {
            lines.push(format!("hub rate within ±{r} rad/s"));
        }
        if let Some(t) = self.tip_limit_m {
            lines.push(format!("tip deflection within ±{t} m"));
        }
        let w = self.watchdog_samples_at(step_s);
        lines.push(format!(
            "watchdog: {w} samples ({} ms) without a valid measurement stop the loop{}",
            w as f64 * step_s * 1e3,
            if self.watchdog_samples.is_none() {
                " (the default)"
            } else {
                ""
            }
        ));
        lines.push(format!(
            "the rig holds a command at most {} samples without an answer, then ramps it down",
            self.hold_samples
        ));
        lines.push(format!(
            "the rig's sample period within {} % of {} ms, or a stop after {} samples",
            self.period.tolerance * 100.0,
            step_s * 1e3,
            self.period.trip_samples
        ));
        lines.push(match self.stop {
            SafeStop::Ramp(r) => format!("stop: a ramp to 0 over {r} s"),
            SafeStop::Zero => "stop: 0 at once".to_string(),
        });
        lines
    }

    /// What applies without a `[safety]` table: no limits on the command or the state,
    /// the rig's clock checked, a stop that ramps.
    pub fn unlimited() -> SafetyLimits {
        SafetyLimits {
            input_limit: None,
            theta_range: (None, None),
            rate_limit_rad_s: None,
            tip_limit_m: None,
            watchdog_samples: None,
            hold_samples: DEFAULT_HOLD_SAMPLES,
            period: PeriodCheck::DEFAULT,
            stop: SafeStop::Ramp(DEFAULT_RAMP_S),
        }
    }
}

impl SafetySpec {
    /// The limits for a plant whose input is a voltage (`volts`) or a torque.
    pub(super) fn build(&self, volts: bool) -> Result<SafetyLimits, ScenarioError> {
        let input_limit = self.input_limit(volts)?;
        for (key, v) in [
            ("theta_min_rad", self.theta_min_rad),
            ("theta_max_rad", self.theta_max_rad),
        ] {
            if v.is_some_and(|x| !x.is_finite()) {
                return Err(invalid(format!("safety.{key}"), "must be finite"));
            }
        }
        if let (Some(lo), Some(hi)) = (self.theta_min_rad, self.theta_max_rad)
            && lo >= hi
        {
            return Err(invalid(
                "safety.theta_max_rad",
                format!("must exceed theta_min_rad = {lo}, got {hi}"),
            ));
        }
        self.check_counts()?;
        let stop = match (self.stop, self.ramp_s) {
            (StopSpec::Zero, Some(_)) => {
                return Err(invalid("safety.ramp_s", "applies to stop = \"ramp\" only"));
            }
            (StopSpec::Zero, None) => SafeStop::Zero,
            (StopSpec::Ramp, r) => SafeStop::Ramp(positive("ramp_s", r)?.unwrap_or(DEFAULT_RAMP_S)),
        };
        Ok(SafetyLimits {
            input_limit,
            theta_range: (self.theta_min_rad, self.theta_max_rad),
            rate_limit_rad_s: positive("rate_limit_rad_s", self.rate_limit_rad_s)?,
            tip_limit_m: positive("tip_limit_m", self.tip_limit_m)?,
            watchdog_samples: self.watchdog_samples,
            hold_samples: self.hold_samples.unwrap_or(DEFAULT_HOLD_SAMPLES),
            period: PeriodCheck {
                tolerance: self
                    .period_tolerance
                    .unwrap_or(PeriodCheck::DEFAULT.tolerance),
                trip_samples: self
                    .period_trip_samples
                    .unwrap_or(PeriodCheck::DEFAULT.trip_samples),
            },
            stop,
        })
    }

    /// The command clip: the torque's for a torque input, the voltage's for a motor.
    fn input_limit(&self, volts: bool) -> Result<Option<f64>, ScenarioError> {
        Ok(match (self.torque_limit_nm, self.voltage_limit_v, volts) {
            (Some(_), _, true) => {
                return Err(invalid(
                    "safety.torque_limit_nm",
                    "the plant takes a voltage (a dc-motor actuator): use voltage_limit_v",
                ));
            }
            (_, Some(_), false) => {
                return Err(invalid(
                    "safety.voltage_limit_v",
                    "the plant takes a torque: use torque_limit_nm",
                ));
            }
            (t, None, false) => positive("torque_limit_nm", t)?,
            (None, v, true) => positive("voltage_limit_v", v)?,
        })
    }

    /// The sample counts within 1..=[`MAX_WATCHDOG_SAMPLES`] and the period tolerance a
    /// fraction of the sample time.
    fn check_counts(&self) -> Result<(), ScenarioError> {
        for (key, v) in [
            ("watchdog_samples", self.watchdog_samples),
            ("hold_samples", self.hold_samples),
            ("period_trip_samples", self.period_trip_samples),
        ] {
            if let Some(n) = v
                && !(1..=MAX_WATCHDOG_SAMPLES).contains(&n)
            {
                return Err(invalid(
                    format!("safety.{key}"),
                    format!("must be in 1..={MAX_WATCHDOG_SAMPLES}, got {n}"),
                ));
            }
        }
        if let Some(t) = self.period_tolerance
            && !(t.is_finite() && t > 0.0 && t < 1.0)
        {
            return Err(invalid(
                "safety.period_tolerance",
                format!("must be a fraction in (0, 1) of step_s, got {t:?}"),
            ));
        }
        Ok(())
    }
}

/// Which limit a trip crossed: a `[safety]` fence, or the rig's clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// `theta_min_rad`: the hub angle below its range.
    ThetaMin,
    /// `theta_max_rad`: the hub angle above its range.
    ThetaMax,
    /// `rate_limit_rad_s`: the hub rate beyond its limit.
    RateLimit,
    /// `tip_limit_m`: the tip deflection beyond its limit.
    TipLimit,
    /// `sample_period`: the rig samples at another rate than the scenario's `step_s`
    /// (`period_tolerance`, `period_trip_samples`).
    SamplePeriod,
}

impl Limit {
    /// Every limit, in the order they are checked.
    pub const ALL: [Limit; 5] = [
        Limit::ThetaMin,
        Limit::ThetaMax,
        Limit::RateLimit,
        Limit::TipLimit,
        Limit::SamplePeriod,
    ];

    /// The key `safety.json`'s `limit_key` and the stop message spell.
    pub const fn key(self) -> &'static str {
        match self {
            Limit::ThetaMin => "theta_min_rad",
            Limit::ThetaMax => "theta_max_rad",
            Limit::RateLimit => "rate_limit_rad_s",
            Limit::TipLimit => "tip_limit_m",
            Limit::SamplePeriod => "sample_period",
        }
    }
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// A limit crossed: which, when, by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct Trip {
    /// The limit crossed.
    pub reason: Limit,
    /// The value that crossed it.
    pub value: f64,
    /// The limit.
    pub limit: f64,
}

impl SafetyLimits {
    /// The first limit the estimate `x` (the model's layout) crosses, if any; `None`
    /// for an `x` that is not a full state of `model`.
    pub fn check(&self, x: &[f64], model: &crate::model::FlexibleLink) -> Option<Trip> {
        if x.len() != model.n_states() {
            return None;
        }
        if let Some(trip) = self.check_angle(x[0]) {
            return Some(trip);
        }
        self.check_rates_and_tip(x, model)
    }

    /// The hub-angle fence on a measured angle (an encoder's reading, when nothing
    /// estimates the state: `flexlink rig --play`).
    pub fn check_angle(&self, theta: f64) -> Option<Trip> {
        if let Some(lo) = self.theta_range.0
            && theta < lo
        {
            return Some(Trip {
                reason: Limit::ThetaMin,
                value: theta,
                limit: lo,
            });
        }
        if let Some(hi) = self.theta_range.1
            && theta > hi
        {
            return Some(Trip {
                reason: Limit::ThetaMax,
                value: theta,
                limit: hi,
            });
        }
        None
    }

    fn check_rates_and_tip(&self, x: &[f64], model: &crate::model::FlexibleLink) -> Option<Trip> {
        let rate = x[model.n_coords()];
        if let Some(r) = self.rate_limit_rad_s
            && rate.abs() > r
        {
            return Some(Trip {
                reason: Limit::RateLimit,
                value: rate,
                limit: r,
            });
        }
        let tip = model.tip_deflection(x);
        if let Some(t) = self.tip_limit_m
            && tip.abs() > t
        {
            return Some(Trip {
                reason: Limit::TipLimit,
                value: tip,
                limit: t,
            });
        }
        None
    }

    /// `u` clipped to the input limit.
    pub fn clip(&self, u: f64) -> f64 {
        match self.input_limit {
            Some(l) => u.clamp(-l, l),
            None => u,
        }
    }
}
/// `v` when it is absent or positive and finite; else the error naming `safety.<key>`.
fn positive(key: &str, v: Option<f64>) -> Result<Option<f64>, ScenarioError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(invalid(
            format!("safety.{key}"),
            format!("must be positive and finite, got {x:?}"),
        )),
        other => Ok(other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every fence a trip can name is a key the `[safety]` table takes and the scenario
    /// guide documents; the rig's clock is documented in `safety.json`'s terms.
    #[test]
    fn every_limit_key_is_a_safety_key_and_documented() {
        let guide = include_str!("../../../../docs/scenario.md");
        for limit in Limit::ALL {
            let key = limit.key();
            if limit != Limit::SamplePeriod {
                let spec: Result<SafetySpec, _> = toml::from_str(&format!("{key} = 1.0"));
                assert!(spec.is_ok(), "[safety] refuses {key}: {spec:?}");
            }
            assert!(
                guide.contains(&format!("`{key}`")),
                "docs/scenario.md misses {key}"
            );
        }
    }
}
