//! The controller stack a scenario describes: nominal controller, sliding-mode layer,
//! saturation, then the estimator (or the reduced measurement of a smaller model).

use super::{Scenario, nominal_controller};
use crate::control::{
    Command, ControlError, Controller, Delayed, Estimator, Measured, Observed, Saturated,
    SlidingModeLayer, ToldChanges,
};
use crate::model::MAX_STATES;

/// A controller stack behind a trait object, as every door holds it.
pub type Stack = Box<dyn Controller + Send>;

impl Scenario {
    /// The controller stack this scenario describes, on the controller's model, driven
    /// by the true plant's state: the rig's channels (when the scenario has any) are
    /// simulated on the plant in front of the estimator.
    /// With `[controller] delay_samples = d` its commands reach the plant `d` samples
    /// late, unknown to the controller (its estimator predicts with its own commands):
    /// what a rig answering late, or a fixed-step Jacobi co-simulation (d = 1), does.
    pub fn controller(&self) -> Result<Stack, ControlError> {
        let mut stack = self.undelayed_controller()?;
        if self.oracle && !self.plant_changes.is_empty() {
            stack = Box::new(ToldChanges::new(stack, self.oracle_models()?));
        }
        if self.delay_samples > 0 {
            return Ok(Box::new(Delayed::new(stack, self.delay_samples)));
        }
        Ok(stack)
    }

    /// The controller's model at each plant change: its tip mass the plant's, its
    /// stiffness scaled as the plant's (a drift).
    fn oracle_models(&self) -> Result<Vec<(f64, crate::model::FlexibleLink)>, ControlError> {
        let initial = self.plant.coefficients();
        self.plant_changes
            .iter()
            .map(|change| {
                let mut c = self.model.coefficients().clone();
                let now = change.plant.coefficients();
                c.payload = now.payload;
                for (i, mode) in c.modes.iter_mut().enumerate() {
                    mode.stiffness *= now.modes[i].stiffness / initial.modes[i].stiffness;
                }
                let model = crate::model::FlexibleLink::new(c)?;
                Ok((change.t_s, model))
            })
            .collect()
    }

    fn undelayed_controller(&self) -> Result<Stack, ControlError> {
        let stack = self.state_stack()?;
        if let Some(cfg) = &self.estimator {
            let measured = self.measured_around(stack)?;
            // The sensors see the true plant (all its modes); the filter runs on the model.
            return Ok(Box::new(Observed::new(measured, &cfg.sensors, &self.plant)));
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

    /// The controller a rig drives: the measurement `y` (the scenario's `[sensors]`
    /// channels in order, or the plant's full state without them) in, the command out.
    /// Without `[sensors]`, a bare `[estimator]`'s encoder + tip pair is simulated on
    /// that state inside, as in [`Scenario::controller`]. `delay_samples` is not in it:
    /// the delay is the rig's (or the co-simulation master's), between the command and
    /// the arm.
    pub fn measured_controller(&self) -> Result<Measured<Stack>, ControlError> {
        if !self.sensors_declared {
            let n = self.plant.n_modes();
            let full = Estimator::full_state(n, n);
            let stack = self.undelayed_controller()?;
            return Ok(Measured::new(stack, full, Vec::new(), self.input_unit()));
        }
        let stack = self.state_stack()?;
        self.measured_around(stack)
    }

    fn measured_around(&self, stack: Stack) -> Result<Measured<Stack>, ControlError> {
        let estimator = match &self.estimator {
            Some(cfg) => Estimator::new(cfg, &self.model, self.plant.n_modes())?,
            None => Estimator::full_state(self.plant.n_modes(), self.model.n_modes()),
        };
        // The estimator's channels: the declared [sensors], or a bare [estimator]'s pair.
        let names = self.sensors().map(|s| s.names()).unwrap_or_default();
        Ok(Measured::new(stack, estimator, names, self.input_unit()))
    }

    /// Nominal controller, sliding-mode layer and saturation: the controller of the
    /// model's state.
    fn state_stack(&self) -> Result<Stack, ControlError> {
        let nominal = nominal_controller(
            &self.controller_choice,
            &self.model,
            &self.ampc,
            &self.reference_steps,
        )?;
        let mut stack: Stack = match &self.ism {
            None => nominal,
            Some(cfg) => Box::new(SlidingModeLayer::new(
                nominal,
                self.model.clone(),
                cfg.clone(),
            )?),
        };
        if let Some(limit) = self.input_limit {
            stack = Box::new(Saturated::new(stack, limit));
        }
        Ok(stack)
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

    fn follow(&mut self, model: &crate::model::FlexibleLink, input_bias: f64) {
        self.inner.follow(model, input_bias)
    }
}
