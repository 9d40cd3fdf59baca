//! The fields of a rig request that an error is about, named by the core and spelled by
//! each door (`--watchdog-ms` on the command line, `watchdog_ms=` in Python).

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
