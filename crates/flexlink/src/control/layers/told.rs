//! The oracle of an adaptation study: a controller stack told each change of the true
//! plant at the moment it happens (`[controller] oracle = true`), so that its model is
//! always the plant's. What a self-calibrating controller can at best reach.

use crate::control::{Command, ControlError, Controller, Parameters};
use crate::model::FlexibleLink;

/// `inner`, told `changes` (each the controller's model from that time on, in time
/// order) at the first sample at or after their time.
pub struct ToldChanges<C> {
    inner: C,
    changes: Vec<(f64, FlexibleLink)>,
    next: usize,
}

impl<C: Controller> ToldChanges<C> {
    /// `changes`: `(t_s, model)`, sorted by time.
    pub fn new(inner: C, changes: Vec<(f64, FlexibleLink)>) -> Self {
        ToldChanges {
            inner,
            changes,
            next: 0,
        }
    }
}

impl<C: Controller> Controller for ToldChanges<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        // The plant changes for the step integrated from the first sample at or after
        // the change's time: the command of that sample is the first on the new arm.
        while let Some((at, model)) = self.changes.get(self.next) {
            if t_s < *at {
                break;
            }
            self.inner.follow(model, 0.0);
            self.next += 1;
        }
        self.inner.control(t_s, x)
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn measurement(&self) -> Option<(&[&'static str], &[f64])> {
        self.inner.measurement()
    }

    fn parameters(&self) -> Option<Parameters<'_>> {
        self.inner.parameters()
    }

    fn reset_adaptation(&mut self) -> bool {
        self.inner.reset_adaptation()
    }
}
