//! FMI 2.0 co-simulation units of flexlink: `flexlink_plant` (torque in, the link's state
//! out) and `flexlink_controller` (measured state in, the stack's torque out), on the
//! core library. The shared library exports the standard `fmi2*` C functions
//! ([`api`]); every entry point checks its instance and arguments first and catches any
//! panic, returning `fmi2Error` with a logged message. The packager
//! (`flexlink-fmu`) writes the two `.fmu` files ([`package`]), each with a binary per
//! [`platform`] built (`linux64`, `win64`).

#![warn(missing_docs)]

pub mod api;
pub mod description;
pub mod ffi;
pub mod instance;
pub mod package;
pub mod platform;
pub mod variables;
