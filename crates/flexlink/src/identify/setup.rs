//! A fit's setup: the log's rows split into windows, each window's initial state
//! (estimated or the scenario's), the channels' weights and the parameters' scales, with
//! every size checked before the Jacobian is allocated.

use nalgebra::{DMatrix, DVector};

use super::error::IdentifyError;
use super::field::Field;
use super::log::ExperimentLog;
use super::problem::{Segment, Setup};
use super::result::Prediction;
use super::spec::{IdentifySpec, InitialState};
use super::statistics::{fit_percent, rms};
use crate::scenario::{FitKey, Scenario};
use crate::sensors::MeasurementModel;

/// Most windows one log may be split into.
pub const MAX_WINDOWS: usize = 1000;
/// Largest Jacobian (entries) a fit may build: 160 MB of doubles, checked before it is
/// allocated.
pub const MAX_JACOBIAN_ENTRIES: usize = 20_000_000;

/// The windows, weights and scales of a fit.
pub(super) fn setup<'a>(
    table: &'a toml::Table,
    scenario: &'a Scenario,
    keys: &'a [FitKey],
    start: &[f64],
    log: &'a ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Setup<'a>, IdentifyError> {
    let (first, last) = match spec.range_s {
        Some((lo, hi)) => log.rows_in(lo, hi)?,
        None => (0, log.len()),
    };
    check_windows(spec.windows, last - first)?;
    let estimated = estimates_initial_states(spec, first)?;
    let sensors = scenario.sensors().ok_or_else(|| IdentifyError::Spec {
        reason: "the scenario has no [sensors]".to_string(),
    })?;
    let channels = MeasurementModel::new(sensors, &scenario.plant);
    spec.criterion.check(spec, &channels, &sensors.names())?;
    let n = scenario.plant.n_states();
    let m = channels.len();
    if log.channels.len() != m {
        return Err(IdentifyError::Spec {
            reason: format!(
                "the log has {} measured channels, the scenario {m}",
                log.channels.len()
            ),
        });
    }
    let rows = last - first;
    let segments: Vec<Segment> = (0..spec.windows)
        .map(|w| {
            let a = first + rows * w / spec.windows;
            let b = first + rows * (w + 1) / spec.windows;
            let x0 = if estimated {
                initial_guess(&channels, log, a, n)
            } else {
                scenario.initial_state.clone()
            };
            Segment {
                first: a,
                last: b,
                x0,
                estimated,
            }
        })
        .collect();
    let setup = Setup {
        table,
        scenario,
        keys,
        scales: start
            .iter()
            .map(|v| if *v != 0.0 { v.abs() } else { 1.0 })
            .collect(),
        log,
        segments,
        weights: weights(&channels, log, first, last),
        n,
        criterion: spec.criterion,
    };
    check_size(&setup, estimated)?;
    Ok(setup)
}

/// Between 1 and [`MAX_WINDOWS`] windows, each of 2 samples or more.
fn check_windows(windows: usize, rows: usize) -> Result<(), IdentifyError> {
    if windows == 0 || windows > MAX_WINDOWS {
        return Err(IdentifyError::field(
            Field::Windows,
            format!("{windows}: must be between 1 and {MAX_WINDOWS}"),
        ));
    }
    if rows / windows < 2 {
        return Err(IdentifyError::field(
            Field::Windows,
            format!("{windows}: {rows} samples leave fewer than 2 per window"),
        ));
    }
    Ok(())
}

/// Whether each window's initial state is estimated (the fit from row `first` on).
fn estimates_initial_states(spec: &IdentifySpec, first: usize) -> Result<bool, IdentifyError> {
    Ok(match spec.initial_state {
        _ if !spec.criterion.estimates_initial_states() => false,
        InitialState::Estimate => true,
        InitialState::Scenario => {
            if spec.windows > 1 || first > 0 {
                return Err(IdentifyError::field(
                    Field::InitialState,
                    "scenario: the scenario's initial state is the log's first row's; a \
                     later window or a second one needs `estimate`",
                ));
            }
            false
        }
        InitialState::Auto => spec.windows > 1 || first > 0,
    })
}

/// Each channel's weight, one over its noise: declared, or else a thousandth of the
/// channel's spread over rows `first..last`, so that channels of different units count
/// alike (the covariance takes the residuals' own variance, so only the ratio matters).
fn weights(
    channels: &MeasurementModel,
    log: &ExperimentLog,
    first: usize,
    last: usize,
) -> Vec<f64> {
    (0..channels.len())
        .map(|c| {
            let sigma = channels.channels[c].std;
            let sigma = if sigma > 0.0 {
                sigma
            } else {
                let y = &log.channels[c][first..last];
                let mean = y.iter().sum::<f64>() / y.len() as f64;
                let spread = rms(&y.iter().map(|v| v - mean).collect::<Vec<_>>());
                if spread > 0.0 { 1e-3 * spread } else { 1.0 }
            };
            1.0 / sigma
        })
        .collect()
}

/// More measured values than unknowns, and a Jacobian within [`MAX_JACOBIAN_ENTRIES`].
fn check_size(setup: &Setup, estimated: bool) -> Result<(), IdentifyError> {
    let (mr, nu) = (setup.n_residuals(), setup.n_unknowns());
    if mr <= nu {
        return Err(IdentifyError::Spec {
            reason: format!(
                "the log is too short: {mr} measured values for {nu} unknowns ({} parameters{})",
                setup.keys.len(),
                if estimated {
                    format!(" and {} initial states per window", setup.n)
                } else {
                    String::new()
                }
            ),
        });
    }
    if mr.saturating_mul(nu) > MAX_JACOBIAN_ENTRIES {
        return Err(IdentifyError::Spec {
            reason: format!(
                "the Jacobian would have {mr} x {nu} entries, more than {MAX_JACOBIAN_ENTRIES}: \
                 fit a shorter range or fewer windows"
            ),
        });
    }
    Ok(())
}

/// A window's starting state: positions that reproduce its first sample by least
/// squares (minimum norm), at rest.
fn initial_guess(
    channels: &MeasurementModel,
    log: &ExperimentLog,
    row: usize,
    n: usize,
) -> Vec<f64> {
    let p = n / 2;
    let m = channels.len();
    let h = DMatrix::from_fn(m, p, |c, i| channels.channels[c].row[i]);
    let y = DVector::from_fn(m, |c, _| log.channels[c][row] - channels.channels[c].offset);
    let mut x = vec![0.0; n];
    if let Some(Ok(pos)) = crate::numerics::svd(&h).map(|svd| svd.solve(&y, 1e-12)) {
        x[..p].copy_from_slice(pos.as_slice());
    }
    x
}

impl Setup<'_> {
    /// The measured and simulated channels of the fitted windows, and their fit.
    pub(super) fn prediction(&self, y_hat: &[f64]) -> Prediction {
        let m = self.weights.len();
        let mut t = Vec::new();
        let mut measured = vec![Vec::new(); m];
        let mut simulated = vec![Vec::new(); m];
        let mut at = 0;
        let mut window_fit = vec![0.0; m];
        let mut window_rows = Vec::with_capacity(self.segments.len());
        for s in &self.segments {
            window_rows.push(s.last - s.first);
            let start = measured[0].len();
            for k in s.first..s.last {
                t.push(self.log.t[k]);
                for c in 0..m {
                    measured[c].push(self.log.channels[c][k]);
                    simulated[c].push(y_hat[at]);
                    at += 1;
                }
            }
            for c in 0..m {
                window_fit[c] += fit_percent(&measured[c][start..], &simulated[c][start..])
                    / self.segments.len() as f64;
            }
        }
        let fit = (0..m)
            .map(|c| fit_percent(&measured[c], &simulated[c]))
            .collect();
        let res = (0..m)
            .map(|c| {
                let d: Vec<f64> = measured[c]
                    .iter()
                    .zip(&simulated[c])
                    .map(|(a, b)| a - b)
                    .collect();
                rms(&d)
            })
            .collect();
        let units = self
            .scenario
            .sensors()
            .map(|s| s.channels.iter().map(|c| c.unit()).collect())
            .unwrap_or_default();
        Prediction {
            t,
            names: self.log.names.clone(),
            units,
            measured,
            simulated,
            fit_percent: fit,
            window_fit_percent: window_fit,
            residual_rms: res,
            criterion: self.criterion,
            window_rows,
        }
    }
}
