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
mod criterion;
mod delay;
mod error;
mod excitation;
mod field;
mod fit;
mod log;
mod log_check;
mod predictor;
mod problem;
mod request;
mod result;
mod sensitivity;
mod setup;
mod solve;
mod spec;
mod spectrum;
mod statistics;
mod termination;
mod validate;

pub use crate::scenario::{FitKey, MAX_FIT_KEYS, lookup};
pub use delay::identify;
pub use error::IdentifyError;
pub use excitation::{ExcitationSpec, Signal, limit_of, simulate_experiment};
pub use field::{Door, Field};
pub use fit::{DEFAULT_SCENARIO_TOML, channel_names};
pub use log::{ColumnMap, ExperimentLog, parse_column_map, parse_range};
pub use log_check::{LogCheck, SignCheck, check_log};
pub use predictor::MAX_HORIZON;
pub use request::{Holdout, IdentifyRequest};
pub use result::{FittedWindow, Identification, Prediction};
pub use sensitivity::{Perturbed, SensedPlant, Window, simulate, simulate_with_sensitivity};
pub use setup::{MAX_JACOBIAN_ENTRIES, MAX_WINDOWS};
pub use spec::{
    Criterion, DEFAULT_MAX_EVALUATIONS, DELAY_KEY, IdentifySpec, InitialState, MAX_FIT_DELAY,
    Solver,
};
pub use spectrum::{BANDS_HZ, BandShare, Spectrum, band_shares, welch};
pub use statistics::{MAX_CONDITION_NUMBER, autocorrelation, fit_percent, rms};
pub use termination::Termination;
pub use validate::{matching_windows, validate};
