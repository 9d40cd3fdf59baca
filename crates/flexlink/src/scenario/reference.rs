//! The `[reference]` table: the setpoints of the two predicted outputs.

use serde::Deserialize;

use super::error::{ScenarioError, finite};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct ReferenceSpec {
    pub(super) theta_rad: f64,
    pub(super) q: f64,
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec {
            theta_rad: std::f64::consts::FRAC_PI_2,
            q: 0.0,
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
}
