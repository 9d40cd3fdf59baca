//! The fields of a rig request that an error is about, named by the core and spelled by
//! each door (`--watchdog-ms` on the command line, `watchdog_ms=` in Python).

use std::time::Duration;

use super::RigError;
use crate::names::Door;

/// A field of [`super::ServeConfig`], [`super::EmulateConfig`] or [`super::PacedConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigField {
    /// How long to run.
    Duration,
    /// How long a silent rig may stay silent.
    Watchdog,
    /// The share of datagrams lost on purpose.
    Loss,
    /// The latency added on purpose.
    Latency,
    /// How long the emulator waits for one answer.
    AnswerTimeout,
}

impl RigField {
    /// The field as `door` spells it.
    pub fn spelled(self, door: Door) -> &'static str {
        let (rust, cli, python) = match self {
            RigField::Duration => ("duration_s", "--duration", "duration_s="),
            RigField::Watchdog => ("watchdog", "--watchdog-ms", "watchdog_ms="),
            RigField::Loss => ("loss", "--loss", "loss="),
            RigField::Latency => ("latency_us", "--latency-us", "latency_us="),
            RigField::AnswerTimeout => ("answer_timeout", "--answer-timeout-ms", "answer_timeout="),
        };
        match door {
            Door::Rust => rust,
            Door::Cli => cli,
            Door::Python => python,
        }
    }
}

/// A duration to run, when given, that is a positive finite time (s).
pub(crate) fn check_duration(duration_s: Option<f64>) -> Result<(), RigError> {
    match duration_s {
        Some(d) if !(d.is_finite() && d > 0.0) => Err(RigError::field(
            RigField::Duration,
            format!("must be a positive time in seconds, got {d}"),
        )),
        _ => Ok(()),
    }
}

/// A wait of `field` from 1 ms to `most`.
pub(crate) fn check_wait(field: RigField, wait: Duration, most: Duration) -> Result<(), RigError> {
    if (Duration::from_millis(1)..=most).contains(&wait) {
        return Ok(());
    }
    Err(RigError::field(
        field,
        format!(
            "must be 1 to {} ms, got {} ms",
            most.as_millis(),
            wait.as_millis()
        ),
    ))
}
