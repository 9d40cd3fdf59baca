//! One identification request, as every door (`flexlink identify`, `flexlink validate`,
//! Python's `identify`) assembles it: a scenario fitted to a log, and the fitted model
//! checked on a second log or another span of the same one.

use super::error::IdentifyError;
use super::log::ExperimentLog;
use super::result::{Identification, Prediction};
use super::spec::{Criterion, IdentifySpec, InitialState};
use super::validate::{matching_windows, validate};

/// The log a fitted model is checked on.
#[derive(Debug, Clone)]
pub struct Holdout {
    /// The log (it may be the fitted one, with another `range_s`).
    pub log: ExperimentLog,
    /// Its span (s); the whole log by default.
    pub range_s: Option<(f64, f64)>,
    /// Its windows; by default as many as give the fit's window length, so that the
    /// window-by-window fits compare.
    pub windows: Option<usize>,
}

/// A fit and, optionally, its check.
#[derive(Debug, Clone)]
pub struct IdentifyRequest {
    /// The scenario as a table: the model whose keys are fitted.
    pub table: toml::Table,
    /// The fitted log.
    pub log: ExperimentLog,
    /// What is fitted and how.
    pub spec: IdentifySpec,
    /// Where the fitted model is checked.
    pub holdout: Option<Holdout>,
}

impl IdentifyRequest {
    /// The fit.
    pub fn fit(&self) -> Result<Identification, IdentifyError> {
        super::delay::identify(&self.table, &self.log, &self.spec)
    }

    /// The request of the check: the fit's, on the holdout's span and windows.
    pub fn holdout_spec(&self) -> Option<IdentifySpec> {
        let h = self.holdout.as_ref()?;
        let windows = h
            .windows
            .unwrap_or_else(|| matching_windows(&self.log, &self.spec, &h.log, h.range_s));
        Some(IdentifySpec {
            range_s: h.range_s,
            windows,
            ..self.spec.clone()
        })
    }

    /// The fitted model `id` on the holdout, if there is one.
    pub fn check(&self, id: &Identification) -> Result<Option<Prediction>, IdentifyError> {
        match (&self.holdout, self.holdout_spec()) {
            (Some(h), Some(spec)) => validate(&id.table, &h.log, &spec).map(Some),
            _ => Ok(None),
        }
    }

    /// The fit, then its check.
    pub fn run(&self) -> Result<(Identification, Option<Prediction>), IdentifyError> {
        let id = self.fit()?;
        let check = self.check(&id)?;
        Ok((id, check))
    }
}

impl IdentifySpec {
    /// The request of `flexlink validate`: the model as it is (nothing fitted) over
    /// `range_s` in `windows`, each window's initial state from `initial_state` or, by
    /// default, estimated (output error) or the filter's own (prediction error).
    pub fn validation(
        criterion: Criterion,
        range_s: Option<(f64, f64)>,
        windows: usize,
        initial_state: Option<InitialState>,
    ) -> IdentifySpec {
        IdentifySpec {
            range_s,
            windows,
            initial_state: initial_state.unwrap_or(match criterion {
                Criterion::OutputError => InitialState::Estimate,
                Criterion::PredictionError { .. } => InitialState::Auto,
            }),
            criterion,
            ..IdentifySpec::default()
        }
    }
}
