//! One point of a study and its outcome: the row of `sweep.csv` and `montecarlo.csv`.

use serde::Serialize;

use crate::metrics::Metrics;

/// One point of a study and its outcome.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// The scenario's name (its file name).
    pub scenario: String,
    /// `(key, value)` for every axis.
    pub settings: Vec<(String, String)>,
    /// The metrics, or why the run has none (it diverged), on one line.
    pub metrics: Result<Metrics, String>,
}
