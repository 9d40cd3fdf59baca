//! A request to stop every run in the process at its next step: what Ctrl-C at a door
//! (a Python call, later the real-time loop) asks for. Process-wide on purpose, as a
//! signal is: the runs check it once per step (one relaxed atomic load) and stop with
//! [`super::SimError::Interrupted`].

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Ask every run to stop at its next step.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraw the request (when the interrupted call has returned).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
