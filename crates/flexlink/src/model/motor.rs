//! A DC motor behind a gearbox, driven by a voltage amplifier (Quanser's SRV02 model):
//!
//! ```text
//! I   = (V - K_g k_m theta_dot) / R_m                 armature current
//! tau = eta_g K_g eta_m k_t I                          torque at the hub
//!     = k_u V - b_emf theta_dot,  k_u = eta_g K_g eta_m k_t / R_m,  b_emf = k_u K_g k_m
//! ```
//!
//! The armature inductance is neglected (its time constant, about 0.1 ms on the SRV02,
//! is ten times below a 1 ms sample). The rotor's inertia, reflected through the gear
//! (`K_g^2 J_m`), adds to the hub inertia.

use serde::Serialize;

use super::{ActuatorModel, ModelError, blame, invalid, require_non_negative, require_positive};

/// The motor's parameters, named as the scenario's `[actuator]` keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DcMotor {
    /// Armature resistance `R_m` (ohm).
    pub resistance_ohm: f64,
    /// Torque constant `k_t` (N m/A).
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant `k_m` (V s/rad).
    pub back_emf_v_s_per_rad: f64,
    /// Gear ratio `K_g` (motor turns per hub turn).
    pub gear_ratio: f64,
    /// Gearbox efficiency `eta_g`, in (0, 1].
    pub gear_efficiency: f64,
    /// Motor efficiency `eta_m`, in (0, 1].
    pub motor_efficiency: f64,
    /// Rotor inertia `J_m` (kg m^2), reflected into the hub as `K_g^2 J_m`.
    pub rotor_inertia_kg_m2: f64,
    /// Largest voltage the amplifier gives (V).
    pub voltage_limit_v: f64,
    /// The amplifier's dead zone (V): commands within `±dead_zone_v` move nothing, larger
    /// ones lose it, `sign(V) max(|V| - d, 0)` (0: none).
    pub dead_zone_v: f64,
}

/// Where the electrical power goes at one instant (W): `electrical = mechanical +
/// copper + gear` holds to rounding when `k_t = k_m` (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerBalance {
    /// `V I`, the power the amplifier delivers.
    pub electrical_w: f64,
    /// `tau theta_dot`, the power delivered to the hub.
    pub mechanical_w: f64,
    /// `I^2 R_m`, dissipated in the armature.
    pub copper_w: f64,
    /// `(1 - eta_g eta_m) k_t I K_g theta_dot`, lost in the motor and the gearbox.
    pub gear_w: f64,
}

impl DcMotor {
    /// Quanser's SRV02 in the high-gear configuration (SRV02 User Manual, Table 2):
    /// `R_m = 2.6 ohm`, `k_t = k_m = 7.68e-3`, `K_g = 70`, `eta_g = 0.90`, `eta_m = 0.69`,
    /// ±10 V. Its `J_eq = 2.08e-3 kg m^2` already holds the reflected rotor, so
    /// `rotor_inertia_kg_m2` is 0 here.
    pub const SRV02_HIGH_GEAR: DcMotor = DcMotor {
        resistance_ohm: 2.6,
        torque_constant_nm_per_a: 7.68e-3,
        back_emf_v_s_per_rad: 7.68e-3,
        gear_ratio: 70.0,
        gear_efficiency: 0.90,
        motor_efficiency: 0.69,
        rotor_inertia_kg_m2: 0.0,
        voltage_limit_v: 10.0,
        dead_zone_v: 0.0,
    };

    /// Check every parameter; the error names the `[actuator]` key.
    pub fn validate(&self) -> Result<(), ModelError> {
        for (key, v) in [
            ("resistance_ohm", self.resistance_ohm),
            ("torque_constant_nm_per_a", self.torque_constant_nm_per_a),
            ("back_emf_v_s_per_rad", self.back_emf_v_s_per_rad),
            ("gear_ratio", self.gear_ratio),
            ("voltage_limit_v", self.voltage_limit_v),
        ] {
            require_positive(key, v)?;
        }
        for (key, v) in [
            ("gear_efficiency", self.gear_efficiency),
            ("motor_efficiency", self.motor_efficiency),
        ] {
            require_positive(key, v)?;
            if v > 1.0 {
                return Err(invalid(key, format!("an efficiency is at most 1, got {v}")));
            }
        }
        require_non_negative("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2)?;
        require_non_negative("dead_zone_v", self.dead_zone_v)?;
        self.validate_products()?;
        if self.dead_zone_v >= self.voltage_limit_v {
            return Err(invalid(
                "dead_zone_v",
                format!(
                    "must be below voltage_limit_v ({}), or no command would move the arm",
                    self.voltage_limit_v
                ),
            ));
        }
        Ok(())
    }

    /// Each key is in range; their products (the torque per volt, the back-EMF damping,
    /// the reflected inertia) must be too: a finite, positive number, or the key whose
    /// magnitude broke it is named.
    fn validate_products(&self) -> Result<(), ModelError> {
        let (eg, kg, em) = (self.gear_efficiency, self.gear_ratio, self.motor_efficiency);
        let (kt, km, r) = (
            self.torque_constant_nm_per_a,
            self.back_emf_v_s_per_rad,
            self.resistance_ohm,
        );
        let drive = [
            ("gear_efficiency", eg, 1.0),
            ("gear_ratio", kg, 1.0),
            ("motor_efficiency", em, 1.0),
            ("torque_constant_nm_per_a", kt, 1.0),
            ("resistance_ohm", r, -1.0),
        ];
        let mut emf = drive.to_vec();
        emf.push(("back_emf_v_s_per_rad", km, 1.0));
        emf[1].2 = 2.0; // K_g twice: once in k_u, once in the back-EMF.
        let m = self.actuator_model();
        for (what, value, factors) in [
            ("hub torque per volt", m.torque_per_input, &drive[..]),
            ("back-EMF damping at the hub", m.back_emf_damping, &emf[..]),
        ] {
            if !(value.is_finite() && value > 0.0) {
                let (key, v) = blame(factors);
                return Err(invalid(
                    key,
                    format!(
                        "{v:e} makes the motor's {what} {value:e}: the product of the \
                         [actuator] keys must be a finite, positive number"
                    ),
                ));
            }
        }
        let reflected = self.reflected_inertia();
        if !reflected.is_finite() {
            let (key, v) = blame(&[
                ("gear_ratio", kg, 2.0),
                ("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2, 1.0),
            ]);
            return Err(invalid(
                key,
                format!("{v:e} makes the reflected rotor inertia K_g^2 J_m {reflected:e} kg m^2"),
            ));
        }
        Ok(())
    }

    /// Hub torque per volt at stall, `k_u = eta_g K_g eta_m k_t / R_m` (N m/V).
    pub fn torque_per_volt(&self) -> f64 {
        self.gear_efficiency
            * self.gear_ratio
            * self.motor_efficiency
            * self.torque_constant_nm_per_a
            / self.resistance_ohm
    }

    /// The input channel this motor gives the link.
    pub fn actuator_model(&self) -> ActuatorModel {
        let k_u = self.torque_per_volt();
        ActuatorModel {
            torque_per_input: k_u,
            back_emf_damping: k_u * self.gear_ratio * self.back_emf_v_s_per_rad,
            unit: "V",
            dead_zone: self.dead_zone_v,
        }
    }

    /// The rotor's inertia seen at the hub, `K_g^2 J_m` (kg m^2).
    pub fn reflected_inertia(&self) -> f64 {
        if self.rotor_inertia_kg_m2 == 0.0 {
            return 0.0; // none, whatever the gear (not inf * 0)
        }
        self.gear_ratio * self.gear_ratio * self.rotor_inertia_kg_m2
    }

    /// Armature current at voltage `v` and hub rate `theta_dot` (A).
    pub fn current_a(&self, v: f64, theta_dot: f64) -> f64 {
        (v - self.gear_ratio * self.back_emf_v_s_per_rad * theta_dot) / self.resistance_ohm
    }

    /// Torque at the hub (N m), from the current.
    pub fn hub_torque_nm(&self, v: f64, theta_dot: f64) -> f64 {
        self.gear_efficiency
            * self.gear_ratio
            * self.motor_efficiency
            * self.torque_constant_nm_per_a
            * self.current_a(v, theta_dot)
    }

    /// Where the power goes at voltage `v` and hub rate `theta_dot`.
    pub fn power_balance(&self, v: f64, theta_dot: f64) -> PowerBalance {
        let i = self.current_a(v, theta_dot);
        let shaft = self.torque_constant_nm_per_a * i * self.gear_ratio * theta_dot;
        PowerBalance {
            electrical_w: v * i,
            mechanical_w: self.hub_torque_nm(v, theta_dot) * theta_dot,
            copper_w: i * i * self.resistance_ohm,
            gear_w: (1.0 - self.gear_efficiency * self.motor_efficiency) * shaft,
        }
    }
}
