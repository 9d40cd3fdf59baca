//! The `[estimator]` table: the EKF on simulated sensors.

use serde::Deserialize;

use super::error::{ScenarioError, control_error};
use crate::control::EstimatorConfig;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum EstimatorKind {
    /// The extended Kalman filter.
    Ekf,
}

fn default_theta_noise() -> f64 {
    1e-4
}

fn default_tip_noise() -> f64 {
    1e-3
}

fn default_torque_noise() -> f64 {
    0.1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EstimatorSpec {
    #[allow(dead_code)] // one kind for now; the key is required so files stay explicit
    pub(super) kind: EstimatorKind,
    #[serde(default = "default_theta_noise")]
    pub(super) theta_noise_rad: f64,
    #[serde(default = "default_tip_noise")]
    pub(super) tip_noise_m: f64,
    #[serde(default = "default_torque_noise")]
    pub(super) torque_noise_nm: f64,
    #[serde(default)]
    pub(super) seed: u64,
}

impl EstimatorSpec {
    /// The filter's configuration at the sample time `step_s`, validated.
    pub(super) fn build(&self, step_s: f64) -> Result<EstimatorConfig, ScenarioError> {
        let cfg = EstimatorConfig {
            theta_noise_rad: self.theta_noise_rad,
            tip_noise_m: self.tip_noise_m,
            torque_noise_nm: self.torque_noise_nm,
            seed: self.seed,
            sample_time_s: step_s,
        };
        cfg.validate().map_err(|e| control_error("estimator", e))?;
        Ok(cfg)
    }
}
