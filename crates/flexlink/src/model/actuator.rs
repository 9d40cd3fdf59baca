//! What the plant's input is: a torque at the hub, or the voltage of a DC motor whose
//! torque, seen at the hub, is `k_u V - b_emf theta_dot` (see [`super::DcMotor`]).

use serde::Serialize;

use super::{ModelError, require_non_negative, require_positive};

/// The input channel of a [`super::FlexibleLink`]: torque per unit input and the
/// back-EMF damping the input brings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ActuatorModel {
    /// Hub torque per unit of input, `k_u` (1 for a torque; N m/V for a motor).
    pub torque_per_input: f64,
    /// Damping of the back-EMF at the hub, `b_emf` (N m s/rad; 0 for a torque).
    pub back_emf_damping: f64,
    /// The input's unit, `"N m"` or `"V"`.
    pub unit: &'static str,
    /// Dead zone of the input (its unit; 0: none): the plant feels
    /// `sign(u) max(|u| - dead_zone, 0)`.
    pub dead_zone: f64,
}

impl ActuatorModel {
    /// The input is the hub torque itself (the paper's).
    pub const TORQUE: ActuatorModel = ActuatorModel {
        torque_per_input: 1.0,
        back_emf_damping: 0.0,
        unit: "N m",
        dead_zone: 0.0,
    };

    /// The input the plant feels once through the dead zone.
    #[inline]
    pub fn effective_input(&self, u: f64) -> f64 {
        if self.dead_zone > 0.0 {
            u.signum() * (u.abs() - self.dead_zone).max(0.0)
        } else {
            u
        }
    }

    /// Whether the input is a voltage.
    pub fn is_voltage(&self) -> bool {
        self.unit == "V"
    }

    /// The trajectory column of the applied input in its unit: `u_v` or `u_nm`.
    pub fn input_column(&self) -> &'static str {
        if self.is_voltage() { "u_v" } else { "u_nm" }
    }

    pub(super) fn validate(&self) -> Result<(), ModelError> {
        require_positive("actuator.torque_per_input", self.torque_per_input)?;
        require_non_negative("actuator.back_emf_damping", self.back_emf_damping)?;
        require_non_negative("actuator.dead_zone", self.dead_zone)
    }
}
