//! Linear-quadratic regulator on the link linearized at rest: the textbook baseline.
//! `u = -K (x - x_ref) - k_z z`, with the optional integral state
//! `z+ = z + T (theta - theta_ref)`; `K` from the discrete Riccati equation.

use nalgebra::{DMatrix, DVector};

use crate::control::linear::SampledLink;
use crate::control::{Command, ControlError, Controller, config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::{lqr_gain, solve_dare};

/// LQR weights, per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrConfig {
    /// Diagonal state weights, one per model state (`theta`, `q_i`, rates).
    pub q_weights: Vec<f64>,
    /// Torque weight.
    pub r_weight: f64,
    /// Weight of the integral of the hub-angle error; `None`: no integral action.
    pub integral_weight: Option<f64>,
    /// Hub-angle setpoint (rad).
    pub theta_ref: f64,
    /// Sample time (s).
    pub sample_time_s: f64,
}

/// The LQR controller and the design it came from.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// `K` over the model's states, then `k_z` if integral action is on.
    gain: [f64; MAX_STATES + 1],
    n: usize,
    integral: Option<f64>,
    theta_ref: f64,
    sample_time_s: f64,
}

/// The LQR's design problem: `x+ = a x + b u`, cost `sum x'q x + r u^2`.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    /// Sampled state matrix (with the integral state last, if any).
    pub a: DMatrix<f64>,
    /// Sampled input vector.
    pub b: DVector<f64>,
    /// Diagonal state weights.
    pub q: DMatrix<f64>,
}

impl LqrConfig {
    /// The design model (sampled, with the integral state if asked) and its weights.
    pub fn design(&self, model: &FlexibleLink) -> Result<LqrDesign, ControlError> {
        let n = model.n_states();
        if self.q_weights.len() != n {
            return Err(config_error(
                "q_weights",
                format!(
                    "expected {n} weights (one per model state: {}), got {}",
                    model.state_names().join(", "),
                    self.q_weights.len()
                ),
            ));
        }
        for (i, q) in self.q_weights.iter().enumerate() {
            if !(q.is_finite() && *q >= 0.0) {
                return Err(config_error(
                    format!("q_weights[{i}]"),
                    format!("must be a finite non-negative weight, got {q:?}"),
                ));
            }
        }
        if !(self.r_weight.is_finite() && self.r_weight > 0.0) {
            return Err(config_error(
                "r_weight",
                format!("must be positive and finite, got {:?}", self.r_weight),
            ));
        }
        let link = SampledLink::at_rest(model, self.sample_time_s)?;
        let Some(qz) = self.integral_weight else {
            return Ok(LqrDesign {
                a: link.a,
                b: link.b,
                q: DMatrix::from_diagonal(&self.q_weights.clone().into()),
            });
        };
        if !(qz.is_finite() && qz > 0.0) {
            return Err(config_error(
                "q_integral",
                format!("must be positive and finite, got {qz:?}"),
            ));
        }
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&link.a);
        a[(n, 0)] = self.sample_time_s;
        a[(n, n)] = 1.0;
        let mut b = DVector::zeros(n + 1);
        b.rows_mut(0, n).copy_from(&link.b);
        let mut q = self.q_weights.clone();
        q.push(qz);
        Ok(LqrDesign {
            a,
            b,
            q: DMatrix::from_diagonal(&q.into()),
        })
    }
}

impl Lqr {
    /// Solve the design for `model` (the controller's nominal model).
    pub fn new(model: &FlexibleLink, cfg: &LqrConfig) -> Result<Self, ControlError> {
        Self::designed(model, cfg).map(|(lqr, _)| lqr)
    }

    /// [`Lqr::new`] and the design it solved (for analysing the loop it closes).
    pub fn designed(
        model: &FlexibleLink,
        cfg: &LqrConfig,
    ) -> Result<(Self, LqrDesign), ControlError> {
        let design = cfg.design(model)?;
        let p = solve_dare(&design.a, &design.b, &design.q, cfg.r_weight)
            .map_err(|e| config_error("q_weights", e.to_string()))?;
        let k = lqr_gain(&design.a, &design.b, cfg.r_weight, &p);
        let mut gain = [0.0; MAX_STATES + 1];
        gain[..k.len()].copy_from_slice(k.as_slice());
        let lqr = Lqr {
            gain,
            n: model.n_states(),
            integral: cfg.integral_weight.map(|_| 0.0),
            theta_ref: cfg.theta_ref,
            sample_time_s: cfg.sample_time_s,
        };
        Ok((lqr, design))
    }

    /// The gain `K` (and `k_z` last, with integral action).
    pub fn gain(&self) -> &[f64] {
        &self.gain[..self.n + self.integral.is_some() as usize]
    }

    /// Move the hub-angle setpoint (for a shaped reference).
    pub fn set_theta_reference(&mut self, theta_ref: f64) {
        self.theta_ref = theta_ref;
    }
}

impl Controller for Lqr {
    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let k = &self.gain;
        let mut u = -k[0] * (x[0] - self.theta_ref);
        for i in 1..self.n {
            u -= k[i] * x[i];
        }
        if let Some(z) = &mut self.integral {
            u -= k[self.n] * *z;
            *z += self.sample_time_s * (x[0] - self.theta_ref);
        }
        Ok(Command {
            u_nom: u,
            ..Command::default()
        })
    }
}
