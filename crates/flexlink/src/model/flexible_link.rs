//! The validated flexible link: its mass matrices built once, then `f(x) + g(x) u`, the
//! Jacobian, the energy and the tip, with every solve a closed-form Schur complement.

use super::MAX_MODES;
use super::error::{ModelError, blame, invalid, require_non_negative, require_positive};
use super::link_coefficients::{
    COULOMB_SMOOTHING_RAD_S, LinkCoefficients, MAX_COEFFICIENT_NUMBERS, ModeCoefficients,
};
use super::masses::Masses;
use flexlink_core::link::LinkDynamics;

type ModeMatrix = [[f64; MAX_MODES]; MAX_MODES];

/// A validated flexible-link model. Cheap to evaluate; never allocates after construction.
///
/// With a payload, `T = 1/2 (J' + q'G q) theta_d^2 + theta_d c'q_d + 1/2 q_d' Mq q_d`, where
/// `G = diag(m) + M_t phi(L) phi(L)'` (what moves transversally with the deflection) and
/// `Mq = G + J_t phi'(L) phi'(L)'`. Without one, `G = Mq = diag(m)`.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleLink {
    coeffs: LinkCoefficients,
    /// `J' = J + M_t L^2 + J_t`.
    hub_inertia: f64,
    /// `c'_i = c_i + M_t L phi_i(L) + J_t phi_i'(L)`.
    coupling: [f64; MAX_MODES],
    /// `Mq` itself, for the kinetic energy.
    modal_mass: ModeMatrix,
    /// What `f`, `g` and the Jacobian are evaluated from (`G`, `Mq^-1`, `Mq^-1 c'`, the
    /// damping, the Schur complement at rest): the `no_std` core's equations.
    dynamics: LinkDynamics<f64>,
}

/// Invert a small symmetric positive definite matrix (Gauss–Jordan without pivoting,
/// which is stable for SPD matrices); `None` if it is not positive definite.
fn invert_spd(a: &ModeMatrix, n: usize) -> Option<ModeMatrix> {
    let mut m = *a;
    let mut inv = [[0.0; MAX_MODES]; MAX_MODES];
    for (i, row) in inv.iter_mut().enumerate().take(n) {
        row[i] = 1.0;
    }
    for k in 0..n {
        let pivot = m[k][k];
        if !(pivot.is_finite() && pivot > 0.0) {
            return None;
        }
        for j in 0..n {
            m[k][j] /= pivot;
            inv[k][j] /= pivot;
        }
        for i in 0..n {
            if i != k {
                let f = m[i][k];
                for j in 0..n {
                    m[i][j] -= f * m[k][j];
                    inv[i][j] -= f * inv[k][j];
                }
            }
        }
    }
    Some(inv)
}

impl FlexibleLink {
    /// Validate the coefficients: positive inertia, masses and stiffnesses, non-negative
    /// friction, damping and payload, 1..=MAX_MODES modes, and a positive definite mass
    /// matrix.
    pub fn new(coeffs: LinkCoefficients) -> Result<Self, ModelError> {
        let mut link = FlexibleLink {
            coeffs,
            hub_inertia: 0.0,
            coupling: [0.0; MAX_MODES],
            modal_mass: [[0.0; MAX_MODES]; MAX_MODES],
            dynamics: LinkDynamics {
                n_modes: 0,
                transverse: [[0.0; MAX_MODES]; MAX_MODES],
                modal_inverse: [[0.0; MAX_MODES]; MAX_MODES],
                modal_inverse_c: [0.0; MAX_MODES],
                damping: [0.0; MAX_MODES],
                stiffness: [0.0; MAX_MODES],
                schur_at_rest: 0.0,
                hub_damping: 0.0,
                coulomb_friction_nm: 0.0,
                coulomb_smoothing_rad_s: COULOMB_SMOOTHING_RAD_S,
                torque_per_input: 0.0,
                dead_zone: 0.0,
            },
        };
        link.rederive()?;
        Ok(link)
    }

    /// Validate `self.coeffs` and derive the matrices from them, in place (an adapted
    /// model is re-derived every sample: nothing here allocates unless it refuses).
    /// On a refusal the derived fields are left as they were.
    fn rederive(&mut self) -> Result<(), ModelError> {
        let coeffs = &self.coeffs;
        check_link(coeffs)?;
        let n = coeffs.modes.len();
        let payload = coeffs.payload;
        let mut damping = [0.0; MAX_MODES];
        for (i, mode) in coeffs.modes.iter().enumerate() {
            let field = |f: &str| {
                if n == 1 {
                    f.to_string()
                } else {
                    format!("modes[{i}].{f}")
                }
            };
            damping[i] = mode_damping(mode, field)?;
        }
        let masses = Masses::of(coeffs);
        let modal_inverse = match invert_spd(&masses.modal_mass, n) {
            Some(m) => m,
            None => {
                return Err(payload_blame(coeffs).unwrap_or_else(|| {
                    invalid(
                        "modal_mass",
                        "the modal mass matrix is not positive definite",
                    )
                }));
            }
        };
        let (modal_inverse_c, coupling_share) = masses.coupling_through(&modal_inverse, n);
        let (mt, jt, lever) = (payload.mass_kg, payload.inertia_kg_m2, payload.lever_m);
        let hub_inertia = coeffs.rigid_inertia + mt * lever * lever + jt;
        let schur_at_rest = hub_inertia - coupling_share;
        if schur_at_rest.is_nan() || schur_at_rest <= 1e-12 * hub_inertia {
            if let Some(e) = payload_blame(coeffs) {
                return Err(e);
            }
            return Err(invalid(
                "rigid_inertia",
                format!(
                    "mass matrix is not positive definite: rigid_inertia {} must exceed \
                     sum coupling^2/modal_mass = {coupling_share}",
                    coeffs.rigid_inertia
                ),
            ));
        }
        // With a torque input the back-EMF term is 0.0 and the sum is the friction exactly.
        let hub_damping = coeffs.viscous_friction + coeffs.actuator.back_emf_damping;
        let mut stiffness = [0.0; MAX_MODES];
        for (k, mode) in stiffness.iter_mut().zip(&coeffs.modes) {
            *k = mode.stiffness;
        }
        self.dynamics = LinkDynamics {
            n_modes: n,
            transverse: masses.transverse,
            modal_inverse,
            modal_inverse_c,
            damping,
            stiffness,
            schur_at_rest,
            hub_damping,
            coulomb_friction_nm: coeffs.coulomb_friction_nm,
            coulomb_smoothing_rad_s: COULOMB_SMOOTHING_RAD_S,
            torque_per_input: coeffs.actuator.torque_per_input,
            dead_zone: coeffs.actuator.dead_zone,
        };
        self.hub_inertia = hub_inertia;
        self.coupling = masses.coupling;
        self.modal_mass = masses.modal_mass;
        Ok(())
    }

    /// The coefficients as numbers, in [`LinkCoefficients::for_each_number`]'s order;
    /// how many there are.
    pub(crate) fn numbers(&self, out: &mut [f64; MAX_COEFFICIENT_NUMBERS]) -> usize {
        let mut c = self.coeffs.clone();
        let mut i = 0;
        c.for_each_number(|v| {
            out[i] = *v;
            i += 1;
        });
        i
    }

    /// Set the coefficients from `numbers` (as [`FlexibleLink::numbers`] gives them) and
    /// re-derive the model, without allocating; on a refusal the model is unchanged.
    pub(crate) fn set_numbers(&mut self, numbers: &[f64]) -> Result<(), ModelError> {
        let mut saved = [0.0; MAX_COEFFICIENT_NUMBERS];
        let mut i = 0;
        self.coeffs.for_each_number(|v| {
            saved[i] = *v;
            *v = numbers[i];
            i += 1;
        });
        let result = self.rederive();
        if result.is_err() {
            let mut j = 0;
            self.coeffs.for_each_number(|v| {
                *v = saved[j];
                j += 1;
            });
        }
        result
    }

    /// Become `other` without allocating (both have the same number of modes).
    pub(crate) fn assign(&mut self, other: &FlexibleLink) {
        let c = &other.coeffs;
        self.coeffs.modes.clear();
        self.coeffs.modes.extend_from_slice(&c.modes);
        self.coeffs.rigid_inertia = c.rigid_inertia;
        self.coeffs.viscous_friction = c.viscous_friction;
        self.coeffs.coulomb_friction_nm = c.coulomb_friction_nm;
        self.coeffs.payload = c.payload;
        self.coeffs.actuator = c.actuator;
        self.coeffs.rotary_cross = c.rotary_cross;
        self.hub_inertia = other.hub_inertia;
        self.coupling = other.coupling;
        self.modal_mass = other.modal_mass;
        self.dynamics = other.dynamics;
    }

    /// The paper preset (see [`LinkCoefficients::paper`]).
    pub fn paper(damping_ratio: f64) -> Result<Self, ModelError> {
        Self::new(LinkCoefficients::paper(damping_ratio))
    }

    /// The coefficients the model was built from.
    pub fn coefficients(&self) -> &LinkCoefficients {
        &self.coeffs
    }

    /// Number of assumed modes.
    pub fn n_modes(&self) -> usize {
        self.coeffs.modes.len()
    }

    /// Number of generalized coordinates, `N + 1`.
    pub fn n_coords(&self) -> usize {
        self.n_modes() + 1
    }

    /// State dimension, `2 (N + 1)`.
    pub fn n_states(&self) -> usize {
        2 * self.n_coords()
    }

    /// The inertia about the hub of the whole link moving rigidly, payload included
    /// (kg m^2): what a rigid-body tuning rule sees.
    pub fn hub_inertia(&self) -> f64 {
        self.hub_inertia
    }

    /// The same model without any damping or friction (for energy checks).
    pub fn undamped(&self) -> Self {
        let mut c = self.coeffs.clone();
        c.viscous_friction = 0.0;
        c.coulomb_friction_nm = 0.0;
        c.actuator.back_emf_damping = 0.0;
        for m in &mut c.modes {
            m.damping_ratio = 0.0;
        }
        Self::new(c).expect("removing damping keeps a valid model")
    }

    /// Frequencies (rad/s) of the modes with the hub clamped: the square roots of the
    /// eigenvalues of `Mq^-1 K`, ascending. Without a payload, `sqrt(k_i / m_i)`.
    pub fn clamped_frequencies_rad_s(&self) -> Vec<f64> {
        let n = self.n_modes();
        // Mq^-1 K is similar to the symmetric K^1/2 Mq^-1 K^1/2.
        let k: Vec<f64> = self
            .coeffs
            .modes
            .iter()
            .map(|m| m.stiffness.sqrt())
            .collect();
        let inverse = &self.dynamics.modal_inverse;
        let sym = nalgebra::DMatrix::from_fn(n, n, |i, j| k[i] * inverse[i][j] * k[j]);
        // NaN frequencies if the (bounded) iteration fails, which a validated model's
        // finite matrix does not make it do.
        let mut w: Vec<f64> = crate::numerics::symmetric_eigen(&sym).map_or_else(
            || vec![f64::NAN; n],
            |e| e.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect(),
        );
        w.sort_by(f64::total_cmp);
        w
    }

    /// The equations as the `no_std` core evaluates them (what a firmware compiles in).
    pub fn dynamics_numbers(&self) -> &LinkDynamics<f64> {
        &self.dynamics
    }

    /// `(G q)_i`.
    fn transverse_times(&self, q: &[f64], i: usize) -> f64 {
        self.dynamics.transverse_times(q, i)
    }

    /// `x_dot = f(x) + g(x) u`, written into `xdot`; `u` is the plant's input (a torque
    /// in N m, or a voltage in V for a motor: see [`ActuatorModel`](super::ActuatorModel)).
    pub fn dynamics(&self, x: &[f64], u: f64, xdot: &mut [f64]) -> Result<(), ModelError> {
        Ok(self.dynamics.dynamics(x, u, xdot)?)
    }

    /// The input vector `g(x) = [0; M(q)^-1 e_1] k_u`, `k_u` the torque per unit input.
    pub fn input_vector(&self, x: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        Ok(self.dynamics.input_vector(x, g)?)
    }

    /// Jacobians of `f(x) + g(x) u`: `a = d/dx` (row-major, `n x n`) and `b = g(x)`.
    pub fn jacobian(
        &self,
        x: &[f64],
        u: f64,
        a: &mut [f64],
        b: &mut [f64],
    ) -> Result<(), ModelError> {
        Ok(self.dynamics.jacobian(x, u, a, b)?)
    }

    /// A few lines describing the coefficients, for people.
    pub fn describe(&self) -> String {
        let c = &self.coeffs;
        let list = |f: fn(&ModeCoefficients) -> f64| {
            c.modes
                .iter()
                .map(|m| format!("{:.6}", f(m)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let freqs = self
            .clamped_frequencies_rad_s()
            .iter()
            .map(|w| format!("{w:.3} rad/s = {:.3} Hz", w / std::f64::consts::TAU))
            .collect::<Vec<_>>()
            .join(", ");
        let mut s = format!(
            "{} mode(s); J = {} kg m^2, alpha_m = {} N m s/rad\n\
             \x20   coupling c = [{}] kg m\n\
             \x20   modal mass m = [{}] kg\n\
             \x20   stiffness k = [{}] N/m\n\
             \x20   damping ratio xi = [{}]\n\
             \x20   clamped-hub frequencies = [{freqs}]",
            c.modes.len(),
            c.rigid_inertia,
            c.viscous_friction,
            list(|m| m.coupling),
            list(|m| m.modal_mass),
            list(|m| m.stiffness),
            list(|m| m.damping_ratio),
        );
        if c.coulomb_friction_nm != 0.0 {
            s.push_str(&format!(
                "\n    Coulomb friction at the hub: {} N m (smoothed over {} rad/s)",
                c.coulomb_friction_nm, COULOMB_SMOOTHING_RAD_S
            ));
        }
        if !c.payload.is_none() {
            s.push_str(&format!(
                "\n    tip payload: {} kg, {} kg m^2 at {} m",
                c.payload.mass_kg, c.payload.inertia_kg_m2, c.payload.lever_m
            ));
        }
        s
    }

    /// Names of the state components: `theta, q, q2.., theta_dot, q_dot, q2_dot..`.
    pub fn state_names(&self) -> Vec<String> {
        let q = |i: usize| {
            if i == 0 {
                "q".to_string()
            } else {
                format!("q{}", i + 1)
            }
        };
        let n = self.n_modes();
        let mut names = vec!["theta".to_string()];
        names.extend((0..n).map(q));
        names.push("theta_dot".to_string());
        names.extend((0..n).map(|i| format!("{}_dot", q(i))));
        names
    }

    /// Total mechanical energy `T + V` (J).
    pub fn energy(&self, x: &[f64]) -> f64 {
        let p = self.n_coords();
        let nm = self.n_modes();
        let (pos, vel) = x.split_at(p);
        let (q, qd) = (&pos[1..], &vel[1..]);
        let theta_d = vel[0];
        let mut m11 = self.hub_inertia;
        let (mut kinetic_modes, mut cross, mut potential) = (0.0, 0.0, 0.0);
        for i in 0..nm {
            m11 += q[i] * self.transverse_times(q, i);
            cross += self.coupling[i] * qd[i];
            let mq_qd: f64 = (0..nm).map(|j| self.modal_mass[i][j] * qd[j]).sum();
            kinetic_modes += qd[i] * mq_qd;
            potential += self.coeffs.modes[i].stiffness * q[i] * q[i];
        }
        0.5 * (m11 * theta_d * theta_d + kinetic_modes + potential) + theta_d * cross
    }

    /// The link's length (m): the lever of the tip, where a tip sensor reads.
    pub fn length_m(&self) -> f64 {
        self.coeffs.payload.lever_m
    }

    /// Viscous damping at the hub: friction plus the motor's back-EMF (N m s/rad), what a
    /// rigid-body rule sees.
    pub fn hub_damping(&self) -> f64 {
        self.dynamics.hub_damping
    }

    /// The torque the actuator puts on the hub at state `x` under the input `u`
    /// (N m): `k_u u - b_emf theta_dot`; `u` itself for a torque input.
    pub fn actuator_torque(&self, x: &[f64], u: f64) -> f64 {
        let a = &self.coeffs.actuator;
        a.torque_per_input * a.effective_input(u) - a.back_emf_damping * x[self.n_coords()]
    }

    /// Tip deflection `w(L) = sum phi_i(L) q_i` (m).
    pub fn tip_deflection(&self, x: &[f64]) -> f64 {
        self.coeffs
            .modes
            .iter()
            .enumerate()
            .map(|(i, m)| m.tip_shape * x[i + 1])
            .sum()
    }

    /// Power dissipated by friction and modal damping (W), always `>= 0`.
    pub fn dissipated_power(&self, x: &[f64]) -> f64 {
        let p = self.n_coords();
        let vel = &x[p..];
        let mut power = self.coeffs.viscous_friction * vel[0] * vel[0]
            + self.coeffs.coulomb_friction_nm * vel[0] * (vel[0] / COULOMB_SMOOTHING_RAD_S).tanh();
        for i in 0..self.n_modes() {
            power += self.dynamics.damping[i] * vel[i + 1] * vel[i + 1];
        }
        power
    }
}

/// The coefficients of the hub, the actuator and the payload in range, and 1 to
/// `MAX_MODES` modes.
fn check_link(coeffs: &LinkCoefficients) -> Result<(), ModelError> {
    let n = coeffs.modes.len();
    if n == 0 || n > MAX_MODES {
        return Err(invalid(
            "modes",
            format!("number of modes must be between 1 and {MAX_MODES}, got {n}"),
        ));
    }
    require_positive("rigid_inertia", coeffs.rigid_inertia)?;
    require_non_negative("viscous_friction", coeffs.viscous_friction)?;
    require_non_negative("coulomb_friction_nm", coeffs.coulomb_friction_nm)?;
    coeffs.actuator.validate()?;
    check_rotary_cross(&coeffs.rotary_cross, n)?;
    let payload = coeffs.payload;
    require_non_negative("tip_mass_kg", payload.mass_kg)?;
    require_non_negative("tip_inertia_kg_m2", payload.inertia_kg_m2)?;
    if !payload.is_none() {
        require_positive("length_m", payload.lever_m)?;
    }
    Ok(())
}

/// The beam's rotary cross terms: finite and symmetric over the `n` modes.
fn check_rotary_cross(cross: &ModeMatrix, n: usize) -> Result<(), ModelError> {
    for (i, row) in cross.iter().enumerate().take(n) {
        for (j, &a) in row.iter().enumerate().take(n) {
            let b = cross[j][i];
            if !(a.is_finite() && a == b) {
                return Err(invalid(
                    "rotary_cross",
                    format!("must be finite and symmetric, got [{i}][{j}] = {a}, [{j}][{i}] = {b}"),
                ));
            }
        }
    }
    Ok(())
}

/// One mode checked (finite shape, positive mass and stiffness, a frequency and a
/// damping a model can step), and its viscous damping `2 xi m omega`; `field` names a
/// coefficient of this mode.
fn mode_damping(
    mode: &ModeCoefficients,
    field: impl Fn(&str) -> String,
) -> Result<f64, ModelError> {
    if !mode.coupling.is_finite() {
        return Err(invalid(field("coupling"), "must be finite"));
    }
    if !mode.tip_shape.is_finite() || !mode.tip_slope.is_finite() {
        return Err(invalid(field("tip_shape"), "must be finite"));
    }
    require_positive(&field("modal_mass"), mode.modal_mass)?;
    require_positive(&field("stiffness"), mode.stiffness)?;
    require_non_negative(&field("damping_ratio"), mode.damping_ratio)?;
    let (k, m, xi) = (mode.stiffness, mode.modal_mass, mode.damping_ratio);
    let omega = mode.natural_frequency_rad_s();
    if !(omega.is_finite() && omega > 0.0) {
        let (key, v) = blame(&[("stiffness", k, 0.5), ("modal_mass", m, -0.5)]);
        return Err(invalid(
            field(key),
            format!(
                "{v:e} makes the mode's frequency sqrt(stiffness / modal_mass) = sqrt({k:e} / \
                 {m:e}) is {omega:e} rad/s: not a frequency a model can step"
            ),
        ));
    }
    let damping = mode.damping_coefficient();
    if !damping.is_finite() {
        let (key, v) = blame(&[
            ("damping_ratio", xi, 1.0),
            ("stiffness", k, 0.5),
            ("modal_mass", m, 0.5),
        ]);
        return Err(invalid(
            field(key),
            format!(
                "{v:e} makes the modal damping 2 xi sqrt(k m) = 2 ({xi:e}) sqrt({k:e} {m:e}) \
                 overflows"
            ),
        ));
    }
    Ok(damping)
}

/// A payload so heavy that the matrices are singular to rounding is the payload's
/// fault, not the link's coefficients'.
fn payload_blame(coeffs: &LinkCoefficients) -> Option<ModelError> {
    let payload = coeffs.payload;
    let (mt, jt, lever) = (payload.mass_kg, payload.inertia_kg_m2, payload.lever_m);
    let by_mass = mt * lever * lever;
    let key = if by_mass >= jt {
        "tip_mass_kg"
    } else {
        "tip_inertia_kg_m2"
    };
    (!payload.is_none()
        && (!(by_mass + jt).is_finite() || by_mass + jt > 1e6 * coeffs.rigid_inertia))
        .then(|| {
            invalid(
                key,
                format!(
                    "the tip payload ({mt:e} kg, {jt:e} kg m^2) outweighs the link's \
                     own inertia ({} kg m^2) so much that its mass matrix is singular \
                     in floating point",
                    coeffs.rigid_inertia
                ),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_solve_inverts_the_mass_matrix() {
        let link = FlexibleLink::paper(0.0).unwrap();
        let q = 0.03;
        let m = [[0.13 + 0.2783 * q * q, 0.1162], [0.1162, 0.2783]];
        // g(x) = [0; M(q)^-1 e_1] for a torque input: M(q) times its lower half is e_1.
        let mut g = [0.0; 4];
        link.input_vector(&[0.0, q, 0.0, 0.0], &mut g).unwrap();
        let z = [g[2], g[3]];
        let back: [f64; 2] = [
            m[0][0] * z[0] + m[0][1] * z[1],
            m[1][0] * z[0] + m[1][1] * z[1],
        ];
        assert!((back[0] - 1.0).abs() < 1e-14 && back[1].abs() < 1e-14);
    }

    #[test]
    fn rejects_non_positive_definite_mass() {
        let mut c = LinkCoefficients::paper(0.0);
        c.rigid_inertia = 0.04; // below c^2/m = 0.0485
        let err = FlexibleLink::new(c).unwrap_err();
        assert!(err.to_string().contains("rigid_inertia"), "{err}");
    }
}
