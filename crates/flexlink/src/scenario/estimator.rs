//! The `[estimator]` table: how the controller turns the rig's channels into a state.
//! Without `[sensors]`, it reads the encoder + tip pair its own `theta_noise_rad`,
//! `tip_noise_m` and `seed` describe (the table's meaning before `[sensors]` existed).

use serde::Deserialize;

use super::error::{ScenarioError, control_error, invalid};
use crate::control::{DEFAULT_TORQUE_NOISE_NM, EstimatorConfig, EstimatorKind};
use crate::model::FlexibleLink;
use crate::sensors::SensorConfig;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum KindSpec {
    /// The extended Kalman filter.
    Ekf,
    /// Filtered differentiation of the measured angle and deflection.
    Differentiator,
    /// The measurement is the full state.
    FullState,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EstimatorSpec {
    pub(super) kind: KindSpec,
    theta_noise_rad: Option<f64>,
    tip_noise_m: Option<f64>,
    torque_noise_nm: Option<f64>,
    seed: Option<u64>,
    cutoff_hz: Option<f64>,
    damping: Option<f64>,
    pub(super) adapt: Option<Vec<String>>,
    pub(super) adapt_noise: Option<toml::Table>,
    pub(super) adapt_bounds: Option<toml::Table>,
    pub(super) adapt_std: Option<toml::Table>,
    pub(super) adapt_freeze: Option<f64>,
    pub(super) adapt_reset_s: Option<Vec<f64>>,
}

impl EstimatorSpec {
    /// Only the EKF adapts keys, and the adaptation's tables need keys to apply to (a
    /// guard rail without keys is a mistake, not a no-op).
    pub(super) fn check_adapt(&self) -> Result<(), ScenarioError> {
        if self.adapt.is_some() && self.kind != KindSpec::Ekf {
            return Err(invalid("estimator.adapt", "applies to kind = \"ekf\" only"));
        }
        if !self.adapts() {
            let stray = [
                ("adapt_noise", self.adapt_noise.is_some()),
                ("adapt_bounds", self.adapt_bounds.is_some()),
                ("adapt_std", self.adapt_std.is_some()),
                ("adapt_freeze", self.adapt_freeze.is_some()),
                ("adapt_reset_s", self.adapt_reset_s.is_some()),
            ];
            if let Some((name, _)) = stray.into_iter().find(|(_, given)| *given) {
                return Err(invalid(
                    format!("estimator.{name}"),
                    "applies to adapted keys, and `estimator.adapt` lists none",
                ));
            }
        }
        Ok(())
    }

    /// Whether the table lists keys to adapt.
    pub(super) fn adapts(&self) -> bool {
        self.adapt.as_ref().is_some_and(|a| !a.is_empty())
    }

    /// The estimator on the controller's `model`, reading `sensors` (or, without them,
    /// the encoder + tip pair of this table), at the sample time `step_s`, validated.
    /// `None`: the full state is measured.
    pub(super) fn build(
        &self,
        sensors: Option<&SensorConfig>,
        model: &FlexibleLink,
        step_s: f64,
    ) -> Result<Option<EstimatorConfig>, ScenarioError> {
        let refuse =
            |key: &str, why: &str| Err(invalid(format!("estimator.{key}"), why.to_string()));
        let kind = match self.kind {
            KindSpec::Ekf => {
                for (key, v) in [("cutoff_hz", self.cutoff_hz), ("damping", self.damping)] {
                    if v.is_some() {
                        return refuse(key, "applies to kind = \"differentiator\" only");
                    }
                }
                EstimatorKind::Ekf {
                    torque_noise_nm: self.torque_noise_nm.unwrap_or(DEFAULT_TORQUE_NOISE_NM),
                }
            }
            KindSpec::Differentiator => {
                if self.torque_noise_nm.is_some() {
                    return refuse("torque_noise_nm", "applies to kind = \"ekf\" only");
                }
                EstimatorKind::Differentiator {
                    cutoff_hz: self.cutoff_hz.unwrap_or(50.0),
                    damping: self.damping.unwrap_or(0.9),
                }
            }
            KindSpec::FullState => {
                if sensors.is_some() {
                    return Err(invalid(
                        "estimator.kind",
                        "\"full-state\" means the full state is measured, but [sensors] \
                         lists the rig's channels: choose \"ekf\" or \"differentiator\"",
                    ));
                }
                return Ok(None);
            }
        };
        let sensors = self.channels(sensors)?;
        let cfg = EstimatorConfig {
            kind,
            sensors,
            sample_time_s: step_s,
            adapt: Vec::new(),
            adapt_reset_s: Vec::new(),
        };
        cfg.validate(model)
            .map_err(|e| control_error("estimator", e))?;
        Ok(Some(cfg))
    }

    /// The channels the estimator reads: the declared `[sensors]`, or without them this
    /// table's simulated encoder + tip pair (whose keys `[sensors]` replaces).
    fn channels(&self, sensors: Option<&SensorConfig>) -> Result<SensorConfig, ScenarioError> {
        let refuse =
            |key: &str, why: &str| Err(invalid(format!("estimator.{key}"), why.to_string()));
        Ok(match sensors {
            Some(s) => {
                for (key, given) in [
                    ("theta_noise_rad", self.theta_noise_rad.is_some()),
                    ("tip_noise_m", self.tip_noise_m.is_some()),
                    ("seed", self.seed.is_some()),
                ] {
                    if given {
                        return refuse(
                            key,
                            "describes the simulated sensors, which [sensors] now lists: set \
                             the noise in [sensors.<channel>] and the seed in [sensors]",
                        );
                    }
                }
                s.clone()
            }
            None => {
                let theta = self.theta_noise_rad.unwrap_or(1e-4);
                let tip = self.tip_noise_m.unwrap_or(1e-3);
                for (key, v) in [("theta_noise_rad", theta), ("tip_noise_m", tip)] {
                    if !(v.is_finite() && v > 0.0) {
                        return refuse(
                            key,
                            &format!("must be a positive finite number, got {v:?}"),
                        );
                    }
                }
                SensorConfig::encoder_and_tip(theta, tip, self.seed.unwrap_or(0))
            }
        })
    }
}
