//! What a fit minimizes and a validation reports. Each criterion owns, in its own
//! file, how the model's measurements of a window are produced and how their Jacobian
//! is taken, and what it refuses; a third criterion is one file and one variant here.

mod output_error;
mod prediction_error;

use nalgebra::DMatrix;

use super::error::IdentifyError;
use super::field::Field;
use super::predictor::MAX_HORIZON;
use super::problem::{Segment, Setup};
use super::sensitivity::Arm;
use super::spec::IdentifySpec;
use crate::sensors::MeasurementModel;

/// What a fit minimizes, and what a validation reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// The model simulated over each window from its initial state, the measurements'
    /// differences from the simulation.
    #[default]
    OutputError,
    /// Each measurement predicted `horizon` samples ahead through the EKF on the
    /// scenario's channels (the filter's noise: `[estimator] torque_noise_nm`).
    PredictionError {
        /// Samples ahead (1 to [`MAX_HORIZON`]).
        horizon: usize,
    },
}

impl Criterion {
    /// The name `--criterion` takes and `identify.json` writes.
    pub fn name(&self) -> &'static str {
        match self {
            Criterion::OutputError => "output-error",
            Criterion::PredictionError { .. } => "prediction-error",
        }
    }

    /// The prediction horizon (samples), `None` for output error.
    pub fn horizon(&self) -> Option<usize> {
        match self {
            Criterion::OutputError => None,
            Criterion::PredictionError { horizon } => Some(*horizon),
        }
    }

    /// From the criterion's name and its horizon (which only prediction error takes;
    /// 1 sample when not given).
    pub fn parse(name: &str, horizon: Option<usize>) -> Result<Criterion, IdentifyError> {
        match (name, horizon) {
            ("output-error", None) => Ok(Criterion::OutputError),
            ("output-error", Some(_)) => Err(IdentifyError::field(
                Field::Horizon,
                "applies to the prediction-error criterion only (output error simulates \
                 each window whole)",
            )),
            ("prediction-error", h) => {
                let horizon = h.unwrap_or(1);
                if horizon == 0 || horizon > MAX_HORIZON {
                    return Err(IdentifyError::field(
                        Field::Horizon,
                        format!("{horizon}: must be 1 to {MAX_HORIZON} samples"),
                    ));
                }
                Ok(Criterion::PredictionError { horizon })
            }
            (other, _) => Err(IdentifyError::field(
                Field::Criterion,
                format!("`{other}`: expected output-error or prediction-error"),
            )),
        }
    }
}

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
        arm: &Arm,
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
