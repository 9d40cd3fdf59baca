//! The true plant changing during a run (`[[disturbance]] kind = "payload-step"`): the
//! arm picks up a payload, and only the plant knows — the controller's model stays.
//!
//! The assumed modes are the bare beam's and a tip body only adds to the mass matrices,
//! so the state keeps its meaning across the change: the angles, modal coordinates and
//! their rates carry over (the payload joins at the tip's velocity).

use crate::model::FlexibleLink;

/// From `t_s` on, the plant is `plant`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantChange {
    /// When (s): the first step integrated from a sample at or after it uses `plant`.
    pub t_s: f64,
    /// The plant from then on.
    pub plant: FlexibleLink,
}

/// Whether the step from `t_s` (of length `dt`) starts at or after `change`.
pub(super) fn is_due(change: &PlantChange, t_s: f64, dt: f64) -> bool {
    // A sample time is `k dt`; a change at a sample's time belongs to that sample.
    change.t_s <= t_s + 1e-9 * dt
}
