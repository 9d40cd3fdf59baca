//! The `[reference]` table: the setpoints of the two predicted outputs.

use serde::Deserialize;

use super::error::{ScenarioError, finite, invalid};
use crate::control::{MAX_REFERENCE_STEPS, ReferenceStep};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct ReferenceSpec {
    pub(super) theta_rad: f64,
    pub(super) q: f64,
    steps: Vec<StepSpec>,
}

/// One entry of `steps`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepSpec {
    t_s: f64,
    theta_rad: f64,
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec {
            theta_rad: std::f64::consts::FRAC_PI_2,
            q: 0.0,
            steps: Vec::new(),
        }
    }
}

impl ReferenceSpec {
    /// `[theta_rad, q]`, each finite.
    pub(super) fn build(&self) -> Result<[f64; 2], ScenarioError> {
        Ok([
            finite("reference.theta_rad", self.theta_rad)?,
            finite("reference.q", self.q)?,
        ])
    }

    /// `steps`: at most [`MAX_REFERENCE_STEPS`], each after the start, after the one
    /// before it and before the run's end at `duration_s`, with a finite setpoint.
    pub(super) fn steps(&self, duration_s: f64) -> Result<Vec<ReferenceStep>, ScenarioError> {
        if self.steps.len() > MAX_REFERENCE_STEPS {
            return Err(invalid(
                "reference.steps",
                format!("{} steps: at most {MAX_REFERENCE_STEPS}", self.steps.len()),
            ));
        }
        let mut out: Vec<ReferenceStep> = Vec::with_capacity(self.steps.len());
        for (i, s) in self.steps.iter().enumerate() {
            let field = |k: &str| format!("reference.steps[{i}].{k}");
            let after = out.last().map_or(0.0, |p| p.t_s);
            if !(s.t_s.is_finite() && s.t_s > after && s.t_s < duration_s) {
                let what = if i == 0 {
                    "the start"
                } else {
                    "the step before"
                };
                return Err(invalid(
                    field("t_s"),
                    format!(
                        "must be after {what} ({after} s) and before the run's end \
                         ({duration_s} s), got {}",
                        s.t_s
                    ),
                ));
            }
            out.push(ReferenceStep {
                t_s: s.t_s,
                theta_rad: finite(&field("theta_rad"), s.theta_rad)?,
            });
        }
        Ok(out)
    }
}
