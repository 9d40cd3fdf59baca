//! The `[actuator]` table.

use serde::Deserialize;

use super::error::{ScenarioError, invalid};

/// The `[actuator]` table: what the motor can give, whatever the controller asks.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ActuatorSpec {
    pub(super) torque_limit_nm: Option<f64>,
}

/// `actuator.torque_limit_nm` (N m), positive and finite, if given.
pub(super) fn torque_limit(spec: Option<&ActuatorSpec>) -> Result<Option<f64>, ScenarioError> {
    match spec.and_then(|a| a.torque_limit_nm) {
        None => Ok(None),
        Some(l) if l.is_finite() && l > 0.0 => Ok(Some(l)),
        Some(l) => Err(invalid(
            "actuator.torque_limit_nm",
            format!("must be positive and finite, got {l:?}"),
        )),
    }
}
