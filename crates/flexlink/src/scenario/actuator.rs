//! The `[actuator]` table: what drives the hub. `kind = "torque"` (the paper's; an
//! optional `torque_limit_nm`) or `kind = "dc-motor"` (a voltage-driven motor behind a
//! gear, its keys defaulting to Quanser's SRV02 in high gear).

use serde::Deserialize;

use super::error::{ScenarioError, invalid, model_error};
use crate::model::{DcMotor, FlexibleLink};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
enum KindSpec {
    #[default]
    Torque,
    DcMotor,
}

/// The `[actuator]` table as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ActuatorSpec {
    #[serde(default)]
    kind: KindSpec,
    torque_limit_nm: Option<f64>,
    resistance_ohm: Option<f64>,
    torque_constant_nm_per_a: Option<f64>,
    back_emf_v_s_per_rad: Option<f64>,
    gear_ratio: Option<f64>,
    gear_efficiency: Option<f64>,
    motor_efficiency: Option<f64>,
    rotor_inertia_kg_m2: Option<f64>,
    voltage_limit_v: Option<f64>,
    dead_zone_v: Option<f64>,
}

/// What the table resolves to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Actuator {
    /// A torque at the hub, optionally limited (N m).
    Torque(Option<f64>),
    /// A DC motor driven in volts.
    DcMotor(DcMotor),
}

impl ActuatorSpec {
    pub(super) fn build(spec: Option<&ActuatorSpec>) -> Result<Actuator, ScenarioError> {
        let Some(a) = spec else {
            return Ok(Actuator::Torque(None));
        };
        match a.kind {
            KindSpec::Torque => {
                for (key, given) in a.motor_keys() {
                    if given {
                        return Err(invalid(
                            format!("actuator.{key}"),
                            "is a key of kind = \"dc-motor\"; this actuator is a torque",
                        ));
                    }
                }
                match a.torque_limit_nm {
                    None => Ok(Actuator::Torque(None)),
                    Some(l) if l.is_finite() && l > 0.0 => Ok(Actuator::Torque(Some(l))),
                    Some(l) => Err(invalid(
                        "actuator.torque_limit_nm",
                        format!("must be positive and finite, got {l:?}"),
                    )),
                }
            }
            KindSpec::DcMotor => {
                if a.torque_limit_nm.is_some() {
                    return Err(invalid(
                        "actuator.torque_limit_nm",
                        "a dc-motor is limited in volts: use voltage_limit_v",
                    ));
                }
                let d = DcMotor::SRV02_HIGH_GEAR;
                let m = DcMotor {
                    resistance_ohm: a.resistance_ohm.unwrap_or(d.resistance_ohm),
                    torque_constant_nm_per_a: a
                        .torque_constant_nm_per_a
                        .unwrap_or(d.torque_constant_nm_per_a),
                    back_emf_v_s_per_rad: a.back_emf_v_s_per_rad.unwrap_or(d.back_emf_v_s_per_rad),
                    gear_ratio: a.gear_ratio.unwrap_or(d.gear_ratio),
                    gear_efficiency: a.gear_efficiency.unwrap_or(d.gear_efficiency),
                    motor_efficiency: a.motor_efficiency.unwrap_or(d.motor_efficiency),
                    rotor_inertia_kg_m2: a.rotor_inertia_kg_m2.unwrap_or(d.rotor_inertia_kg_m2),
                    voltage_limit_v: a.voltage_limit_v.unwrap_or(d.voltage_limit_v),
                    dead_zone_v: a.dead_zone_v.unwrap_or(d.dead_zone_v),
                };
                m.validate().map_err(|e| model_error("actuator", e))?;
                Ok(Actuator::DcMotor(m))
            }
        }
    }

    fn motor_keys(&self) -> [(&'static str, bool); 9] {
        [
            ("resistance_ohm", self.resistance_ohm.is_some()),
            (
                "torque_constant_nm_per_a",
                self.torque_constant_nm_per_a.is_some(),
            ),
            ("back_emf_v_s_per_rad", self.back_emf_v_s_per_rad.is_some()),
            ("gear_ratio", self.gear_ratio.is_some()),
            ("gear_efficiency", self.gear_efficiency.is_some()),
            ("motor_efficiency", self.motor_efficiency.is_some()),
            ("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2.is_some()),
            ("voltage_limit_v", self.voltage_limit_v.is_some()),
            ("dead_zone_v", self.dead_zone_v.is_some()),
        ]
    }
}

impl Actuator {
    /// The limit on the plant's input, in its unit (N m or V).
    pub(super) fn input_limit(&self) -> Option<f64> {
        match self {
            Actuator::Torque(limit) => *limit,
            Actuator::DcMotor(m) => Some(m.voltage_limit_v),
        }
    }

    /// `link` driven by this actuator: a motor's reflected rotor joins the hub inertia
    /// and its voltage becomes the input. The amplifier's dead zone is the plant's
    /// (`table = "plant"`) only: the controller's model does not carry it, since an MPC
    /// linearized inside a dead zone would see no input gain at rest.
    pub(super) fn drive(
        &self,
        link: FlexibleLink,
        table: &str,
    ) -> Result<FlexibleLink, ScenarioError> {
        match self {
            Actuator::Torque(_) => Ok(link),
            Actuator::DcMotor(m) => {
                let mut c = link.coefficients().clone();
                c.rigid_inertia += m.reflected_inertia();
                c.actuator = m.actuator_model();
                if table != "plant" {
                    c.actuator.dead_zone = 0.0;
                }
                FlexibleLink::new(c).map_err(|e| model_error(table, e))
            }
        }
    }
}
