//! The controller stack a scenario describes: nominal controller, sliding-mode layer,
//! saturation, then the estimator (or the reduced measurement of a smaller model).

use super::{Scenario, nominal_controller};
use crate::control::{Command, ControlError, Controller, Observed, Saturated, SlidingModeLayer};
use crate::model::MAX_STATES;

impl Scenario {
    /// The controller stack this scenario describes, on the controller's model.
    pub fn controller(&self) -> Result<Box<dyn Controller + Send>, ControlError> {
        let nominal = nominal_controller(&self.controller_choice, &self.model, &self.ampc)?;
        let mut stack: Box<dyn Controller + Send> = match &self.ism {
            None => nominal,
            Some(cfg) => Box::new(SlidingModeLayer::new(
                nominal,
                self.model.clone(),
                cfg.clone(),
            )?),
        };
        if let Some(limit) = self.torque_limit_nm {
            stack = Box::new(Saturated::new(stack, limit));
        }
        if let Some(cfg) = &self.estimator {
            // The sensors see the true plant (all its modes); the filter runs on the model.
            return Ok(Box::new(Observed::new(
                stack,
                self.model.clone(),
                &self.plant,
                cfg,
            )?));
        }
        if self.model.n_modes() < self.plant.n_modes() {
            Ok(Box::new(ReducedMeasurement {
                inner: stack,
                plant_modes: self.plant.n_modes(),
                model_modes: self.model.n_modes(),
                buffer: [0.0; MAX_STATES],
            }))
        } else {
            Ok(stack)
        }
    }
}

/// The plant's state seen by a model of fewer modes: `theta`, the first modes, and
/// their rates.
pub(super) fn project_state(
    x: &[f64],
    plant_modes: usize,
    model_modes: usize,
) -> [f64; MAX_STATES] {
    let mut out = [0.0; MAX_STATES];
    let (pp, pm) = (plant_modes + 1, model_modes + 1);
    out[..pm].copy_from_slice(&x[..pm]);
    out[pm..2 * pm].copy_from_slice(&x[pp..pp + pm]);
    out
}

/// A controller designed on fewer modes than the plant has: it measures `theta`, the
/// first modes and their rates (the unmodelled modes spill over).
struct ReducedMeasurement {
    inner: Box<dyn Controller + Send>,
    plant_modes: usize,
    model_modes: usize,
    buffer: [f64; MAX_STATES],
}

impl Controller for ReducedMeasurement {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        self.buffer = project_state(x, self.plant_modes, self.model_modes);
        let n = 2 * (self.model_modes + 1);
        self.inner.control(t_s, &self.buffer[..n])
    }
}
