//! `[controller] delay_samples = d`: the command computed from the measurement at `t_k`
//! is applied from `t_{k+d}` (what a fixed-step Jacobi co-simulation master, or a rig
//! that answers one sample late, does). Until then the zero command is applied. The
//! layer wraps the whole stack: the controller does not know its commands are late.

use crate::control::{Command, ControlError, Controller};

/// Most samples of command delay.
pub const MAX_DELAY_SAMPLES: usize = 1000;

/// A controller whose commands reach the plant `d` samples late.
pub struct Delayed<C> {
    inner: C,
    queue: Vec<Command>,
    count: usize,
}

impl<C: Controller> Delayed<C> {
    /// `inner`'s commands, delayed by `samples` (at least 1; at most
    /// [`MAX_DELAY_SAMPLES`], checked by the scenario).
    pub fn new(inner: C, samples: usize) -> Self {
        Delayed {
            inner,
            queue: vec![Command::default(); samples.max(1)],
            count: 0,
        }
    }
}

impl<C: Controller> Controller for Delayed<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let now = self.inner.control(t_s, x)?;
        let slot = self.count % self.queue.len();
        let due = std::mem::replace(&mut self.queue[slot], now);
        self.count += 1;
        Ok(due)
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn measurement(&self) -> Option<(&[&'static str], &[f64])> {
        self.inner.measurement()
    }

    fn follow(&mut self, model: &crate::model::FlexibleLink, input_bias: f64) {
        self.inner.follow(model, input_bias)
    }

    fn parameters(&self) -> Option<crate::control::Parameters<'_>> {
        self.inner.parameters()
    }

    fn reset_adaptation(&mut self) -> bool {
        self.inner.reset_adaptation()
    }
}
