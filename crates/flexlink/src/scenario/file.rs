//! The top level of a scenario file: its keys (`name`, `duration_s`, `step_s`,
//! `divergence_bound`, `initial_state`) and one field per table.

use serde::Deserialize;

use super::actuator::ActuatorSpec;
use super::ampc::AmpcSpec;
use super::controller::ControllerSpec;
use super::disturbance::DisturbanceSpec;
use super::error::{ScenarioError, finite, invalid};
use super::estimator::EstimatorSpec;
use super::ism::IsmSpec;
use super::plant::PlantSpec;
use super::reference::ReferenceSpec;
use super::safety::SafetySpec;
use super::sensors::SensorsSpec;
use super::{MAX_DURATION_S, MAX_STEP_S};
use crate::sim::{DEFAULT_DIVERGENCE_BOUND, SimError, SimSettings};

fn default_duration() -> f64 {
    10.0
}

fn default_step() -> f64 {
    0.001
}

/// A scenario file as parsed, before validation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioFile {
    pub(super) name: Option<String>,
    #[serde(default = "default_duration")]
    pub(super) duration_s: f64,
    #[serde(default = "default_step")]
    pub(super) step_s: f64,
    pub(super) divergence_bound: Option<f64>,
    pub(super) initial_state: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) plant: PlantSpec,
    pub(super) model: Option<PlantSpec>,
    #[serde(default)]
    pub(super) reference: ReferenceSpec,
    pub(super) ampc: Option<AmpcSpec>,
    pub(super) controller: Option<ControllerSpec>,
    pub(super) actuator: Option<ActuatorSpec>,
    pub(super) ism: Option<IsmSpec>,
    pub(super) estimator: Option<EstimatorSpec>,
    pub(super) sensors: Option<SensorsSpec>,
    pub(super) safety: Option<SafetySpec>,
    #[serde(default)]
    pub(super) disturbance: Vec<DisturbanceSpec>,
}

/// Longest scenario name (it titles figures and reports).
pub(super) const MAX_NAME_CHARS: usize = 200;

impl ScenarioFile {
    /// Whether `[estimator]` lists keys to adapt.
    pub(super) fn adapts(&self) -> bool {
        self.estimator.as_ref().is_some_and(|e| e.adapts())
    }

    /// `name`: at most [`MAX_NAME_CHARS`] characters, none of them a control character.
    pub(super) fn checked_name(&self) -> Result<String, ScenarioError> {
        let name = self.name.clone().unwrap_or_else(|| "unnamed".to_string());
        if let Some(c) = name.chars().find(|c| c.is_control()) {
            return Err(invalid(
                "name",
                format!("contains the control character {:?}", c),
            ));
        }
        if name.chars().count() > MAX_NAME_CHARS {
            return Err(invalid(
                "name",
                format!("longer than {MAX_NAME_CHARS} characters"),
            ));
        }
        Ok(name)
    }

    /// `step_s`, `duration_s` and `divergence_bound`, in range.
    pub(super) fn settings(&self) -> Result<SimSettings, ScenarioError> {
        let step_s = finite("step_s", self.step_s)?;
        if step_s <= 0.0 || step_s > MAX_STEP_S {
            return Err(invalid(
                "step_s",
                format!("must be in (0, {MAX_STEP_S}] s, got {step_s:?}"),
            ));
        }
        let duration_s = finite("duration_s", self.duration_s)?;
        if duration_s < step_s || duration_s > MAX_DURATION_S {
            return Err(invalid(
                "duration_s",
                format!("must be in [step_s, {MAX_DURATION_S}] s, got {duration_s:?}"),
            ));
        }
        let divergence_bound = self.divergence_bound.unwrap_or(DEFAULT_DIVERGENCE_BOUND);
        if !(divergence_bound.is_finite() && divergence_bound > 0.0) {
            return Err(invalid("divergence_bound", "must be positive and finite"));
        }
        let settings = SimSettings {
            step_s,
            duration_s,
            divergence_bound,
        };
        // What is left to check is the step count (MAX_STEPS), a rule of the simulator.
        settings.validate().map_err(|e| match e {
            SimError::InvalidSettings { reason } => invalid("duration_s", reason),
            other => invalid("duration_s", other.to_string()),
        })?;
        Ok(settings)
    }

    /// `initial_state` for a plant of `n` states, each entry finite and within `bound`
    /// (the run would stop at `t = 0` otherwise); at rest when not given.
    pub(super) fn checked_initial_state(
        &self,
        n: usize,
        bound: f64,
    ) -> Result<Vec<f64>, ScenarioError> {
        let Some(x) = &self.initial_state else {
            return Ok(vec![0.0; n]);
        };
        if x.len() != n {
            return Err(invalid(
                "initial_state",
                format!(
                    "expected {n} entries for the plant's state, got {}",
                    x.len()
                ),
            ));
        }
        for (i, v) in x.iter().enumerate() {
            let field = format!("initial_state[{i}]");
            if finite(&field, *v)?.abs() > bound {
                return Err(invalid(
                    field,
                    format!(
                        "|{v:?}| exceeds divergence_bound = {bound:?}: \
                         the run would stop at t = 0"
                    ),
                ));
            }
        }
        Ok(x.clone())
    }
}
