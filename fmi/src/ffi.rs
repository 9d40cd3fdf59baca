//! The C types of the FMI 2.0 standard (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).

use std::ffi::{CString, c_char, c_int, c_uint, c_void};

/// `fmi2Status`.
pub type Status = c_int;
/// `fmi2OK`.
pub const OK: Status = 0;
/// `fmi2Warning`.
pub const WARNING: Status = 1;
/// `fmi2Discard`.
pub const DISCARD: Status = 2;
/// `fmi2Error`.
pub const ERROR: Status = 3;
/// `fmi2Fatal`.
pub const FATAL: Status = 4;

/// `fmi2Type`: `fmi2ModelExchange = 0`, `fmi2CoSimulation = 1`.
pub const CO_SIMULATION: c_int = 1;

/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Boolean`.
pub type Boolean = c_int;

/// `fmi2CallbackLogger` (variadic; flexlink passes no arguments after the message).
pub type Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    /// The importer's logger.
    pub logger: Option<Logger>,
    /// Unused: flexlink allocates with Rust's allocator.
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// Unused.
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Unused (steps are synchronous).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    /// Passed back to the logger.
    pub component_environment: *mut c_void,
}

/// Where an instance's messages go.
pub struct Log {
    callbacks: Option<CallbackFunctions>,
    instance_name: CString,
    /// `fmi2SetDebugLogging`: also log OK-level messages.
    pub debug: bool,
}

// The environment pointer is the importer's; FMI instances are used from one thread at
// a time, which is all the standard allows.
unsafe impl Send for Log {}

impl Log {
    /// A log through the importer's `callbacks` (none: silent) for `instance_name`.
    pub fn new(callbacks: Option<CallbackFunctions>, instance_name: &str) -> Log {
        Log {
            callbacks,
            instance_name: to_c_string(instance_name),
            debug: false,
        }
    }

    /// Log `message` with `status` (category `logStatusError`, `logStatusWarning` or
    /// `logAll`).
    pub fn log(&self, status: Status, message: &str) {
        if status == OK && !self.debug {
            return;
        }
        let category = match status {
            ERROR | FATAL => c"logStatusError",
            WARNING | DISCARD => c"logStatusWarning",
            _ => c"logAll",
        };
        if let Some(CallbackFunctions {
            logger: Some(logger),
            component_environment,
            ..
        }) = self.callbacks
        {
            // The message is the format string (importers that do not format, like
            // FMPy, show it as is): '%' doubled so that printf-style ones print it.
            let message = to_c_string(&message.replace('%', "%%"));
            // SAFETY: the importer's logger, called with no variadic arguments.
            unsafe {
                logger(
                    component_environment,
                    self.instance_name.as_ptr(),
                    status,
                    category.as_ptr(),
                    message.as_ptr(),
                );
            }
        }
    }
}

/// A C string of `s`, its NUL bytes replaced.
pub fn to_c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{fffd}")).unwrap_or_default()
}
