//! Why an identification cannot run: the field or key at fault, named once here and
//! spelled by each door (`--windows` on the command line, `windows=` in Python).

use thiserror::Error;

use super::field::{Door, Field};
use crate::scenario::ScenarioError;

/// Why an identification cannot run.
#[derive(Debug, Error)]
pub enum IdentifyError {
    /// A key to fit is unusable.
    #[error("fit `{key}`: {reason}")]
    Key {
        /// The key.
        key: String,
        /// Why.
        reason: String,
    },
    /// The log as a whole is unusable.
    #[error("log: {reason}")]
    Log {
        /// Why.
        reason: String,
    },
    /// One cell of the log is unusable.
    #[error("log: row {row}, column `{column}`: {reason}")]
    Value {
        /// The 1-based data row.
        row: usize,
        /// Its column.
        column: String,
        /// Why.
        reason: String,
    },
    /// The scenario (or a candidate parameter vector) is invalid.
    #[error("scenario: {0}")]
    Scenario(ScenarioError),
    /// A field of the request is unusable (each door spells the field its own way:
    /// [`IdentifyError::spelled`]).
    #[error("{}: {reason}", field.spelled(Door::Rust))]
    Field {
        /// The field.
        field: Field,
        /// Why.
        reason: String,
    },
    /// The request does not fit the scenario or the log.
    #[error("{reason}")]
    Spec {
        /// Why.
        reason: String,
    },
    /// The model could not be simulated.
    #[error("the model could not be simulated: {reason}")]
    Model {
        /// Why.
        reason: String,
    },
}

impl From<crate::scenario::KeyError> for IdentifyError {
    fn from(e: crate::scenario::KeyError) -> IdentifyError {
        IdentifyError::Key {
            key: e.key,
            reason: e.reason,
        }
    }
}

impl IdentifyError {
    /// The error as `door` writes it: its field as that door's argument.
    pub fn spelled(&self, door: Door) -> String {
        match self {
            IdentifyError::Field { field, reason } => format!("{}: {reason}", field.spelled(door)),
            IdentifyError::Key { key, reason } => {
                format!("{} `{key}`: {reason}", Field::Fit.spelled(door))
            }
            other => other.to_string(),
        }
    }

    pub(super) fn field(field: Field, reason: impl Into<String>) -> IdentifyError {
        IdentifyError::Field {
            field,
            reason: reason.into(),
        }
    }
}
