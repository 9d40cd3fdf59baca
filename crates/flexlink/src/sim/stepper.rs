//! The plant advanced under a held torque, with the guards every door shares: the same
//! RK4 step and the same divergence check for `simulate`, the FMI plant unit and (when
//! it exists) the rig emulator, so that the doors behave alike on the same input.

use super::plant_change::is_due;
use super::{PlantChange, SimError};
use crate::model::FlexibleLink;
use crate::numerics::Rk4;

/// The true plant's state and its integrator.
#[derive(Debug, Clone)]
pub struct PlantStepper {
    plant: FlexibleLink,
    x: Vec<f64>,
    rk: Rk4,
    divergence_bound: f64,
    /// The plant's changes not yet applied, the next last.
    pending: Vec<PlantChange>,
}

impl PlantStepper {
    /// The plant at `x0`; refused when `x0` has the wrong length, or an entry is not
    /// finite or beyond `divergence_bound` (scenario key `divergence_bound`).
    pub fn new(plant: FlexibleLink, x0: &[f64], divergence_bound: f64) -> Result<Self, SimError> {
        if x0.len() != plant.n_states() {
            return Err(SimError::InvalidSettings {
                reason: format!(
                    "the initial state has {} entries, the plant {} states",
                    x0.len(),
                    plant.n_states()
                ),
            });
        }
        check_bounded(&plant, x0, divergence_bound, 0.0)?;
        let n = plant.n_states();
        Ok(PlantStepper {
            plant,
            x: x0.to_vec(),
            rk: Rk4::new(n),
            divergence_bound,
            pending: Vec::new(),
        })
    }

    /// The plant changing as `changes` say (in time order); each must have the plant's
    /// states.
    pub fn with_changes(mut self, changes: &[PlantChange]) -> Result<Self, SimError> {
        if let Some(c) = changes.iter().find(|c| c.plant.n_states() != self.x.len()) {
            return Err(SimError::InvalidSettings {
                reason: format!(
                    "the plant changing at t = {} s has {} states, the plant {}",
                    c.t_s,
                    c.plant.n_states(),
                    self.x.len()
                ),
            });
        }
        self.pending = changes.iter().rev().cloned().collect();
        Ok(self)
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The plant.
    pub fn plant(&self) -> &FlexibleLink {
        &self.plant
    }

    /// One RK4 step of `dt` under the torque `tau` (N m), from time `t_s` to `t_next_s`
    /// (the times name the failure), on the plant as changed by then. The state is checked after the step: non-finite or
    /// beyond the bound is [`SimError::Diverged`].
    pub fn step(&mut self, tau: f64, dt: f64, t_s: f64, t_next_s: f64) -> Result<(), SimError> {
        while let Some(change) = self.pending.pop_if(|c| is_due(c, t_s, dt)) {
            self.plant = change.plant;
        }
        let plant = &self.plant;
        self.rk
            .step(&mut self.x, dt, |state, dot| {
                plant.dynamics(state, tau, dot)
            })
            .map_err(|source| SimError::Plant { t_s, source })?;
        check_bounded(plant, &self.x, self.divergence_bound, t_next_s)
    }
}

fn check_bounded(plant: &FlexibleLink, x: &[f64], bound: f64, t_s: f64) -> Result<(), SimError> {
    match x.iter().position(|v| !v.is_finite() || v.abs() > bound) {
        None => Ok(()),
        Some(i) => {
            let name = &plant.state_names()[i];
            let reason = if x[i].is_finite() {
                format!(
                    "|{name}| = {:.3e} exceeds the divergence bound {bound:e} (scenario key `divergence_bound`)",
                    x[i].abs()
                )
            } else {
                format!("{name} is not finite")
            };
            Err(SimError::Diverged { t_s, reason })
        }
    }
}
