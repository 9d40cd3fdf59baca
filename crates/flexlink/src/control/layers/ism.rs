//! Integral sliding-mode layer (the paper's Sec. 4) on top of any nominal controller.
//!
//! `s = F (x - x0 - ∫ (f(x) + g(x) u_nom) dt)`, with `f`, `g` from the controller's
//! nominal model. The integral is advanced sample by sample with the plant's own
//! integrator (RK4, input held): `sigma(k+1) = sigma(k) + Phi_nom(x(k), u_nom(k)) - x(k)`,
//! where `Phi_nom` is one RK4 step of the nominal model from the measured state. So
//! `s` accumulates what the nominal model failed to predict, and without disturbance
//! or mismatch it stays at rounding level.

use serde::Serialize;

use crate::control::{Command, ControlError, Controller, config_error, scenario_config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::Rk4;

/// Which of the paper's two super-twisting forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SuperTwistingForm {
    /// Eq. (34): `u_ism = -lambda sqrt|s| sign s + z` (gains in torque units).
    Eq34,
    /// Eq. (35): `u_ism = (-lambda sqrt|s| sign s + z) / (F g(x))` (gains in units of `s`).
    Eq35,
}

/// The sliding-mode law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum IsmLaw {
    /// Super-twisting with `z_dot = -alpha sign s`.
    SuperTwisting {
        /// Eq. (34) (torque units) or Eq. (35) (divided by `F g(x)`).
        form: SuperTwistingForm,
        /// Integral gain.
        alpha: f64,
        /// Proportional gain.
        lambda: f64,
    },
    /// Conventional ISM, Eq. (32) with the sign the Lyapunov argument needs:
    /// `u_ism = -(v_m + k / (F g(x))) sign s`.
    Sign {
        /// Bound on the matched disturbance (N m).
        v_m: f64,
        /// Reaching gain.
        k: f64,
    },
}

/// Settings of the sliding-mode layer.
#[derive(Debug, Clone, PartialEq)]
pub struct IsmConfig {
    /// The switching law.
    pub law: IsmLaw,
    /// Sliding-surface vector `F`, one entry per state.
    pub f: Vec<f64>,
    /// Sample time (s).
    pub sample_time_s: f64,
}

/// `|F g|` below this is treated as singular.
pub const MIN_INPUT_GAIN: f64 = 1e-9;

fn non_negative(field: &str, v: f64) -> Result<(), ControlError> {
    if !v.is_finite() || v < 0.0 {
        return Err(config_error(
            field,
            format!("must be a non-negative finite number, got {v:?}"),
        ));
    }
    Ok(())
}

impl IsmConfig {
    /// Check the gains and the surface for a model of `n_states` states.
    pub fn validate(&self, n_states: usize) -> Result<(), ControlError> {
        if self.f.len() != n_states {
            return Err(config_error(
                "f",
                format!(
                    "must have one entry per state ({n_states}), got {}",
                    self.f.len()
                ),
            ));
        }
        if self.f.iter().any(|v| !v.is_finite()) {
            return Err(config_error("f", "entries must be finite"));
        }
        match self.law {
            IsmLaw::SuperTwisting { alpha, lambda, .. } => {
                non_negative("alpha", alpha)?;
                non_negative("lambda", lambda)?;
            }
            IsmLaw::Sign { v_m, k } => {
                non_negative("v_m", v_m)?;
                non_negative("k", k)?;
            }
        }
        if !self.sample_time_s.is_finite() || self.sample_time_s <= 0.0 {
            return Err(scenario_config_error(
                "step_s",
                "must be positive and finite",
            ));
        }
        Ok(())
    }
}

/// `F g(x)` of the nominal model; an error if it is (numerically) zero.
pub fn input_gain(
    model: &FlexibleLink,
    f: &[f64],
    x: &[f64],
    g: &mut [f64],
) -> Result<f64, ControlError> {
    model.input_vector(x, g)?;
    let fg: f64 = f.iter().zip(g.iter()).map(|(a, b)| a * b).sum();
    if !fg.is_finite() || fg.abs() < MIN_INPUT_GAIN {
        return Err(ControlError::SingularInputGain { value: fg });
    }
    Ok(fg)
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// A nominal controller with an integral sliding-mode correction added.
#[derive(Debug, Clone)]
pub struct SlidingModeLayer<C> {
    inner: C,
    model: FlexibleLink,
    cfg: IsmConfig,
    x0: [f64; MAX_STATES],
    started: bool,
    /// `∫ (f + g u_nom) dt` so far.
    sigma: [f64; MAX_STATES],
    /// Super-twisting integral state.
    z: f64,
    rk: Rk4,
    predicted: [f64; MAX_STATES],
    g: [f64; MAX_STATES],
}

impl<C: Controller> SlidingModeLayer<C> {
    /// `model` is the controller's nominal model.
    pub fn new(inner: C, model: FlexibleLink, cfg: IsmConfig) -> Result<Self, ControlError> {
        cfg.validate(model.n_states())?;
        let n = model.n_states();
        Ok(SlidingModeLayer {
            inner,
            model,
            cfg,
            x0: [0.0; MAX_STATES],
            started: false,
            sigma: [0.0; MAX_STATES],
            z: 0.0,
            rk: Rk4::new(n),
            predicted: [0.0; MAX_STATES],
            g: [0.0; MAX_STATES],
        })
    }

    /// The nominal controller inside the layer.
    pub fn inner(&self) -> &C {
        &self.inner
    }
}

impl<C: Controller> Controller for SlidingModeLayer<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let n = x.len();
        if !self.started {
            self.x0[..n].copy_from_slice(x);
            self.started = true;
        }
        let f = &self.cfg.f;
        let s: f64 = (0..n)
            .map(|i| f[i] * (x[i] - self.x0[i] - self.sigma[i]))
            .sum();
        let nominal = self.inner.control(t_s, x)?;
        let u_nom = nominal.u_nom;
        let fg = input_gain(&self.model, f, x, &mut self.g[..n])?;
        let dt = self.cfg.sample_time_s;
        let u_ism = match self.cfg.law {
            IsmLaw::SuperTwisting {
                form,
                alpha,
                lambda,
            } => {
                let v = -lambda * s.abs().sqrt() * sign(s) + self.z;
                self.z -= alpha * dt * sign(s);
                match form {
                    SuperTwistingForm::Eq34 => v,
                    SuperTwistingForm::Eq35 => v / fg,
                }
            }
            IsmLaw::Sign { v_m, k } => -(v_m + k / fg) * sign(s),
        };
        // Advance the nominal integral over this sample.
        self.predicted[..n].copy_from_slice(x);
        let model = &self.model;
        self.rk.step(&mut self.predicted[..n], dt, |state, dot| {
            model.dynamics(state, u_nom, dot)
        })?;
        for ((sigma, predicted), xi) in self.sigma.iter_mut().zip(&self.predicted).zip(x) {
            *sigma += predicted - xi;
        }
        Ok(Command {
            u_nom,
            u_ism,
            s,
            ..nominal
        })
    }

    fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        // The nominal integral predicts with the model the filter now believes.
        self.model.assign(model);
        self.inner.follow(model, input_bias)
    }
}
