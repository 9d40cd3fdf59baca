//! Grey-box identification: the scenario's model (preset, modes, actuator, sensors)
//! driven by a log's input, its parameters — any numeric scenario keys — fitted to the
//! log's measurements by output error with Levenberg–Marquardt, with standard errors,
//! confidence intervals, correlations and an identifiability check.
//!
//! A log may be split into windows, each starting from its own estimated initial state
//! (multiple shooting without continuity, as MATLAB's `InitialState = "estimate"` on a
//! multi-experiment data set): a quantized encoder's velocity is never differentiated,
//! and an integrating hub's drift cannot accumulate over a long record.

mod arrow;
mod excitation;
mod field;
mod log;
mod log_check;
mod predictor;
mod problem;
mod sensitivity;
mod spectrum;
mod statistics;
mod termination;

use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

pub use crate::scenario::{FitKey, MAX_FIT_KEYS, lookup};
pub use excitation::{ExcitationSpec, Signal, limit_of, simulate_experiment};
pub use field::{Door, Field};
pub use log::{ColumnMap, ExperimentLog, parse_column_map, parse_range};
pub use log_check::{LogCheck, SignCheck, check_log};
pub use predictor::MAX_HORIZON;
pub use sensitivity::{Arm, Perturbed, Window, simulate, simulate_with_sensitivity};
pub use spectrum::{BANDS_HZ, BandShare, Spectrum, band_shares, welch};
pub use statistics::{MAX_CONDITION_NUMBER, autocorrelation, fit_percent, rms};
pub use termination::Termination;

use crate::scenario::{Scenario, ScenarioError, set_dotted};
use problem::{Problem, Segment, Setup};

/// Most windows one log may be split into.
pub const MAX_WINDOWS: usize = 1000;
/// Largest Jacobian (entries) a fit may build: 160 MB of doubles, checked before it is
/// allocated.
pub const MAX_JACOBIAN_ENTRIES: usize = 20_000_000;
/// Default limit on Levenberg–Marquardt's residual evaluations.
pub const DEFAULT_MAX_EVALUATIONS: usize = 200;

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

    fn field(field: Field, reason: impl Into<String>) -> IdentifyError {
        IdentifyError::Field {
            field,
            reason: reason.into(),
        }
    }
}

/// Where each window's initial state comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialState {
    /// The scenario's `initial_state` when the (single) window starts at the log's first
    /// row, estimated otherwise.
    #[default]
    Auto,
    /// The scenario's `initial_state` (one window from the log's first row only).
    Scenario,
    /// Estimated with the parameters, per window.
    Estimate,
}

impl crate::names::Named for InitialState {
    const WHAT: &'static str = "initial state";
    const NAMES: &'static [(Self, &'static str)] = &[
        (InitialState::Auto, "auto"),
        (InitialState::Scenario, "scenario"),
        (InitialState::Estimate, "estimate"),
    ];
}

impl std::str::FromStr for InitialState {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::names::parse(s)
    }
}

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

/// What to fit, over which part of the log.
#[derive(Debug, Clone)]
pub struct IdentifySpec {
    /// The keys to fit.
    pub fit: Vec<String>,
    /// The span of the log used (s); the whole log by default.
    pub range_s: Option<(f64, f64)>,
    /// Number of windows the span is split into.
    pub windows: usize,
    /// Where the windows' initial states come from.
    pub initial_state: InitialState,
    /// Limit on residual evaluations.
    pub max_evaluations: usize,
    /// Which solver; [`Solver::Auto`] chooses.
    pub solver: Solver,
    /// What is minimized (and, in a validation, what is compared).
    pub criterion: Criterion,
}

/// The least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// The block-arrow solver when several windows estimate their initial states, the
    /// dense one otherwise.
    #[default]
    Auto,
    /// MINPACK's Levenberg–Marquardt on the dense Jacobian (`levenberg-marquardt`).
    Dense,
    /// Levenberg–Marquardt on the block-arrow normal equations.
    Arrow,
}

impl Default for IdentifySpec {
    fn default() -> Self {
        IdentifySpec {
            fit: Vec::new(),
            range_s: None,
            windows: 1,
            initial_state: InitialState::Auto,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            solver: Solver::Auto,
            criterion: Criterion::OutputError,
        }
    }
}

/// Measured and simulated channels over the fitted windows.
#[derive(Debug, Clone, Serialize)]
pub struct Prediction {
    /// Sample times, window after window.
    pub t: Vec<f64>,
    /// Channel names.
    pub names: Vec<String>,
    /// Their units.
    pub units: Vec<&'static str>,
    /// Per channel, the log's values.
    pub measured: Vec<Vec<f64>>,
    /// Per channel, the model's.
    pub simulated: Vec<Vec<f64>>,
    /// Per channel, NRMSE fit (%) over all the windows together.
    pub fit_percent: Vec<f64>,
    /// Per channel, the mean over the windows of each window's own NRMSE fit (%): what
    /// MATLAB's `compare` reports window by window (a window's spread is its own, so
    /// this is the stricter number when the hub drifts between windows).
    pub window_fit_percent: Vec<f64>,
    /// Per channel, RMS of `measured - simulated` (channel unit).
    pub residual_rms: Vec<f64>,
    /// `Some(H)`: `simulated` holds `H`-step-ahead predictions through the EKF, not a
    /// simulation (the prediction-error criterion).
    pub horizon: Option<usize>,
    /// The number of samples of each window, in order (they sum to `t.len()`).
    pub window_rows: Vec<usize>,
}

impl Prediction {
    /// What the model's series is: a simulation, or predictions `horizon` ahead.
    pub fn criterion(&self) -> Criterion {
        match self.horizon {
            None => Criterion::OutputError,
            Some(horizon) => Criterion::PredictionError { horizon },
        }
    }

    /// Channel `c`'s windows, each a slice of `series` (`measured[c]`, `simulated[c]`
    /// or a residual of the same layout).
    fn windows_of<'a>(&self, series: &'a [f64]) -> Vec<&'a [f64]> {
        let mut at = 0;
        self.window_rows
            .iter()
            .map(|rows| {
                at += rows;
                &series[at - rows..at]
            })
            .collect()
    }

    /// The sample interval (s), from the first window.
    fn interval(&self) -> f64 {
        let rows = self.window_rows.first().copied().unwrap_or(0);
        if rows < 2 {
            return 0.0;
        }
        (self.t[rows - 1] - self.t[0]) / (rows - 1) as f64
    }

    /// The power spectral density of channel `c`'s residual `measured - simulated`,
    /// averaged over the windows (Welch, a segment per window, cut to the shortest);
    /// `None` for windows under 4 samples.
    pub fn residual_spectrum(&self, c: usize) -> Option<Spectrum> {
        let r: Vec<f64> = self.measured[c]
            .iter()
            .zip(&self.simulated[c])
            .map(|(a, b)| a - b)
            .collect();
        welch(&self.windows_of(&r), self.interval())
    }

    /// The power spectral density of channel `c`'s measurement, the same way.
    pub fn measured_spectrum(&self, c: usize) -> Option<Spectrum> {
        welch(&self.windows_of(&self.measured[c]), self.interval())
    }

    /// Channel `c`'s residual and measured power by band ([`BANDS_HZ`]); `None` for
    /// windows under 4 samples.
    pub fn band_shares(&self, c: usize) -> Option<Vec<BandShare>> {
        Some(band_shares(
            &self.residual_spectrum(c)?,
            &self.measured_spectrum(c)?,
        ))
    }
}

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The fitted keys, in order.
    pub keys: Vec<String>,
    /// The starting values.
    pub start: Vec<f64>,
    /// The estimates (the last iterate when not converged).
    pub estimates: Vec<f64>,
    /// Standard errors (`None` when not identifiable).
    pub std_errors: Option<Vec<f64>>,
    /// Correlation matrix of the estimates (`None` when not identifiable).
    pub correlation: Option<Vec<Vec<f64>>>,
    /// The condition number of the column-normalized Jacobian.
    pub condition_number: f64,
    /// Why the data do not determine the parameters, when they do not.
    pub unidentifiable: Option<String>,
    /// Whether Levenberg–Marquardt met its convergence test.
    pub converged: bool,
    /// How it stopped.
    pub termination: Termination,
    /// Accepted iterations (Jacobian evaluations).
    pub iterations: usize,
    /// Model simulations (residual evaluations plus sensitivity runs).
    pub simulations: usize,
    /// `1/2 sum r^2` of the weighted residuals at the estimate.
    pub cost: f64,
    /// Each window's span (s) and its initial state (estimated or the scenario's).
    pub windows: Vec<(f64, f64, Vec<f64>)>,
    /// Per channel, the weight's sigma (channel unit).
    pub sigma: Vec<f64>,
    /// The fitted data against the model at the estimate.
    pub prediction: Prediction,
    /// The scenario's TOML with the estimates written in.
    pub table: toml::Table,
    /// With `controller.delay_samples` among the keys: the input delay chosen (samples),
    /// and the cost `1/2 sum r^2` of the best fit at every delay tried, in order.
    pub delay: Option<(usize, Vec<(usize, f64)>)>,
    /// What was minimized.
    pub criterion: Criterion,
}

impl Identification {
    /// 95 % confidence intervals, `estimate -+ 1.96 std_error` (normal: the residuals
    /// number thousands, so Student's t is the normal to three digits).
    pub fn ci95(&self) -> Option<Vec<[f64; 2]>> {
        self.std_errors.as_ref().map(|se| {
            self.estimates
                .iter()
                .zip(se)
                .map(|(e, s)| [e - 1.96 * s, e + 1.96 * s])
                .collect()
        })
    }

    /// Per key, whether its 95 % interval reaches a value the scenario refuses (a
    /// damping ratio below zero, a negative inertia): the data do not exclude an
    /// unphysical value, so the estimate is weaker than its interval reads. The bound is
    /// the scenario's own validation: each end is written into the identified scenario
    /// and validated. `None` per key when the interval is inside, and for every key
    /// without intervals.
    pub fn interval_crossings(&self) -> Vec<Option<String>> {
        let (Some(ci), Ok(scenario)) = (self.ci95(), Scenario::from_table(self.table.clone()))
        else {
            return vec![None; self.keys.len()];
        };
        self.keys
            .iter()
            .zip(&ci)
            .map(|(name, ends)| {
                let key = FitKey::parse(name).ok()?;
                ends.iter().zip(["lower", "upper"]).find_map(|(&end, which)| {
                    let mut t = self.table.clone();
                    key.write(&mut t, end, &scenario).ok()?;
                    Scenario::validate_only(t).err().map(|e| {
                        format!("the interval's {which} end {end:.3e} is refused by the scenario: {e}")
                    })
                })
            })
            .collect()
    }

    /// Whether every parameter is determined by the data.
    pub fn identifiable(&self) -> bool {
        self.unidentifiable.is_none()
    }

    /// The identified scenario as TOML, headed by comments saying where the estimates
    /// came from (`source`) and how sure they are, or that they are not.
    pub fn to_toml(&self, source: &str) -> Result<String, toml::ser::Error> {
        use std::fmt::Write as _;
        let body = toml::to_string(&self.table)?;
        let mut head = format!("# Identified by `flexlink identify` from {source}.\n");
        match &self.std_errors {
            Some(se) => {
                for ((k, v), s) in self.keys.iter().zip(&self.estimates).zip(se) {
                    let _ = writeln!(head, "#   {k} = {v:.6e} +- {s:.2e} (1 standard error)");
                }
            }
            None => {
                let _ = writeln!(
                    head,
                    "# NOT IDENTIFIABLE: {}\n# The values below are one point of a family that fits equally well.",
                    self.unidentifiable.as_deref().unwrap_or("")
                );
            }
        }
        if let Criterion::PredictionError { horizon } = self.criterion {
            let _ = writeln!(
                head,
                "# Criterion: prediction error, {horizon} sample(s) ahead through the EKF."
            );
        }
        if let Some((d, _)) = &self.delay {
            let _ = writeln!(
                head,
                "#   {DELAY_KEY} = {d} (profiled over 0..={MAX_FIT_DELAY}: the lowest cost)"
            );
        }
        if !self.converged {
            let _ = writeln!(
                head,
                "# DID NOT CONVERGE ({}): the last iterate.",
                self.termination
            );
        }
        Ok(format!("{head}\n{body}"))
    }
}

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

/// Fit `spec.fit` of the scenario `table` to `log`.
/// The key of an input delay, profiled rather than fitted: the command logged at `t_k`
/// reaches the plant at `t_{k+d}` (the same meaning as in a closed loop).
pub const DELAY_KEY: &str = "controller.delay_samples";

/// The delays `identify` tries for [`DELAY_KEY`]: 0 to this many samples.
pub const MAX_FIT_DELAY: usize = 10;

/// Fit `spec.fit` to `log`: the grey-box output-error fit. The scenario's `[controller]
/// delay_samples` delays the logged commands on their way to the plant; an integer
/// input delay ([`DELAY_KEY`]) among the keys is profiled: the other keys are fitted at
/// every delay from 0 to [`MAX_FIT_DELAY`] samples and the delay with the smallest cost
/// kept (the standard errors are then those given that delay).
pub fn identify(
    table: &toml::Table,
    log: &ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Identification, IdentifyError> {
    if !spec.fit.iter().any(|k| k == DELAY_KEY) {
        return identify_continuous(table, log, spec);
    }
    let rest: Vec<String> = spec
        .fit
        .iter()
        .filter(|k| *k != DELAY_KEY)
        .cloned()
        .collect();
    if rest.is_empty() {
        return Err(IdentifyError::Key {
            key: DELAY_KEY.to_string(),
            reason: format!(
                "is profiled over 0..={MAX_FIT_DELAY} samples with the other keys fitted at \
                 each: name at least one other key"
            ),
        });
    }
    let sub = IdentifySpec {
        fit: rest,
        ..spec.clone()
    };
    let mut profile = Vec::with_capacity(MAX_FIT_DELAY + 1);
    let mut best: Option<(usize, Identification)> = None;
    for d in 0..=MAX_FIT_DELAY {
        let mut at = table.clone();
        set_dotted(&mut at, DELAY_KEY, toml::Value::Integer(d as i64)).map_err(|reason| {
            IdentifyError::Key {
                key: DELAY_KEY.to_string(),
                reason,
            }
        })?;
        let id = identify_continuous(&at, log, &sub)?;
        profile.push((d, id.cost));
        if best.as_ref().is_none_or(|(_, b)| id.cost < b.cost) {
            best = Some((d, id));
        }
    }
    let Some((d, mut id)) = best else {
        unreachable!("at least one delay is tried")
    };
    id.delay = Some((d, profile));
    Ok(id)
}

fn identify_continuous(
    table: &toml::Table,
    log: &ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Identification, IdentifyError> {
    let scenario = Scenario::from_table(table.clone()).map_err(IdentifyError::Scenario)?;
    // The logged commands reach the plant `[controller] delay_samples` later.
    let delayed = log.delayed(scenario.delay_samples);
    let log = &delayed;
    channel_names(&scenario)?;
    if spec.fit.is_empty() {
        return Err(IdentifyError::field(
            Field::Fit,
            "names no key: give the parameters to estimate, e.g. \
             plant.stiffness,plant.damping_ratio",
        ));
    }
    if spec.fit.len() > MAX_FIT_KEYS {
        return Err(IdentifyError::field(
            Field::Fit,
            format!("names {} keys; at most {MAX_FIT_KEYS}", spec.fit.len()),
        ));
    }
    let keys = spec
        .fit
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
    let start = keys
        .iter()
        .map(|k| k.start_value(table, &scenario))
        .collect::<Result<Vec<_>, _>>()?;
    let setup = setup(table, &scenario, &keys, &start, log, spec)?;
    // Every key must be one the scenario accepts as a real number: a perturbed copy
    // builds, or the key is named with the scenario's reason.
    for (j, k) in keys.iter().enumerate() {
        let mut theta = start.clone();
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
    let start_arm = setup.arm(&start)?;
    setup.predict(&start_arm, &setup.unpack(&setup.start(&start)).1)?;

    let solved = solve(
        &setup,
        setup.start(&start),
        spec.max_evaluations,
        spec.solver,
    )?;
    let z = solved.z;
    let (theta, x0) = setup.unpack(&z);
    let arm = setup.arm(&theta)?;
    let y_hat = setup.predict(&arm, &x0)?;
    let r = setup.residuals_of(&y_hat);
    let ssr: f64 = r.iter().map(|v| v * v).sum();
    let mut names: Vec<String> = keys.iter().map(|k| k.name.clone()).collect();
    let (residuals, unknowns) = (setup.n_residuals(), setup.n_unknowns());
    let cov = match solved.normal {
        // The initial states eliminated: the parameters' own normal matrix.
        Some(Some(schur)) => statistics::covariance(
            &schur,
            residuals,
            unknowns,
            &setup.scales,
            &theta,
            ssr,
            keys.len(),
            &names,
        ),
        Some(None) => statistics::Covariance {
            covariance: None,
            condition_number: f64::INFINITY,
            unidentifiable: Some(
                "a window's initial state is not determined by its measurements (too short a \
                 window, or a channel set that cannot observe the arm)"
                    .to_string(),
            ),
        },
        None => {
            for w in (0..setup.segments.len()).filter(|w| setup.segments[*w].estimated) {
                for i in 0..setup.n {
                    names.push(format!("window {w} initial state x[{i}]"));
                }
            }
            let jac: DMatrix<f64> = setup.jacobian(&z)?;
            statistics::covariance(
                &jac.tr_mul(&jac),
                residuals,
                unknowns,
                &setup.scales,
                &theta,
                ssr,
                keys.len(),
                &names,
            )
        }
    };
    let (std_errors, correlation) = match &cov.covariance {
        Some(c) => {
            let se: Vec<f64> = (0..keys.len()).map(|i| c[(i, i)].max(0.0).sqrt()).collect();
            let corr = (0..keys.len())
                .map(|a| {
                    (0..keys.len())
                        .map(|b| c[(a, b)] / (se[a] * se[b]))
                        .collect()
                })
                .collect();
            (Some(se), Some(corr))
        }
        None => (None, None),
    };
    let mut out_table = table.clone();
    for (k, v) in keys.iter().zip(&theta) {
        k.write(&mut out_table, *v, &scenario)?;
    }
    // Its own name, so that a comparison of the two tells them apart.
    out_table.insert(
        "name".to_string(),
        toml::Value::String(format!("{} (identified)", scenario.name)),
    );
    let prediction = setup.prediction(&y_hat);
    Ok(Identification {
        keys: names[..keys.len()].to_vec(),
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
        windows: setup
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
                (log.t[s.first], log.t[s.last - 1], x0)
            })
            .collect(),
        sigma: setup.weights.iter().map(|w| 1.0 / w).collect(),
        prediction,
        table: out_table,
        delay: None,
        criterion: spec.criterion,
    })
}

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

/// What a solver hands back.
struct Solved {
    z: Vec<f64>,
    converged: bool,
    termination: Termination,
    iterations: usize,
    simulations: usize,
    /// With the block-arrow solver: the parameters' Schur complement (`None` inside
    /// when an initial state is undetermined); `None` with the dense solver.
    normal: Option<Option<DMatrix<f64>>>,
}

/// Minimize from `z0`: MINPACK's Levenberg–Marquardt (the `levenberg-marquardt` crate)
/// on the dense Jacobian for one window; the block-arrow solver when several windows
/// each estimate their initial state, whose dense Jacobian would be mostly zeros.
fn solve(
    setup: &Setup,
    z0: Vec<f64>,
    max_evaluations: usize,
    solver: Solver,
) -> Result<Solved, IdentifyError> {
    let estimated = setup.segments.iter().filter(|s| s.estimated).count();
    let arrow = match solver {
        Solver::Auto => estimated > 1,
        Solver::Dense => false,
        Solver::Arrow => true,
    };
    if arrow {
        let report = arrow::minimize(setup, z0, max_evaluations)?;
        let normal = arrow::Normal::of(&report.blocks, setup.keys.len(), setup.n);
        return Ok(Solved {
            z: report.z,
            converged: report.converged,
            termination: report.termination,
            iterations: report.iterations,
            simulations: report.evaluations + report.iterations,
            normal: Some(normal.schur()),
        });
    }
    let problem = Problem {
        setup,
        z: DVector::from_vec(z0),
        jacobians: Default::default(),
        evaluations: Default::default(),
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(max_evaluations.max(1).div_ceil(setup.n_unknowns() + 1))
        .minimize(problem);
    let termination = Termination::of_lm(&report.termination);
    Ok(Solved {
        z: problem.z.as_slice().to_vec(),
        converged: termination.converged(),
        termination,
        iterations: problem.jacobians.get(),
        simulations: problem.evaluations.get() + problem.jacobians.get() + 1,
        normal: None,
    })
}

/// The windows, weights and scales of a fit.
fn setup<'a>(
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
    if spec.windows == 0 || spec.windows > MAX_WINDOWS {
        return Err(IdentifyError::field(
            Field::Windows,
            format!("{}: must be between 1 and {MAX_WINDOWS}", spec.windows),
        ));
    }
    let rows = last - first;
    if rows / spec.windows < 2 {
        return Err(IdentifyError::field(
            Field::Windows,
            format!(
                "{}: {rows} samples leave fewer than 2 per window",
                spec.windows
            ),
        ));
    }
    let predicted = spec.criterion != Criterion::OutputError;
    if predicted && spec.initial_state != InitialState::Auto {
        return Err(IdentifyError::field(
            Field::InitialState,
            "the prediction-error criterion's filter estimates every window's state from \
             its measurements; leave it at auto",
        ));
    }
    let estimated = match spec.initial_state {
        _ if predicted => false,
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
    };
    let sensors = scenario.sensors().ok_or_else(|| IdentifyError::Spec {
        reason: "the scenario has no [sensors]".to_string(),
    })?;
    let channels = crate::sensors::MeasurementModel::new(sensors, &scenario.plant);
    if predicted {
        let names = sensors.names();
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
    }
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
    let weights = (0..m)
        .map(|c| {
            let sigma = channels.channels[c].std;
            let sigma = if sigma > 0.0 {
                sigma
            } else {
                // No noise declared: weigh by a thousandth of the channel's spread, so
                // that channels of different units count alike (the covariance takes
                // the residuals' own variance, so only the ratio matters).
                let y = &log.channels[c][first..last];
                let mean = y.iter().sum::<f64>() / y.len() as f64;
                let spread = rms(&y.iter().map(|v| v - mean).collect::<Vec<_>>());
                if spread > 0.0 { 1e-3 * spread } else { 1.0 }
            };
            1.0 / sigma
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
        weights,
        n,
        criterion: spec.criterion,
    };
    let (mr, nu) = (setup.n_residuals(), setup.n_unknowns());
    if mr <= nu {
        return Err(IdentifyError::Spec {
            reason: format!(
                "the log is too short: {mr} measured values for {nu} unknowns ({} parameters{})",
                keys.len(),
                if estimated {
                    format!(" and {n} initial states per window")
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
    Ok(setup)
}

/// A window's starting state: positions that reproduce its first sample by least
/// squares (minimum norm), at rest.
fn initial_guess(
    channels: &crate::sensors::MeasurementModel,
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
    fn prediction(&self, y_hat: &[f64]) -> Prediction {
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
            horizon: self.criterion.horizon(),
            window_rows,
        }
    }
}
