//! A schedule of hub-angle setpoints (`[reference] steps`): a move and a return, a
//! staircase. The nominal controller is told each new setpoint at the first sample at or
//! after its time; a shaped reference shapes each step from where it stands.

use crate::control::{Command, ControlError, Controller, Parameters, Tracking};
use crate::model::FlexibleLink;

/// Most steps a schedule may hold.
pub const MAX_REFERENCE_STEPS: usize = 64;

/// One setpoint change of the schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceStep {
    /// When it applies (s).
    pub t_s: f64,
    /// The hub-angle setpoint from then on (rad).
    pub theta_rad: f64,
}

/// `inner` following a schedule of setpoints after its first one.
#[derive(Debug, Clone)]
pub struct ReferenceSteps<C> {
    inner: C,
    steps: Vec<ReferenceStep>,
    next: usize,
}

impl<C: Tracking> ReferenceSteps<C> {
    /// `inner` told each of `steps` (increasing in time) when it is due.
    pub fn new(inner: C, steps: &[ReferenceStep]) -> Self {
        ReferenceSteps {
            inner,
            steps: steps.to_vec(),
            next: 0,
        }
    }
}

impl<C: Tracking> Controller for ReferenceSteps<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        while let Some(step) = self.steps.get(self.next).filter(|s| s.t_s <= t_s) {
            self.inner.set_theta_reference(step.theta_rad);
            self.next += 1;
        }
        self.inner.control(t_s, x)
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        self.inner.follow(model, input_bias)
    }

    fn parameters(&self) -> Option<Parameters<'_>> {
        self.inner.parameters()
    }
}
