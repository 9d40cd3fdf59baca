//! The safety monitor of a served rig: the scenario's `[safety]` limits (as data in
//! `scenario/safety.rs`) applied to every answered sample whatever the controller says —
//! the rig's clock against the sample time, the state's fences and rates, the command's
//! clip, and the stop ramp once a limit is crossed.

use super::period::PeriodWatch;
use crate::scenario::{SafeStop, SafetyLimits, Scenario, Trip};

/// The limits of one serving, with the rig's clock watched and the encoder's channel
/// found (the fence a played experiment without an estimate can still check).
pub(crate) struct SafetyMonitor<'a> {
    limits: SafetyLimits,
    clock: PeriodWatch,
    encoder: Option<usize>,
    scenario: &'a Scenario,
}

impl<'a> SafetyMonitor<'a> {
    /// The monitor of `scenario` for a rig whose channels are `names`.
    pub(crate) fn new(scenario: &'a Scenario, names: &[String]) -> SafetyMonitor<'a> {
        let limits = scenario.safety_limits();
        SafetyMonitor {
            clock: PeriodWatch::new(scenario.settings.step_s, limits.period),
            encoder: names.iter().position(|n| n == "encoder"),
            limits,
            scenario,
        }
    }

    /// Every valid sample's stamp, watched against the sample time (a trip when the
    /// rig's clock runs at another rate).
    pub(crate) fn observe_clock(&mut self, seq: u64, t_s: f64) -> Option<Trip> {
        self.clock.observe(seq, t_s)
    }

    /// The command as sent, within the command clip.
    pub(crate) fn clip(&self, u: f64) -> f64 {
        self.limits.clip(u)
    }

    /// How a crossing stops the rig.
    pub(crate) fn stop(&self) -> SafeStop {
        self.limits.stop
    }

    /// The limits on the state the controller acted on — its estimate, or the
    /// measurement itself when it is the full state, or else the encoder's angle — after
    /// the rig's clock (`wrong_rate`, from [`SafetyMonitor::observe_clock`]).
    pub(crate) fn check(
        &self,
        wrong_rate: Option<Trip>,
        estimate: Option<&[f64]>,
        y: &[f64],
    ) -> Option<Trip> {
        let s = self.scenario;
        wrong_rate.or_else(|| match estimate {
            Some(x) => self.limits.check(x, &s.model),
            None if y.len() == s.plant.n_states() => self.limits.check(y, &s.plant),
            None => self.encoder.and_then(|i| self.limits.check_angle(y[i])),
        })
    }

    /// The share of the command the stop ramp still sends at rig time `t_s`, a stop
    /// having begun at `began`; `None` once it has reached zero.
    pub(crate) fn ramp_left(&self, t_s: f64, began: f64) -> Option<f64> {
        let ramp = match self.limits.stop {
            SafeStop::Ramp(r) => r,
            SafeStop::Zero => 0.0,
        };
        let left = if ramp > 0.0 {
            1.0 - (t_s - began) / ramp
        } else {
            0.0
        };
        (left > 0.0).then_some(left)
    }
}
