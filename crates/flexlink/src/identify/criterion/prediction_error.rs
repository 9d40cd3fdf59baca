//! Prediction error: each measurement predicted `horizon` samples ahead through the
//! EKF on the scenario's channels (for closed-loop data, where a simulation drifts from
//! the loop that made the log); the Jacobian by differences of whole predictions.

use nalgebra::DMatrix;

use crate::identify::error::IdentifyError;
use crate::identify::field::Field;
use crate::identify::predictor::{LogWindow, predict_ahead};
use crate::identify::problem::{Segment, Setup};
use crate::identify::sensitivity::SensedPlant;
use crate::identify::spec::{IdentifySpec, InitialState};
use crate::sensors::MeasurementModel;

/// Step of the forward differences of whole predictions in the scaled parameters
/// (order one): about the square root of a long filter run's relative rounding noise
/// (a few hundred ulps, ~1e-13), where truncation (`~step`) and rounding
/// (`~noise / step`) balance.
const DIFFERENCE_STEP: f64 = 1e-6;

/// What the filter cannot take: a delayed channel (it reads every channel undelayed),
/// an initial state other than its own.
pub(super) fn check(
    spec: &IdentifySpec,
    channels: &MeasurementModel,
    names: &[&str],
) -> Result<(), IdentifyError> {
    if spec.initial_state != InitialState::Auto {
        return Err(IdentifyError::field(
            Field::InitialState,
            "the prediction-error criterion's filter estimates every window's state from \
             its measurements; leave it at auto",
        ));
    }
    if let Some(c) = channels.channels.iter().position(|c| c.delay_samples > 0) {
        return Err(IdentifyError::Field {
            field: Field::Criterion,
            reason: format!(
                "prediction-error: sensors.{}.delay_samples: the filter reads every \
                 channel undelayed; fit a delayed channel by output error",
                names[c]
            ),
        });
    }
    Ok(())
}

/// The measurements of window `s`, each predicted `horizon` samples ahead.
pub(super) fn predict_window(
    setup: &Setup,
    arm: &SensedPlant,
    horizon: usize,
    s: &Segment,
    out: &mut [f64],
) -> Result<(), IdentifyError> {
    let m = setup.weights.len();
    let measured = LogWindow {
        t: &setup.log.t[s.first..s.last],
        u: &setup.log.u[s.first..s.last],
        y: (0..m)
            .map(|c| &setup.log.channels[c][s.first..s.last])
            .collect(),
    };
    predict_ahead(arm, horizon, &measured, out)
}

/// The prediction-error Jacobian by forward differences of whole predictions in
/// the scaled parameters (the filter's gain depends on them too, and has no
/// sensitivity equations here), the columns in parallel.
pub(super) fn jacobian(setup: &Setup, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
    use rayon::prelude::*;
    let (theta, x0) = setup.unpack(z);
    let base = setup.residuals_of(&setup.predict(&setup.arm(&theta)?, &x0)?);
    let columns: Vec<Vec<f64>> = (0..theta.len())
        .into_par_iter()
        .map(|j| {
            // Upward, or downward for a parameter at an upper bound.
            let at = |h: f64| -> Result<Vec<f64>, IdentifyError> {
                let mut moved = theta.clone();
                moved[j] += h * setup.scales[j];
                let r = setup.residuals_of(&setup.predict(&setup.arm(&moved)?, &x0)?);
                Ok(r.iter().zip(&base).map(|(a, b)| (a - b) / h).collect())
            };
            let h = DIFFERENCE_STEP * z[j].abs().max(1.0);
            at(h).or_else(|_| at(-h))
        })
        .collect::<Result<_, _>>()?;
    Ok(DMatrix::from_fn(base.len(), theta.len(), |r, j| {
        columns[j][r]
    }))
}
