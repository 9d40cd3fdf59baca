//! A given input profile as a controller: open-loop runs through the closed-loop machinery.

use super::{Command, ControlError, Controller};

/// A constant or time-varying open-loop torque, as a controller.
pub struct OpenLoop<F>(pub F);

impl<F: FnMut(f64) -> f64> Controller for OpenLoop<F> {
    fn control(&mut self, t_s: f64, _x: &[f64]) -> Result<Command, ControlError> {
        Ok(Command {
            u_nom: (self.0)(t_s),
            ..Command::default()
        })
    }
}
