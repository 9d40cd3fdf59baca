//! The model on another log (or another span of the same one): the validation fit, and
//! the windows that give it the fit's window length.

use super::error::IdentifyError;
use super::fit::channel_names;
use super::log::ExperimentLog;
use super::result::Prediction;
use super::setup::{MAX_WINDOWS, setup};
use super::solve::solve;
use super::spec::IdentifySpec;
use crate::scenario::Scenario;

/// The windows of a validation span that give it the fit's window length (at least
/// one; one when the fit had one): the default of `--validate-windows`, so that a
/// validation's window-by-window fit compares with the fit's.
pub fn matching_windows(
    fit_log: &ExperimentLog,
    fit: &IdentifySpec,
    validation_log: &ExperimentLog,
    validate_range: Option<(f64, f64)>,
) -> usize {
    if fit.windows <= 1 {
        return 1;
    }
    let span = |log: &ExperimentLog, range: Option<(f64, f64)>| {
        if log.is_empty() {
            return 0.0;
        }
        let (first, last) = (log.t[0], log.t[log.len() - 1]);
        let (lo, hi) = range.unwrap_or((first, last));
        (hi.clamp(first, last) - lo.clamp(first, last)).max(0.0)
    };
    let length = span(fit_log, fit.range_s) / fit.windows as f64;
    if length <= 0.0 {
        return 1;
    }
    ((span(validation_log, validate_range) / length).round() as usize).clamp(1, MAX_WINDOWS)
}

/// The model of scenario `table` on another log (or another span of the same one),
/// its windows' initial states estimated when `spec` says so (the parameters fixed):
/// the validation fit.
pub fn validate(
    table: &toml::Table,
    log: &ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Prediction, IdentifyError> {
    let scenario = Scenario::from_table(table.clone()).map_err(IdentifyError::Scenario)?;
    channel_names(&scenario)?;
    let delayed = log.delayed(scenario.delay_samples);
    let log = &delayed;
    let setup = setup(table, &scenario, &[], &[], log, spec)?;
    let arm = setup.arm(&[])?;
    let mut z = setup.start(&[]);
    if setup.n_unknowns() > 0 {
        z = solve(&setup, z, spec.max_evaluations, spec.solver)?.z;
    }
    let (_, x0) = setup.unpack(&z);
    let y_hat = setup.predict(&arm, &x0)?;
    Ok(setup.prediction(&y_hat))
}
