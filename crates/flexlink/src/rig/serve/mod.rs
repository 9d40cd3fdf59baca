//! `flexlink rig`: the scenario's controller served over the rig protocol. The rig is
//! the clock: each measurement packet from the peer is answered with the command for
//! it. The first sender becomes the peer (or only the one named); anyone else's
//! datagrams are dropped and counted, rejected packets never reach the controller, and
//! the loop stops when the rig ends the experiment, the duration is reached, the
//! watchdog sees no valid measurement for too long, the controller fails, or an
//! interrupt is requested — answering "stopped" each time.

mod config;
mod log;
mod server;
mod session;
mod stop;

pub use config::{DEFAULT_FIRST_PACKET_S, MAX_WATCHDOG, ServeConfig};
pub use log::RigLog;
pub use server::{ServeReport, Server};
pub use stop::StopReason;
