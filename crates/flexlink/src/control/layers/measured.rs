//! The controller from measurements: an estimator turns the rig's channels `y` into a
//! state, the controller stack acts on it. [`Measured`] is what a rig drives (from
//! Rust, Python, C or FMI); [`Observed`] puts simulated sensors in front of it, so that
//! a simulation can hand it the true state.

use super::SampleClock;
use crate::control::{Command, ControlError, Controller, Estimator};
use crate::model::FlexibleLink;
use crate::sensors::{MAX_CHANNELS, SensorConfig, SensorSet};

/// An estimator feeding a controller stack: `(t, y)` in, the command out.
pub struct Measured<C> {
    inner: C,
    estimator: Estimator,
    names: Vec<&'static str>,
    input_unit: &'static str,
    applied: Option<f64>,
    clock: SampleClock,
}

impl<C: Controller> Measured<C> {
    /// `inner` acting on the estimate of `estimator`, whose channels are `names` (empty
    /// for a full-state measurement); `input_unit` is the plant's input unit.
    pub fn new(
        inner: C,
        estimator: Estimator,
        names: Vec<&'static str>,
        input_unit: &'static str,
    ) -> Self {
        Measured {
            inner,
            estimator,
            names,
            input_unit,
            applied: None,
            clock: SampleClock::default(),
        }
    }

    /// The channels of `y`, in order (empty: `y` is the full state).
    pub fn measurement_names(&self) -> &[&'static str] {
        &self.names
    }

    /// How many values `y` has.
    pub fn measurement_len(&self) -> usize {
        self.estimator.measurement_len(self.names.len())
    }

    /// The unit of the command: `"N m"` or `"V"`.
    pub fn input_unit(&self) -> &'static str {
        self.input_unit
    }

    /// Whether a sample at `t_s` may come next ([`SampleClock::check`]): a door checks
    /// it to refuse the input without failing the controller.
    pub fn check_time(&self, t_s: f64) -> Result<(), ControlError> {
        self.clock.check(t_s)
    }

    /// The command for the measurement `y` read at `t_s`. A `t_s` not after the last
    /// sample's, or a `y` of the wrong length or with a non-finite value, is refused
    /// before it reaches the estimator.
    pub fn step_measured(&mut self, t_s: f64, y: &[f64]) -> Result<Command, ControlError> {
        let expected = self.measurement_len();
        if y.len() != expected {
            return Err(ControlError::Measurement {
                reason: format!("y has {} values, expected {expected}", y.len()),
            });
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::Measurement {
                reason: format!("y[{i}] is not finite ({})", y[i]),
            });
        }
        self.clock.advance(t_s)?;
        self.estimator.reset_due(t_s);
        self.estimator.step(y, self.applied)?;
        if let Some(adaptive) = self.estimator.adaptive() {
            self.inner.follow(adaptive.model(), adaptive.input_bias());
        }
        let cmd = self.inner.control(t_s, self.estimator.estimate())?;
        self.applied = Some(cmd.torque());
        Ok(cmd)
    }

    /// Tell the estimator and the controller stack the arm is now `model` (an oracle's
    /// knowledge; an adapting estimator keeps its own).
    pub fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        self.estimator.follow(model);
        self.inner.follow(model, input_bias);
    }

    /// The adapted keys' estimates, when the estimator adapts any.
    pub fn parameters(&self) -> Option<crate::control::Parameters<'_>> {
        self.estimator
            .adaptive()
            .map(|a| crate::control::Parameters {
                names: a.parameter_names(),
                units: a.parameter_units(),
                values: a.parameters(),
                std: a.parameter_std(),
            })
    }

    /// Return the adapted keys' covariance to its start before the next sample (the
    /// arm is known to have changed: a payload picked up); `false` when no key is
    /// adapted.
    pub fn reset_adaptation(&mut self) -> bool {
        self.estimator.reset_adaptation()
    }

    /// The state the controller acted on, when it was estimated.
    pub fn estimate(&self) -> Option<&[f64]> {
        self.estimator
            .estimates()
            .then(|| self.estimator.estimate())
    }
}

/// Simulated sensors in front of a [`Measured`] controller: a controller of the true
/// state, as a simulation needs.
pub struct Observed<C> {
    sensors: SensorSet,
    measured: Measured<C>,
    y: [f64; MAX_CHANNELS],
}

impl<C: Controller> Observed<C> {
    /// The sensors of `cfg` on the true `plant`, read by `measured`.
    pub fn new(measured: Measured<C>, cfg: &SensorConfig, plant: &FlexibleLink) -> Self {
        Observed {
            sensors: SensorSet::new(cfg, plant),
            measured,
            y: [0.0; MAX_CHANNELS],
        }
    }
}

impl<C: Controller> Controller for Observed<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        self.sensors.measure(x, &mut self.y);
        let m = self.sensors.len();
        self.measured.step_measured(t_s, &self.y[..m])
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.measured.estimate()
    }

    fn parameters(&self) -> Option<crate::control::Parameters<'_>> {
        self.measured.parameters()
    }

    fn reset_adaptation(&mut self) -> bool {
        self.measured.reset_adaptation()
    }

    fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        self.measured.follow(model, input_bias)
    }

    fn measurement(&self) -> Option<(&[&'static str], &[f64])> {
        Some((
            self.measured.measurement_names(),
            &self.y[..self.sensors.len()],
        ))
    }
}
