//! The flexible link's equations of motion as the controller evaluates them at every
//! sample: `x_dot = f(x) + g(x) u` and its Jacobian, from numbers derived once (the
//! mass matrices' inverses, the damping), in fixed arrays.
//!
//! `flexlink`'s `FlexibleLink` validates the coefficients and derives these numbers;
//! a firmware has them compiled in. `M(q)` is an arrow matrix, so every solve is a
//! closed-form Schur complement in O(N).

use crate::{Real, sum};

/// Largest number of assumed modes.
pub const MAX_MODES: usize = 5;
/// Largest number of generalized coordinates (`theta` plus the modes).
pub const MAX_COORDS: usize = MAX_MODES + 1;
/// Largest state dimension.
pub const MAX_STATES: usize = 2 * MAX_COORDS;

/// A mode-by-mode matrix.
pub type ModeMatrix<R> = [[R; MAX_MODES]; MAX_MODES];

/// Why the equations cannot be evaluated at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkError {
    /// The mass matrix is not positive definite there (its Schur complement).
    SingularMassMatrix {
        /// The Schur complement that should be positive.
        schur: f64,
    },
    /// A state component is NaN or infinite.
    NonFiniteState {
        /// Which component.
        index: usize,
    },
    /// A state of the wrong length.
    StateLength {
        /// Its length.
        got: usize,
        /// The model's state count.
        expected: usize,
    },
}

/// The numbers `f`, `g` and the Jacobian are made of (see `flexlink::model` for the
/// equations). With `G` the transverse mass (`q'G q` adds to `M11`) and `Mq` the modal
/// mass, the state is `x = [theta, q_1..q_N, theta_dot, q_dot_1..q_dot_N]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkDynamics<R> {
    /// `N`, 1..=[`MAX_MODES`].
    pub n_modes: usize,
    /// `G`.
    pub transverse: ModeMatrix<R>,
    /// `Mq^-1`.
    pub modal_inverse: ModeMatrix<R>,
    /// `Mq^-1 c'`.
    pub modal_inverse_c: [R; MAX_MODES],
    /// `d_i = 2 xi_i m_i omega_i`.
    pub damping: [R; MAX_MODES],
    /// `k_i`.
    pub stiffness: [R; MAX_MODES],
    /// `J' - c' Mq^-1 c'`, the Schur complement of `M` at `q = 0`.
    pub schur_at_rest: R,
    /// Viscous damping at the hub, friction plus the motor's back-EMF (N m s/rad).
    pub hub_damping: R,
    /// Coulomb friction at the hub (N m), smoothed by `tanh(theta_dot / coulomb_smoothing)`.
    pub coulomb_friction_nm: R,
    /// The smoothing rate of the Coulomb friction (rad/s).
    pub coulomb_smoothing_rad_s: R,
    /// Hub torque per unit input.
    pub torque_per_input: R,
    /// Dead zone of the input (0: none).
    pub dead_zone: R,
}

impl LinkDynamics<f64> {
    /// The same numbers in the scalar `S` (each rounded once).
    pub fn cast<S: Real>(&self) -> LinkDynamics<S> {
        let v = |m: &[f64; MAX_MODES]| m.map(S::from_f64);
        LinkDynamics {
            n_modes: self.n_modes,
            transverse: self.transverse.map(|row| v(&row)),
            modal_inverse: self.modal_inverse.map(|row| v(&row)),
            modal_inverse_c: v(&self.modal_inverse_c),
            damping: v(&self.damping),
            stiffness: v(&self.stiffness),
            schur_at_rest: S::from_f64(self.schur_at_rest),
            hub_damping: S::from_f64(self.hub_damping),
            coulomb_friction_nm: S::from_f64(self.coulomb_friction_nm),
            coulomb_smoothing_rad_s: S::from_f64(self.coulomb_smoothing_rad_s),
            torque_per_input: S::from_f64(self.torque_per_input),
            dead_zone: S::from_f64(self.dead_zone),
        }
    }
}

impl<R: Real> LinkDynamics<R> {
    /// `N + 1`.
    pub fn n_coords(&self) -> usize {
        self.n_modes + 1
    }

    /// `2 (N + 1)`.
    pub fn n_states(&self) -> usize {
        2 * self.n_coords()
    }

    /// The input the plant feels once through the dead zone.
    #[inline]
    pub fn effective_input(&self, u: R) -> R {
        if self.dead_zone > R::ZERO {
            u.signum() * (u.abs() - self.dead_zone).max(R::ZERO)
        } else {
            u
        }
    }

    fn check_state(&self, x: &[R]) -> Result<(), LinkError> {
        if x.len() != self.n_states() {
            return Err(LinkError::StateLength {
                got: x.len(),
                expected: self.n_states(),
            });
        }
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(LinkError::NonFiniteState { index });
        }
        Ok(())
    }

    /// `(G q)_i`.
    pub fn transverse_times(&self, q: &[R], i: usize) -> R {
        sum(q.iter().zip(&self.transverse[i]).map(|(a, b)| *a * *b))
    }

    /// Schur complement `M11(q) - c' Mq^-1 c` at modal coordinates `q`.
    fn schur(&self, q: &[R]) -> Result<R, LinkError> {
        let mut s = self.schur_at_rest;
        for (i, qi) in q.iter().enumerate() {
            s += *qi * self.transverse_times(q, i);
        }
        if s.is_finite() && s > R::ZERO {
            Ok(s)
        } else {
            Err(LinkError::SingularMassMatrix { schur: s.to_f64() })
        }
    }

    /// Solve `M(q) z = r` in place (`r` has `N + 1` entries), given the Schur complement.
    fn solve_mass(&self, schur: R, r: &mut [R]) {
        let n = self.n_modes;
        let mut rq = [R::ZERO; MAX_MODES];
        rq[..n].copy_from_slice(&r[1..=n]);
        let top = r[0] - sum((0..n).map(|i| self.modal_inverse_c[i] * rq[i]));
        let z0 = top / schur;
        r[0] = z0;
        for i in 0..n {
            let mq_inv_r = sum((0..n).map(|j| self.modal_inverse[i][j] * rq[j]));
            r[i + 1] = mq_inv_r - self.modal_inverse_c[i] * z0;
        }
    }

    /// `tanh(theta_dot / smoothing)`.
    fn coulomb_shape(&self, theta_d: R) -> R {
        (theta_d / self.coulomb_smoothing_rad_s).tanh()
    }

    /// Generalized forces except the input: `-(Hd v + h + K p)`.
    fn passive_forces(&self, x: &[R], out: &mut [R]) {
        let p = self.n_coords();
        let (pos, vel) = x.split_at(p);
        let (q, qd) = (&pos[1..], &vel[1..]);
        let theta_d = vel[0];
        let mut gyro = R::ZERO; // q' G q_d
        for i in 0..self.n_modes {
            let gq = self.transverse_times(q, i);
            gyro += gq * qd[i];
            out[i + 1] =
                -self.damping[i] * qd[i] + gq * theta_d * theta_d - self.stiffness[i] * q[i];
        }
        out[0] = -self.hub_damping * theta_d
            - self.coulomb_friction_nm * self.coulomb_shape(theta_d)
            - R::from_f64(2.0) * theta_d * gyro;
    }

    /// The generalized accelerations at `x` under the input `u`.
    fn accelerations(&self, x: &[R], u: R, schur: R) -> [R; MAX_COORDS] {
        let mut acc = [R::ZERO; MAX_COORDS];
        self.passive_forces(x, &mut acc);
        acc[0] += self.torque_per_input * self.effective_input(u);
        self.solve_mass(schur, &mut acc[..self.n_coords()]);
        acc
    }

    /// `x_dot = f(x) + g(x) u`, written into `xdot`.
    pub fn dynamics(&self, x: &[R], u: R, xdot: &mut [R]) -> Result<(), LinkError> {
        self.check_state(x)?;
        let p = self.n_coords();
        let schur = self.schur(&x[1..p])?;
        let acc = self.accelerations(x, u, schur);
        xdot[..p].copy_from_slice(&x[p..]);
        xdot[p..2 * p].copy_from_slice(&acc[..p]);
        Ok(())
    }

    /// The input vector `g(x) = [0; M(q)^-1 e_1] k_u`, `k_u` the torque per unit input.
    pub fn input_vector(&self, x: &[R], g: &mut [R]) -> Result<(), LinkError> {
        self.check_state(x)?;
        let p = self.n_coords();
        let schur = self.schur(&x[1..p])?;
        self.input_column(schur, &mut g[..2 * p]);
        Ok(())
    }

    /// `[0; M^-1 e_1 k_u]` into `g` (`2 (N + 1)` entries).
    fn input_column(&self, schur: R, g: &mut [R]) {
        let p = self.n_coords();
        g[..p].fill(R::ZERO);
        let lower = &mut g[p..2 * p];
        lower.fill(R::ZERO);
        lower[0] = self.torque_per_input;
        self.solve_mass(schur, lower);
    }

    /// Jacobians of `f(x) + g(x) u`: `a = d/dx` (row-major, `n x n`) and `b = g(x)`.
    pub fn jacobian(&self, x: &[R], u: R, a: &mut [R], b: &mut [R]) -> Result<(), LinkError> {
        self.check_state(x)?;
        let p = self.n_coords();
        let n = 2 * p;
        let nm = self.n_modes;
        let schur = self.schur(&x[1..p])?;
        let (pos, vel) = x.split_at(p);
        let (q, qd) = (&pos[1..], &vel[1..]);
        let theta_d = vel[0];
        let two = R::from_f64(2.0);

        // Accelerations, needed for the derivative of M(q).
        let acc = self.accelerations(x, u, schur);

        let mut gq = [R::ZERO; MAX_MODES]; // G q
        let mut gqd = [R::ZERO; MAX_MODES]; // G q_d
        for i in 0..nm {
            gq[i] = self.transverse_times(q, i);
            gqd[i] = self.transverse_times(qd, i);
        }
        let gyro = sum((0..nm).map(|i| gq[i] * qd[i]));

        a[..n * n].fill(R::ZERO);
        for i in 0..p {
            a[i * n + p + i] = R::ONE;
        }
        // Column by column: d acc / d x_j = M^-1 (d rhs / d x_j - (d M / d x_j) acc),
        // with d M / d q_j = 2 (G q)_j e1 e1'.
        let mut col = [R::ZERO; MAX_COORDS];
        for j in 0..n {
            col[..p].fill(R::ZERO);
            if j == 0 {
                continue; // nothing depends on theta
            } else if j < p {
                let m = j - 1;
                col[0] = -two * theta_d * gqd[m] - two * gq[m] * acc[0];
                for i in 0..nm {
                    col[i + 1] = self.transverse[i][m] * theta_d * theta_d;
                }
                col[j] -= self.stiffness[m];
            } else if j == p {
                let smooth = self.coulomb_shape(theta_d);
                col[0] = -self.hub_damping
                    - self.coulomb_friction_nm * (R::ONE - smooth * smooth)
                        / self.coulomb_smoothing_rad_s
                    - two * gyro;
                for i in 0..nm {
                    col[i + 1] = two * gq[i] * theta_d;
                }
            } else {
                let m = j - p - 1;
                col[0] = -two * theta_d * gq[m];
                col[m + 1] = -self.damping[m];
            }
            self.solve_mass(schur, &mut col[..p]);
            for r in 0..p {
                a[(p + r) * n + j] = col[r];
            }
        }
        self.input_column(schur, &mut b[..n]);
        Ok(())
    }
}
