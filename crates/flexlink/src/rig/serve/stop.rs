//! Why a served rig stopped, and whether it is a safety stop.

use super::super::period;
use crate::scenario::{Limit, Trip};

/// Why the loop stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The rig sent a negative `seq`.
    RigEnded,
    /// The sample at `duration_s` was answered.
    Duration,
    /// No valid measurement for longer than the watchdog.
    Watchdog,
    /// The controller's step failed (the message).
    ControllerFailed(String),
    /// An interrupt was requested (SIGINT, SIGTERM).
    Interrupted,
    /// No valid measurement arrived within `first_packet` of the start.
    NoRig,
    /// A `[safety]` limit was crossed at sample `sample` (rig time `t_s`).
    Safety {
        /// Which limit, its value and the limit.
        trip: Trip,
        /// When.
        t_s: f64,
        /// The sample.
        sample: usize,
    },
}

impl StopReason {
    /// In a few words, for `safety.json`.
    pub fn describe(&self) -> String {
        match self {
            StopReason::RigEnded => "the rig ended the experiment".into(),
            StopReason::Duration => "the duration was reached".into(),
            StopReason::Watchdog => "watchdog: no valid measurement in time".into(),
            StopReason::ControllerFailed(e) => format!("the controller failed: {e}"),
            StopReason::Interrupted => "interrupted".into(),
            StopReason::NoRig => "no rig: no valid measurement arrived in time".into(),
            StopReason::Safety { trip, .. } if trip.reason == Limit::SamplePeriod => {
                format!(
                    "safety: {}: {}",
                    trip.reason,
                    period::describe(trip.value, trip.limit)
                )
            }
            StopReason::Safety { trip, .. } => format!(
                "safety: {} = {} crossed {}",
                trip.reason, trip.value, trip.limit
            ),
        }
    }

    /// Whether it is a safety stop (exit 3): a limit, the watchdog, a failed step.
    pub fn is_safety(&self) -> bool {
        matches!(
            self,
            StopReason::Safety { .. } | StopReason::Watchdog | StopReason::ControllerFailed(_)
        )
    }
}
