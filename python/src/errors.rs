//! Core errors as Python exceptions: invalid input is `ValueError` (the CLI's exit 2),
//! a failed run is `flexlink.RunError` with the time and the reason (the CLI's exit 1).

use flexlink::scenario::RunError as CoreRunError;
use flexlink::sim::SimError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    flexlink,
    RunError,
    PyRuntimeError,
    "A run that started but failed: `t_s` (the time, or None) and `reason`."
);

/// Invalid input, with the core's message (which names the field).
pub fn invalid(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A failed run as `RunError`, with `t_s` and `reason` attributes.
pub fn run_failed(py: Python<'_>, e: &CoreRunError) -> PyErr {
    let t_s = match e {
        CoreRunError::Sim(
            SimError::Diverged { t_s, .. }
            | SimError::Control { t_s, .. }
            | SimError::Plant { t_s, .. },
        ) => Some(*t_s),
        _ => None,
    };
    let err = RunError::new_err(e.to_string());
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail in practice; if it
    // did, the message still carries both.
    let _ = value.setattr("t_s", t_s);
    let _ = value.setattr("reason", e.to_string());
    err
}

/// An identification or experiment error, its field spelled as the keyword argument
/// (`windows=`): a model that cannot be simulated is `RunError`, anything else
/// `ValueError`.
pub fn identify_error(e: flexlink::identify::IdentifyError) -> PyErr {
    let message = e.spelled(flexlink::identify::Door::Python);
    match e {
        flexlink::identify::IdentifyError::Model { .. } => RunError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}
