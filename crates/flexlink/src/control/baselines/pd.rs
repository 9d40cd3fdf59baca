//! PD control of the hub angle with strain (tip-deflection) feedback: the classic
//! flexible-link scheme, `u = kp (theta_ref - theta) - kd theta_dot - k_strain w(L)`.

use nalgebra::DVector;

use crate::control::Output;
use crate::control::{Command, ControlError, Controller, config_error};
use crate::model::{FlexibleLink, MAX_STATES};

/// PD + strain gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdConfig {
    /// Hub-angle gain (N m/rad).
    pub kp: f64,
    /// Hub-rate gain (N m s/rad).
    pub kd: f64,
    /// Tip-deflection gain (N m/m); 0: plain PD.
    pub k_strain: f64,
    /// Hub-angle setpoint (rad).
    pub theta_ref: f64,
}

impl PdConfig {
    /// The state feedback `u = -k' x + kp theta_ref` this law is, for `model`.
    pub fn state_gain(&self, model: &FlexibleLink) -> Result<DVector<f64>, ControlError> {
        for (key, v) in [
            ("kp", self.kp),
            ("kd", self.kd),
            ("k_strain", self.k_strain),
        ] {
            if !v.is_finite() {
                return Err(config_error(key, format!("must be finite, got {v:?}")));
            }
        }
        let n = model.n_states();
        let mut tip = [0.0; MAX_STATES];
        Output::Tip.row(model, &mut tip[..n], "k_strain")?;
        let mut k = DVector::from_column_slice(&tip[..n]) * self.k_strain;
        k[0] += self.kp;
        k[1 + model.n_modes()] += self.kd;
        Ok(k)
    }
}

/// The PD + strain controller.
#[derive(Debug, Clone)]
pub struct Pd {
    gain: [f64; MAX_STATES],
    n: usize,
    kp: f64,
    theta_ref: f64,
}

impl Pd {
    /// The controller for `model`'s states.
    pub fn new(model: &FlexibleLink, cfg: &PdConfig) -> Result<Self, ControlError> {
        let k = cfg.state_gain(model)?;
        let mut gain = [0.0; MAX_STATES];
        gain[..k.len()].copy_from_slice(k.as_slice());
        Ok(Pd {
            gain,
            n: k.len(),
            kp: cfg.kp,
            theta_ref: cfg.theta_ref,
        })
    }

    /// Move the hub-angle setpoint (for a shaped reference).
    pub fn set_theta_reference(&mut self, theta_ref: f64) {
        self.theta_ref = theta_ref;
    }
}

impl Controller for Pd {
    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let feedback: f64 = self.gain[..self.n].iter().zip(x).map(|(k, v)| k * v).sum();
        Ok(Command {
            u_nom: self.kp * self.theta_ref - feedback,
            ..Command::default()
        })
    }
}
