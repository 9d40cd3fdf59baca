//! How each criterion (the `Criterion` of the spec) computes: in its own file, how the
//! model's measurements of a window are produced, how their Jacobian is taken and what
//! it refuses. A third criterion is one variant in `spec.rs`, one file here and its
//! arm in each `match` below.

mod output_error;
mod prediction_error;

use nalgebra::DMatrix;

use super::error::IdentifyError;
use super::problem::{Segment, Setup};
use super::sensitivity::SensedPlant;
use super::spec::{Criterion, IdentifySpec};
use crate::sensors::MeasurementModel;

impl Criterion {
    /// What the criterion refuses of a request on `channels` (named `names`).
    pub(super) fn check(
        &self,
        spec: &IdentifySpec,
        channels: &MeasurementModel,
        names: &[&str],
    ) -> Result<(), IdentifyError> {
        match self {
            Criterion::OutputError => Ok(()),
            Criterion::PredictionError { .. } => prediction_error::check(spec, channels, names),
        }
    }

    /// Whether the windows' initial states can be unknowns of the fit (a prediction
    /// error's filter estimates the states itself).
    pub(super) fn estimates_initial_states(&self) -> bool {
        matches!(self, Criterion::OutputError)
    }

    /// The model's measurements of window `s` (rows × channels) into `out`: simulated
    /// from the initial state `x0`, or predicted through the filter.
    pub(super) fn predict_window(
        &self,
        setup: &Setup,
        arm: &SensedPlant,
        s: &Segment,
        x0: &[f64],
        out: &mut [f64],
    ) -> Result<(), IdentifyError> {
        match *self {
            Criterion::OutputError => output_error::predict_window(setup, arm, s, x0, out),
            Criterion::PredictionError { horizon } => {
                prediction_error::predict_window(setup, arm, horizon, s, out)
            }
        }
    }

    /// The weighted residuals' Jacobian by the unknowns `z` (rows × unknowns), dense.
    pub(super) fn jacobian(&self, setup: &Setup, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
        match self {
            Criterion::OutputError => output_error::jacobian(setup, z),
            Criterion::PredictionError { .. } => prediction_error::jacobian(setup, z),
        }
    }
}

impl Setup<'_> {
    /// The model's measurements of every segment, concatenated (rows × channels):
    /// simulated from the initial states `x0` (output error), or predicted through the
    /// filter (prediction error; `x0` unused).
    pub fn predict(&self, arm: &SensedPlant, x0: &[Vec<f64>]) -> Result<Vec<f64>, IdentifyError> {
        let m = self.weights.len();
        let mut y = vec![0.0; self.n_residuals()];
        let mut at = 0;
        for (s, x0) in self.segments.iter().zip(x0) {
            let rows = s.last - s.first;
            let out = &mut y[at..at + rows * m];
            self.criterion.predict_window(self, arm, s, x0, out)?;
            at += rows * m;
        }
        Ok(y)
    }

    /// The weighted residuals' Jacobian by the unknowns `z` (rows × unknowns), dense:
    /// as the criterion takes it.
    pub fn jacobian(&self, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
        self.criterion.jacobian(self, z)
    }
}
