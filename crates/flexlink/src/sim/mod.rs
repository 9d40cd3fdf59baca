//! Simulation: the true plant integrated by RK4 under a sampled controller.

mod disturbance;
mod input_profile;
pub mod interrupt;
mod plant_change;
mod segment;
mod signals;
mod stepper;

use thiserror::Error;

use crate::control::{Command, ControlError, Controller};
use crate::model::{FlexibleLink, ModelError};
pub use disturbance::{Disturbance, DisturbanceSignal};
pub use input_profile::{InputProfile, MAX_PROFILE_ROWS, ProfileError};
pub use plant_change::PlantChange;
pub use signals::{COMMAND_SIGNALS, Column, closed_loop_columns, open_loop_columns, state_columns};
pub(crate) use signals::{channel_unit_and_meaning, state_unit_and_meaning};
pub use stepper::PlantStepper;

/// Default bound on `|x_i|` beyond which a run counts as diverged.
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e3;

/// Time grid and the divergence guard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Integration step = control sample time (s).
    pub step_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// A run stops with an error once any `|x_i|` exceeds this.
    pub divergence_bound: f64,
}

/// Most integration steps in one run: the trajectory is kept in memory (about 100
/// bytes a step), so the count is checked before anything is allocated.
pub const MAX_STEPS: f64 = 5e6;

impl SimSettings {
    /// The number of steps, `duration_s / step_s` rounded.
    pub fn n_steps(&self) -> usize {
        (self.duration_s / self.step_s).round() as usize
    }

    /// A positive finite step, a duration of at least one step, at most
    /// [`MAX_STEPS`] steps, and a positive divergence bound.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |reason: String| Err(SimError::InvalidSettings { reason });
        if !(self.step_s.is_finite() && self.step_s > 0.0) {
            return bad(format!(
                "step_s must be positive and finite, got {:?}",
                self.step_s
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s >= self.step_s) {
            return bad(format!(
                "duration_s must be finite and at least one step, got {:?}",
                self.duration_s
            ));
        }
        let steps = self.duration_s / self.step_s;
        if steps.is_nan() || steps.round() > MAX_STEPS {
            return bad(format!(
                "duration_s / step_s = {steps:.3e} steps exceeds the limit {MAX_STEPS:e}"
            ));
        }
        if !(self.divergence_bound.is_finite() && self.divergence_bound > 0.0) {
            return bad(format!(
                "divergence_bound must be positive and finite, got {:?}",
                self.divergence_bound
            ));
        }
        Ok(())
    }
}

/// Why a simulation stopped early.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The time grid or the guard is unusable.
    #[error("invalid simulation settings: {reason}")]
    InvalidSettings {
        /// Which setting, and why.
        reason: String,
    },
    /// A state left the divergence bound or went non-finite.
    #[error("simulation diverged at t = {t_s:.4} s: {reason}")]
    Diverged {
        /// When (s).
        t_s: f64,
        /// Which state, and by how much.
        reason: String,
    },
    /// The controller's step failed.
    #[error("controller failed at t = {t_s:.4} s: {source}")]
    Control {
        /// When (s).
        t_s: f64,
        /// Why.
        source: ControlError,
    },
    /// The run was asked to stop ([`interrupt::request`], Ctrl-C at a door).
    #[error("interrupted at t = {t_s:.4} s")]
    Interrupted {
        /// When (s).
        t_s: f64,
    },
    /// The plant's dynamics could not be evaluated.
    #[error("plant failed at t = {t_s:.4} s: {source}")]
    Plant {
        /// When (s).
        t_s: f64,
        /// Why.
        source: ModelError,
    },
}

/// A logged run: one row per sample `k = 0..=N`, the command being the one applied
/// from `t_k` to `t_{k+1}` (the last row's command is computed but not applied).
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// States per sample: `2 (1 + modes)`, `[theta, q_1..q_N, theta_dot, q_dot_1..]`.
    pub n_states: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Row-major states, `n_states` per sample.
    pub states: Vec<f64>,
    /// Nominal (MPC or baseline) command, in the plant's input unit (N m or V).
    pub u_nom: Vec<f64>,
    /// Sliding-mode correction (input unit; 0 without the layer).
    pub u_ism: Vec<f64>,
    /// Command applied to the plant, `u_nom + u_ism` after saturation (input unit).
    pub u: Vec<f64>,
    /// Matched disturbance torque added at the hub (N m).
    pub disturbance: Vec<f64>,
    /// Integral sliding variable `s` (rad/s; 0 without the layer).
    pub s: Vec<f64>,
    /// Tip deflection `w(L) = sum phi_i(L) q_i` (m).
    pub tip_deflection: Vec<f64>,
    /// Mechanical energy `T + V` of the plant (J).
    pub energy: Vec<f64>,
    /// Largest slack of the soft output constraints (0 without).
    pub slack: Vec<f64>,
    /// Whether a constraint of the MPC move was binding.
    pub constraint_active: Vec<bool>,
    /// The controller's state estimate, row-major, `n_estimate` per sample (empty
    /// without an estimator).
    pub estimates: Vec<f64>,
    /// Estimated states per sample (0 without an estimator).
    pub n_estimate: usize,
    /// The rig's channels the controller read, row-major, one value per channel per
    /// sample (empty when it read the state).
    pub measurements: Vec<f64>,
    /// The channels' names, in order (empty when it read the state).
    pub measurement_names: Vec<&'static str>,
    /// The adapted keys' estimates (`[estimator] adapt`), row-major: per sample, each
    /// key's estimate then its standard deviation (empty without).
    pub parameters: Vec<f64>,
    /// The adapted keys, in order.
    pub parameter_names: Vec<String>,
    /// Their units.
    pub parameter_units: Vec<&'static str>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the run has no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state at sample `k`.
    pub fn state(&self, k: usize) -> &[f64] {
        &self.states[k * self.n_states..(k + 1) * self.n_states]
    }

    /// State component `i` over time.
    pub fn component(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.states.iter().skip(i).step_by(self.n_states).copied()
    }

    /// The hub angle over time (rad).
    pub fn theta(&self) -> Vec<f64> {
        self.component(0).collect()
    }

    /// Channel `i` of the measurement over time (empty when the state was read).
    pub fn measurement_component(&self, i: usize) -> Vec<f64> {
        let m = self.measurement_names.len();
        if m == 0 {
            return Vec::new();
        }
        self.measurements
            .iter()
            .skip(i)
            .step_by(m)
            .copied()
            .collect()
    }

    /// The first modal coordinate.
    pub fn q(&self) -> Vec<f64> {
        self.component(1).collect()
    }

    /// Component `i` of the controller's estimate over time (empty without one).
    pub fn estimate_component(&self, i: usize) -> Vec<f64> {
        if self.n_estimate == 0 {
            return Vec::new();
        }
        self.estimates
            .iter()
            .skip(i)
            .step_by(self.n_estimate)
            .copied()
            .collect()
    }

    /// Adapted key `k`'s estimates and standard deviations over the run (empty without
    /// `[estimator] adapt`).
    pub fn parameter_component(&self, k: usize) -> (Vec<f64>, Vec<f64>) {
        let stride = 2 * self.parameter_names.len();
        if stride == 0 {
            return (Vec::new(), Vec::new());
        }
        let take = |offset: usize| -> Vec<f64> {
            self.parameters
                .iter()
                .skip(2 * k + offset)
                .step_by(stride)
                .copied()
                .collect()
        };
        (take(0), take(1))
    }

    /// Log the adapted keys' estimates of one sample (nothing without any); the first
    /// call names them and reserves `samples` rows.
    pub fn push_parameters(&mut self, p: Option<crate::control::Parameters<'_>>, samples: usize) {
        let Some(p) = p else { return };
        if self.parameter_names.is_empty() {
            self.parameter_names = p.names.to_vec();
            self.parameter_units = p.units.to_vec();
            self.parameters.reserve(samples * 2 * p.names.len());
        }
        for (v, s) in p.values.iter().zip(p.std) {
            self.parameters.push(*v);
            self.parameters.push(*s);
        }
    }

    /// Log one sample: the time, the plant's state, the command applied from it, the
    /// disturbance (what `simulate` records; the rig emulator records the same).
    pub fn push(&mut self, t: f64, x: &[f64], cmd: &Command, d: f64, plant: &FlexibleLink) {
        self.t.push(t);
        self.states.extend_from_slice(x);
        self.u_nom.push(cmd.u_nom);
        self.u_ism.push(cmd.u_ism);
        self.u.push(cmd.torque());
        self.disturbance.push(d);
        self.s.push(cmd.s);
        self.slack.push(cmd.slack);
        self.constraint_active.push(cmd.constraint_active);
        self.tip_deflection.push(plant.tip_deflection(x));
        self.energy.push(plant.energy(x));
    }
}

/// Simulate `plant` from `x0` under `controller` with `disturbance` added to the
/// torque. `progress` is called with the number of steps done, every 1000 steps.
pub fn simulate(
    plant: &FlexibleLink,
    controller: &mut dyn Controller,
    disturbance: &mut DisturbanceSignal,
    x0: &[f64],
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize),
) -> Result<Trajectory, SimError> {
    let mut log = Trajectory::default();
    simulate_into(
        plant,
        controller,
        disturbance,
        x0,
        settings,
        progress,
        &mut log,
    )?;
    Ok(log)
}

/// [`simulate`], logging into `log`: when the run fails, `log` holds every sample up to
/// the failure (for a failed run's report).
pub fn simulate_into(
    plant: &FlexibleLink,
    controller: &mut dyn Controller,
    disturbance: &mut DisturbanceSignal,
    x0: &[f64],
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize),
    log: &mut Trajectory,
) -> Result<(), SimError> {
    settings.validate()?;
    // Checks the initial state (length, bound) before anything is allocated for it.
    let mut plant_state = PlantStepper::new(plant.clone(), x0, settings.divergence_bound)?
        .with_changes(disturbance.plant_changes())?;
    let n = plant.n_states();
    let steps = settings.n_steps();
    *log = Trajectory {
        n_states: n,
        ..Trajectory::default()
    };
    for v in [
        &mut log.t,
        &mut log.u_nom,
        &mut log.u_ism,
        &mut log.u,
        &mut log.disturbance,
        &mut log.s,
        &mut log.tip_deflection,
        &mut log.energy,
        &mut log.slack,
    ] {
        v.reserve(steps + 1);
    }
    log.constraint_active.reserve(steps + 1);
    log.states.reserve((steps + 1) * n);

    let dt = settings.step_s;
    let k_u = plant.coefficients().actuator.torque_per_input;
    for k in 0..=steps {
        let t = k as f64 * dt;
        if interrupt::requested() {
            return Err(SimError::Interrupted { t_s: t });
        }
        let x = plant_state.state();
        let cmd = controller
            .control(t, x)
            .map_err(|source| SimError::Control { t_s: t, source })?;
        let d = disturbance.sample(k);
        if !cmd.torque().is_finite() {
            return Err(SimError::Diverged {
                t_s: t,
                reason: format!(
                    "the controller returned a non-finite torque {}",
                    cmd.torque()
                ),
            });
        }
        log.push(t, x, &cmd, d, plant_state.plant());
        if let Some(e) = controller.estimate() {
            if log.n_estimate == 0 {
                log.n_estimate = e.len();
                log.estimates.reserve((steps + 1) * e.len());
            }
            log.estimates.extend_from_slice(e);
        }
        if let Some((names, y)) = controller.measurement() {
            if log.measurement_names.is_empty() {
                log.measurement_names = names.to_vec();
                log.measurements.reserve((steps + 1) * y.len());
            }
            log.measurements.extend_from_slice(y);
        }
        log.push_parameters(controller.parameters(), steps + 1);
        if k == steps {
            break;
        }
        // The disturbance is a torque; a voltage-driven plant takes it as the voltage
        // that would give it at stall (exactly `d` for a torque input, k_u = 1).
        plant_state.step(cmd.torque() + d / k_u, dt, t, (k + 1) as f64 * dt)?;
        if (k + 1) % 1000 == 0 {
            progress(k + 1);
        }
    }
    Ok(())
}
