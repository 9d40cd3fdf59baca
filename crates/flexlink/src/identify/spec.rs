//! What a fit is asked: the keys, the log's range and windows, the initial states, the
//! criterion and the solver.

use serde::Serialize;

use super::error::IdentifyError;
use super::field::Field;
use super::predictor::MAX_HORIZON;

/// The key of an input delay, profiled rather than fitted: the command logged at `t_k`
/// reaches the plant at `t_{k+d}` (the same meaning as in a closed loop).
pub const DELAY_KEY: &str = "controller.delay_samples";

/// The delays `identify` tries for [`DELAY_KEY`]: 0 to this many samples.
pub const MAX_FIT_DELAY: usize = 10;

/// Default limit on Levenberg–Marquardt's residual evaluations.
pub const DEFAULT_MAX_EVALUATIONS: usize = 200;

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
