//! Long calls, run so that Ctrl-C reaches them and a forked child can make them: the work
//! goes to a thread of its own (GIL released) while this thread wakes every 50 ms to let
//! Python run its signal handlers; on KeyboardInterrupt the core's runs are asked to
//! stop at their next step, and the call raises as soon as they have. Parallel work runs
//! in a thread pool made for the call: a process forked after an earlier call has none
//! of the parent's pool threads, and would wait on them forever.

use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

use flexlink::sim::interrupt;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often a waiting call looks for a pending signal (the bound is 0.1 s).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// `work()` with the GIL released, interruptible by Ctrl-C; in a fresh rayon pool of the
/// machine's cores when `parallel`.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    parallel: bool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let pool = match parallel {
        true => Some(
            rayon::ThreadPoolBuilder::new()
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start threads: {e}")))?,
        ),
        false => None,
    };
    let (tx, rx) = channel();
    // Behind a mutex so that the closures given to `detach` may borrow it.
    let rx = std::sync::Mutex::new(rx);
    let receive = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        }
    };
    std::thread::scope(|scope| {
        scope.spawn(move || {
            let result = match &pool {
                Some(pool) => pool.install(work),
                None => work(),
            };
            let _ = tx.send(result);
        });
        loop {
            match py.detach(|| receive(Some(SIGNAL_POLL))) {
                Ok(result) => return Ok(result),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        interrupt::request();
                        // The runs stop at their next step; the result is dropped.
                        let _ = py.detach(|| receive(None));
                        interrupt::clear();
                        return Err(signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "the computation ended without a result (an internal error)",
                    ));
                }
            }
        }
    })
}
