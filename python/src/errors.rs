//! Core errors as Python exceptions, one function per core error type and the only
//! place they are mapped: invalid input is `ValueError` (the CLI's exit 2), a failed
//! run is `flexlink.RunError` with the time and the reason (the CLI's exit 1). Fields
//! are spelled as keyword arguments (`windows=`), not as the CLI's flags.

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

/// A rig request's refusal is a `ValueError` naming the keyword (`duration_s`); a loop
/// that could not run or stopped with an error (a socket, the plant, no answer) is
/// `RunError`, as `flexlink rig` and `emulate` exit 1 for it.
pub fn rig_error(e: flexlink::rig::RigError) -> PyErr {
    match e {
        flexlink::rig::RigError::Field { .. } => {
            PyValueError::new_err(e.spelled(flexlink::names::Door::Python))
        }
        e => RunError::new_err(e.to_string()),
    }
}

/// A tuning's refusal (the spec, a condition's scenario) is `ValueError`; candidates
/// that a `run_batch` callback did not bring back are `RuntimeError`.
pub fn tune_error(e: flexlink::tune::TuneError) -> PyErr {
    match e {
        flexlink::tune::TuneError::Evaluation(m) => {
            PyRuntimeError::new_err(format!("evaluating candidates: {m}"))
        }
        e => invalid(e),
    }
}
