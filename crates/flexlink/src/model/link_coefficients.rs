//! A flexible link's coefficients before validation: each assumed mode's, the tip
//! payload's, the hub's (the paper's appendix preset is `beam.rs`'s, beside its mode shape).

use serde::Serialize;

use super::{ActuatorModel, MAX_MODES};

/// Coefficients of one assumed mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeCoefficients {
    /// Rigid/flexible coupling `c_i = rhoA ∫ r phi_i dr` (kg m).
    pub coupling: f64,
    /// Modal mass `m_i = rhoA ∫ phi_i^2 dr` (kg).
    pub modal_mass: f64,
    /// Modal stiffness `k_i = EI ∫ phi_i''^2 dr` (N/m).
    pub stiffness: f64,
    /// Modal damping ratio `xi_i` (dimensionless).
    pub damping_ratio: f64,
    /// Mode shape at the tip, `phi_i(L)`, for the tip deflection `w(L) = sum phi_i(L) q_i`.
    pub tip_shape: f64,
    /// Slope of the mode shape at the tip, `phi_i'(L)` (1/m), for a payload's rotation.
    pub tip_slope: f64,
    /// Curvature of the mode shape at the hub, `phi_i''(0)` (1/m^2): a strain gauge at
    /// the link's base reads `(thickness / 2) sum phi_i''(0) q_i`.
    pub base_curvature: f64,
}

impl ModeCoefficients {
    /// Natural frequency of the clamped mode, `sqrt(k_i / m_i)` (rad/s).
    pub fn natural_frequency_rad_s(&self) -> f64 {
        (self.stiffness / self.modal_mass).sqrt()
    }

    /// Viscous modal damping `2 xi_i m_i omega_i` (N s/m).
    pub fn damping_coefficient(&self) -> f64 {
        2.0 * self.damping_ratio * self.modal_mass * self.natural_frequency_rad_s()
    }
}

/// A rigid body at the tip of the link (payload): a point mass with a rotary inertia.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct TipPayload {
    /// Payload mass `M_t` (kg).
    pub mass_kg: f64,
    /// Payload rotary inertia about its own centre `J_t` (kg m^2).
    pub inertia_kg_m2: f64,
    /// Distance of the payload from the hub, the link length `L` (m).
    pub lever_m: f64,
}

impl TipPayload {
    /// Whether there is no tip body.
    pub fn is_none(&self) -> bool {
        self.mass_kg == 0.0 && self.inertia_kg_m2 == 0.0
    }
}

/// All coefficients of a flexible link, before validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkCoefficients {
    /// Rigid-body inertia of hub and beam `J = I_H + rhoA L^3/3 (+ rhoI L)` (kg m^2),
    /// without the payload.
    pub rigid_inertia: f64,
    /// Motor viscous friction `alpha_m` (N m s/rad).
    pub viscous_friction: f64,
    /// Coulomb friction at the hub (N m): a torque of this size opposes the hub's
    /// motion, `tau_c tanh(theta_dot / COULOMB_SMOOTHING_RAD_S)`; 0 by default.
    pub coulomb_friction_nm: f64,
    /// One entry per assumed mode (of the bare beam).
    pub modes: Vec<ModeCoefficients>,
    /// Tip payload; none by default. Its mass and inertia enter `J`, `c` and a full
    /// (no longer diagonal) modal mass matrix.
    pub payload: TipPayload,
    /// What the input is: a torque (default) or a motor's voltage.
    pub actuator: ActuatorModel,
    /// Off-diagonal entries of the modal mass matrix from the beam's rotary inertia,
    /// `rho I ∫ phi_i' phi_j' dr` for `i != j` (kg; 0 on the diagonal, whose term is in
    /// each mode's `modal_mass`). Zero for the paper preset. Kept so that the
    /// frequencies at rest are the Rayleigh–Ritz ones, upper bounds for any `rho I`.
    pub rotary_cross: [[f64; MAX_MODES]; MAX_MODES],
}

/// Most numbers [`LinkCoefficients::for_each_number`] visits: three of the hub's, seven
/// per mode, three of the payload's, three of the actuator's and the rotary cross terms.
pub(crate) const MAX_COEFFICIENT_NUMBERS: usize = 3 + 7 * MAX_MODES + 3 + 3 + MAX_MODES * MAX_MODES;

impl LinkCoefficients {
    /// Visit every number of the coefficients, always in the same order (what an
    /// adapted key's effect on the model is written in: a slope per number).
    pub(crate) fn for_each_number(&mut self, mut f: impl FnMut(&mut f64)) {
        f(&mut self.rigid_inertia);
        f(&mut self.viscous_friction);
        f(&mut self.coulomb_friction_nm);
        for m in &mut self.modes {
            for v in [
                &mut m.coupling,
                &mut m.modal_mass,
                &mut m.stiffness,
                &mut m.damping_ratio,
                &mut m.tip_shape,
                &mut m.tip_slope,
                &mut m.base_curvature,
            ] {
                f(v);
            }
        }
        f(&mut self.payload.mass_kg);
        f(&mut self.payload.inertia_kg_m2);
        f(&mut self.payload.lever_m);
        f(&mut self.actuator.torque_per_input);
        f(&mut self.actuator.back_emf_damping);
        f(&mut self.actuator.dead_zone);
        let n = self.modes.len();
        for row in self.rotary_cross.iter_mut().take(n) {
            for v in row.iter_mut().take(n) {
                f(v);
            }
        }
    }
}

/// Hub rate over which the Coulomb friction turns from `-tau_c` to `+tau_c` (rad/s): the
/// `tanh` smoothing that gives it a Jacobian for the in-loop linearization. It reaches
/// 76 % of `tau_c` at 0.01 rad/s and 99.9 % at 0.04 rad/s, far below what a 4096-count
/// encoder resolves over a 1 ms sample (1.5 rad/s), so a rig cannot tell it from the
/// discontinuous law. Near rest it acts as a damping `tau_c / 0.01` (N m s/rad); RK4 at a
/// step `h` stays stable while `tau_c < 2.78 * 0.01 * J / h` (its real-axis limit), e.g.
/// 0.056 N m for `J = 2e-3 kg m^2` at 1 ms.
pub const COULOMB_SMOOTHING_RAD_S: f64 = 0.01;

/// Default modal damping ratio of the paper preset. The paper does not give it;
/// 0.045 is the value that best fits its Table 3 (see README, "Damping ratio").
pub const PAPER_DAMPING_RATIO: f64 = 0.045;
