//! The way to a real arm: the rig protocol's datagrams, the server that answers a rig
//! with the scenario's controller (`flexlink rig`), and the emulator that plays the
//! scenario's plant as a rig (`flexlink emulate`), in lockstep or paced on the wall
//! clock with faults injected on purpose.

mod clock;
mod emulate;
mod faults;
mod field;
mod paced;
mod period;
mod play;
pub mod protocol;
mod realtime;
mod safety;
mod serve;
mod socket;
mod timing;

pub use clock::sleep_until;
pub use emulate::{EmulateConfig, MAX_ANSWER_TIMEOUT, emulate};
pub use faults::{FAULT_KINDS, Fault};
pub use field::RigField;
pub use paced::{MAX_LATENCY_US, PacedConfig, PacedTiming, emulate_paced};
pub use period::{PeriodWatch, sample_period};
pub use play::{Player, RigController};
pub use realtime::{FIFO_PRIORITY, Granted, request as request_realtime};
pub use serve::{
    DEFAULT_FIRST_PACKET_S, MAX_WATCHDOG, RigLog, ServeConfig, ServeReport, Server, StopReason,
};
pub use socket::RECEIVE_BUFFER_S;
pub use timing::{LoopTiming, Quantiles};

/// Whether a receive error only means that nothing arrived in time (or a signal woke
/// the call): the loop goes on.
pub(crate) fn nothing_yet(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::TimedOut
            | std::io::ErrorKind::Interrupted
    )
}

/// Why a rig loop could not run or stopped with an error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// The scenario or the settings cannot make a loop.
    #[error("rig setup: {0}")]
    Setup(String),
    /// A field of the request is unusable.
    #[error("{}: {reason}", field.spelled(crate::names::Door::Rust))]
    Field {
        /// The field.
        field: RigField,
        /// Why.
        reason: String,
    },
    /// A socket failed.
    #[error("network: {0}")]
    Io(String),
    /// The plant diverged or failed (the emulator).
    #[error("plant: {0}")]
    Plant(String),
    /// The controller did not answer a sample in time (lockstep emulation).
    #[error("the controller did not answer sample {seq} (t = {t_s} s) in time")]
    NoAnswer {
        /// The sample.
        seq: u64,
        /// Its time.
        t_s: f64,
    },
    /// The controller said it stopped.
    #[error("the controller stopped at t = {t_s} s")]
    Stopped {
        /// When.
        t_s: f64,
    },
    /// The rig stopped itself: no answer for more than `hold_samples` samples in a row,
    /// then its stop ramp ran to zero and it ended the experiment.
    #[error(
        "the rig stopped itself at t = {t_s} s: no answer for more than {hold_samples} \
         samples in a row (its watchdog, `[safety] hold_samples`); the command was ramped \
         to zero and the experiment ended"
    )]
    RigStopped {
        /// When the rig's stop began.
        t_s: f64,
        /// The samples it held the last command.
        hold_samples: usize,
    },
    /// An interrupt was requested.
    #[error("interrupted at t = {t_s} s")]
    Interrupted {
        /// When.
        t_s: f64,
    },
}

impl RigError {
    pub(crate) fn field(field: RigField, reason: impl Into<String>) -> RigError {
        RigError::Field {
            field,
            reason: reason.into(),
        }
    }

    /// The error as `door` spells its field (`--duration` on the command line).
    pub fn spelled(&self, door: crate::names::Door) -> String {
        match self {
            RigError::Field { field, reason } => format!("{}: {reason}", field.spelled(door)),
            other => other.to_string(),
        }
    }
}
