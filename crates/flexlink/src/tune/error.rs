//! Why a tuning cannot start.

use thiserror::Error;

use crate::scenario::ScenarioError;

/// Why a tuning cannot start.
#[derive(Debug, Error)]
pub enum TuneError {
    /// The spec is malformed or inconsistent.
    #[error("{field}: {reason}")]
    Spec {
        /// The TUNE.toml field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The scenario (or a condition applied to it) is invalid.
    #[error("scenario under condition `{condition}`: {source}")]
    Scenario {
        /// The condition.
        condition: String,
        /// Why.
        source: ScenarioError,
    },
    /// A batch of runs handed to a runner (a cluster) did not come back.
    #[error("evaluating candidates: {0}")]
    Evaluation(String),
}

pub(super) fn spec_error(field: impl Into<String>, reason: impl Into<String>) -> TuneError {
    TuneError::Spec {
        field: field.into(),
        reason: reason.into(),
    }
}
