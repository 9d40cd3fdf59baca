//! SIGINT and SIGTERM as a stop request for the rig loops: the handler only stores an
//! atomic flag (async-signal-safe), which the loops poll every sample.

use std::sync::atomic::{AtomicI32, Ordering};

/// The last signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    RECEIVED.store(signal, Ordering::Relaxed);
    flexlink::sim::interrupt::request();
}

/// Route SIGINT and SIGTERM to the stop request.
pub fn install() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores atomics, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// The exit code a signal asks for (128 + its number: 130 for SIGINT, 143 for SIGTERM).
pub fn exit_code() -> u8 {
    match RECEIVED.load(Ordering::Relaxed) {
        0 => 130,
        s => (128 + s).clamp(0, 255) as u8,
    }
}
