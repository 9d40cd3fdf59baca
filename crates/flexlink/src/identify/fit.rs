//! The fit at a fixed input delay: the keys parsed and checked, the setup built, the
//! solver run, and the estimate's statistics and identified scenario assembled.

use nalgebra::DMatrix;

use super::error::IdentifyError;
use super::field::Field;
use super::log::ExperimentLog;
use super::problem::Setup;
use super::result::{FittedWindow, Identification};
use super::setup::setup;
use super::solve::{Solved, solve};
use super::spec::{Criterion, IdentifySpec};
use super::statistics::{self, Covariance};
use crate::scenario::{FitKey, MAX_FIT_KEYS, Scenario};

/// The scenario `flexlink identify` fits when none is given: the shipped
/// `scenarios/quanser_rfl.toml` (the Quanser rig on encoder + strain, in volts).
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../../../scenarios/quanser_rfl.toml");

/// The scenario's channel names (what the log's columns must hold).
pub fn channel_names(scenario: &Scenario) -> Result<Vec<&'static str>, IdentifyError> {
    match scenario.sensors() {
        Some(s) if scenario.sensors_declared => Ok(s.names()),
        _ => Err(IdentifyError::Spec {
            reason: "identification compares the model with measured channels: the scenario \
                     needs a [sensors] table (channels = [\"encoder\", \"strain\"], ...) \
                     naming the log's columns"
                .to_string(),
        }),
    }
}

/// Fit `spec.fit` of the scenario `table` to `log`, the delay being the scenario's.
pub(super) fn identify_continuous(
    table: &toml::Table,
    log: &ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Identification, IdentifyError> {
    let scenario = Scenario::from_table(table.clone()).map_err(IdentifyError::Scenario)?;
    // The logged commands reach the plant `[controller] delay_samples` later.
    let delayed = log.delayed(scenario.delay_samples);
    let log = &delayed;
    channel_names(&scenario)?;
    let keys = parse_keys(&spec.fit)?;
    let start = keys
        .iter()
        .map(|k| k.start_value(table, &scenario))
        .collect::<Result<Vec<_>, _>>()?;
    let setup = setup(table, &scenario, &keys, &start, log, spec)?;
    check_accepted(&setup, &start)?;
    let start_arm = setup.arm(&start)?;
    setup.predict(&start_arm, &setup.unpack(&setup.start(&start)).1)?;

    let solved = solve(
        &setup,
        setup.start(&start),
        spec.max_evaluations,
        spec.solver,
    )?;
    let (theta, x0) = setup.unpack(&solved.z);
    let arm = setup.arm(&theta)?;
    let y_hat = setup.predict(&arm, &x0)?;
    let ssr: f64 = setup.residuals_of(&y_hat).iter().map(|v| v * v).sum();
    let cov = covariance(&setup, &solved, &theta, ssr)?;
    let (std_errors, correlation) = standard_errors(&cov, keys.len());
    let windows = setup
        .segments
        .iter()
        .zip(x0)
        .map(|(s, x0)| {
            // A prediction-error fit's filter estimates the states: none to report.
            let x0 = if spec.criterion == Criterion::OutputError {
                x0
            } else {
                Vec::new()
            };
            FittedWindow {
                start_s: log.t[s.first],
                end_s: log.t[s.last - 1],
                x0,
            }
        })
        .collect();
    Ok(Identification {
        keys: keys.iter().map(|k| k.name.clone()).collect(),
        table: identified_table(table, &scenario, &keys, &theta)?,
        start,
        estimates: theta,
        std_errors,
        correlation,
        condition_number: cov.condition_number,
        unidentifiable: cov.unidentifiable,
        converged: solved.converged,
        termination: solved.termination,
        iterations: solved.iterations,
        simulations: solved.simulations,
        cost: 0.5 * ssr,
        windows,
        sigma: setup.weights.iter().map(|w| 1.0 / w).collect(),
        prediction: setup.prediction(&y_hat),
        delay: None,
        criterion: spec.criterion,
    })
}

/// The keys to fit: at least one, at most [`MAX_FIT_KEYS`], none twice.
fn parse_keys(fit: &[String]) -> Result<Vec<FitKey>, IdentifyError> {
    if fit.is_empty() {
        return Err(IdentifyError::field(
            Field::Fit,
            "names no key: give the parameters to estimate, e.g. \
             plant.stiffness,plant.damping_ratio",
        ));
    }
    if fit.len() > MAX_FIT_KEYS {
        return Err(IdentifyError::field(
            Field::Fit,
            format!("names {} keys; at most {MAX_FIT_KEYS}", fit.len()),
        ));
    }
    let keys = fit
        .iter()
        .map(|k| FitKey::parse(k))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].iter().any(|o| o.name == k.name) {
            return Err(IdentifyError::Key {
                key: k.name.clone(),
                reason: "is named twice".to_string(),
            });
        }
    }
    Ok(keys)
}

/// Every key must be one the scenario accepts as a real number: a perturbed copy
/// builds, or the key is named with the scenario's reason.
fn check_accepted(setup: &Setup, start: &[f64]) -> Result<(), IdentifyError> {
    for (j, k) in setup.keys.iter().enumerate() {
        let mut theta = start.to_vec();
        theta[j] += 1e-3 * setup.scales[j];
        if let Err(e) = setup.arm(&theta) {
            return Err(IdentifyError::Key {
                key: k.name.clone(),
                reason: match e {
                    IdentifyError::Scenario(s) => s.to_string(),
                    other => other.to_string(),
                },
            });
        }
    }
    Ok(())
}

/// The parameters' covariance at the estimate `theta` (`ssr` the weighted residuals'
/// sum of squares): from the block-arrow solver's Schur complement, or from the dense
/// Jacobian's normal matrix.
fn covariance(
    setup: &Setup,
    solved: &Solved,
    theta: &[f64],
    ssr: f64,
) -> Result<Covariance, IdentifyError> {
    let mut names: Vec<String> = setup.keys.iter().map(|k| k.name.clone()).collect();
    let (residuals, unknowns) = (setup.n_residuals(), setup.n_unknowns());
    let p = setup.keys.len();
    let normal = match &solved.normal {
        // The initial states eliminated: the parameters' own normal matrix.
        Some(Some(schur)) => schur.clone(),
        Some(None) => {
            return Ok(Covariance {
                covariance: None,
                condition_number: f64::INFINITY,
                unidentifiable: Some(
                    "a window's initial state is not determined by its measurements (too \
                     short a window, or a channel set that cannot observe the arm)"
                        .to_string(),
                ),
            });
        }
        None => {
            for w in (0..setup.segments.len()).filter(|w| setup.segments[*w].estimated) {
                for i in 0..setup.n {
                    names.push(format!("window {w} initial state x[{i}]"));
                }
            }
            let jac: DMatrix<f64> = setup.jacobian(&solved.z)?;
            jac.tr_mul(&jac)
        }
    };
    Ok(statistics::covariance(
        &normal,
        residuals,
        unknowns,
        &setup.scales,
        theta,
        ssr,
        p,
        &names,
    ))
}

/// The first `p` parameters' standard errors and correlation matrix, when identifiable.
type Spread = (Option<Vec<f64>>, Option<Vec<Vec<f64>>>);

fn standard_errors(cov: &Covariance, p: usize) -> Spread {
    let Some(c) = &cov.covariance else {
        return (None, None);
    };
    let se: Vec<f64> = (0..p).map(|i| c[(i, i)].max(0.0).sqrt()).collect();
    let corr = (0..p)
        .map(|a| (0..p).map(|b| c[(a, b)] / (se[a] * se[b])).collect())
        .collect();
    (Some(se), Some(corr))
}

/// The scenario with the estimates written in, under a name of its own, so that a
/// comparison of the two tells them apart.
fn identified_table(
    table: &toml::Table,
    scenario: &Scenario,
    keys: &[FitKey],
    theta: &[f64],
) -> Result<toml::Table, IdentifyError> {
    let mut out = table.clone();
    for (k, v) in keys.iter().zip(theta) {
        k.write(&mut out, *v, scenario)?;
    }
    out.insert(
        "name".to_string(),
        toml::Value::String(format!("{} (identified)", scenario.name)),
    );
    Ok(out)
}
