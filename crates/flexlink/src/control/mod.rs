//! Controllers: the adaptive MPC (nominal control) and the sliding-mode layer on top.

mod baselines;
mod layers;
pub mod linear;
mod mpc;
mod open_loop;
mod output;
#[cfg(test)]
mod zoh_on_the_link;

use thiserror::Error;

use crate::model::{FlexibleLink, ModelError};
use crate::numerics::{DiscretizeError, QpError};

pub use baselines::*;
pub use layers::*;
pub use mpc::*;
pub use open_loop::OpenLoop;
pub use output::Output;

/// What a controller applies at one sample, and what it wants logged.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Nominal (AMPC) torque (N m).
    pub u_nom: f64,
    /// Sliding-mode correction (N m); 0 without a sliding-mode layer.
    pub u_ism: f64,
    /// Integral sliding variable `s`; 0 without a sliding-mode layer.
    pub s: f64,
    /// Largest slack of the soft output constraints at this sample (0 without).
    pub slack: f64,
    /// Whether a constraint of the MPC move was binding at this sample.
    pub constraint_active: bool,
}

impl Command {
    /// The torque applied to the plant, `u_nom + u_ism` (N m).
    pub fn torque(&self) -> f64 {
        self.u_nom + self.u_ism
    }
}

/// A sampled state-feedback controller: measured state in, the plant's input out (a
/// torque, or a voltage for a motor). A rig's channels reach one through
/// [`Measured`].
pub trait Controller {
    /// The command for the state `x` measured at time `t_s`. Called once per sample.
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError>;

    /// The state estimate the controller acted on, if it estimates (for logging).
    fn estimate(&self) -> Option<&[f64]> {
        None
    }

    /// The channels the controller read at this sample and their names, when it reads
    /// a rig's sensors rather than the state (for logging).
    fn measurement(&self) -> Option<(&[&'static str], &[f64])> {
        None
    }

    /// Follow the arm as the estimator now sees it (`[estimator] adapt`): `model` is the
    /// controller's model at the adapted keys' estimate, `input_bias` the estimated
    /// constant disturbance at the input (in its unit). Called after every estimator
    /// step; the AMPC re-linearizes on `model` and takes `input_bias` off its command,
    /// the sliding-mode layer predicts with it. A fixed-model controller ignores it.
    fn follow(&mut self, _model: &FlexibleLink, _input_bias: f64) {}

    /// The adapted keys' estimates, when the controller's estimator adapts any (for
    /// logging).
    fn parameters(&self) -> Option<Parameters<'_>> {
        None
    }

    /// Return the adapted keys' covariance to its start (the arm is known to have
    /// changed); `false` when the controller adapts no key.
    fn reset_adaptation(&mut self) -> bool {
        false
    }
}

/// The adapted keys' names, estimates and standard deviations, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters<'a> {
    /// The keys as written (`plant.tip_mass_kg`).
    pub names: &'a [String],
    /// Their units.
    pub units: &'a [&'static str],
    /// Their estimates.
    pub values: &'a [f64],
    /// Their standard deviations.
    pub std: &'a [f64],
}

/// A boxed controller stack is a controller, so that layers can wrap trait objects.
impl<C: Controller + ?Sized> Controller for Box<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        (**self).control(t_s, x)
    }

    fn estimate(&self) -> Option<&[f64]> {
        (**self).estimate()
    }

    fn measurement(&self) -> Option<(&[&'static str], &[f64])> {
        (**self).measurement()
    }

    fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        (**self).follow(model, input_bias)
    }

    fn parameters(&self) -> Option<Parameters<'_>> {
        (**self).parameters()
    }

    fn reset_adaptation(&mut self) -> bool {
        (**self).reset_adaptation()
    }
}

/// Errors of controller construction and of a control step.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    #[error("invalid controller setting `{field}`: {reason}")]
    /// A setting is out of range or inconsistent.
    InvalidConfig {
        /// The setting, placed in the scenario's tables.
        field: ConfigKey,
        /// Why.
        reason: String,
    },
    #[error("controller model: {0}")]
    /// The controller's model rejected its parameters or a state.
    Model(#[from] ModelError),
    #[error(
        "MPC Hessian is not positive definite (pivot {pivot:e} at row {row}); \
         the horizon problem is too ill-conditioned: increase `r_weight` or shorten `np`"
    )]
    /// The horizon problem's Hessian is numerically singular.
    Hessian {
        /// Row of the failing Cholesky pivot.
        row: usize,
        /// The pivot.
        pivot: f64,
    },
    #[error("controller model at the measured state: {0}")]
    /// The linearized model could not be discretized.
    Discretize(#[from] DiscretizeError),
    #[error(
        "the MPC problem is not finite ({what}): the measured state or the controller's \
         model went non-finite"
    )]
    /// A quantity of the step went NaN or infinite.
    NonFinite {
        /// Which.
        what: &'static str,
    },
    #[error(
        "hard constraints cannot all be met: {constraint} conflicts with {conflicting} \
         (make the output constraint `soft = true`, or loosen it)"
    )]
    /// Hard constraints of the move contradict each other.
    Infeasible {
        /// The constraint that could not be added, in the user's words.
        constraint: String,
        /// The active constraints it conflicts with.
        conflicting: String,
    },
    #[error("constrained MPC move: the QP solver stopped with status {status}")]
    /// The QP solver of the constrained move stopped without an answer.
    Qp {
        /// What the solver reported.
        status: QpError,
    },
    #[error("time: {reason}")]
    /// The sample's time is not after the last one (or not finite).
    Time {
        /// Why, with both times.
        reason: String,
    },
    #[error("measurement: {reason}")]
    /// The measurement handed to the controller is unusable (wrong length, not finite).
    Measurement {
        /// Why.
        reason: String,
    },
    #[error("state estimator: {reason}")]
    /// The state estimator failed.
    Estimator {
        /// Why.
        reason: &'static str,
    },
    #[error(
        "F g(x) = {value:e} is too close to zero: the sliding surface `ism.f` does not see \
         the input at this state"
    )]
    /// The sliding surface does not see the input at this state.
    SingularInputGain {
        /// `F g(x)`.
        value: f64,
    },
}

/// Where a controller's setting lives in a scenario, so that an error names the key the
/// user wrote without guessing from its spelling.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigKey {
    /// A key of the controller's own table (`np` of `[ampc]`, `alpha` of `[ism]`); the
    /// scenario puts the table in front.
    Own(String),
    /// A key outside it (`step_s`, `reference.theta_rad`), as the scenario spells it.
    Scenario(String),
}

impl ConfigKey {
    /// The dotted scenario key, for a controller configured from table `table`.
    pub fn in_table(&self, table: &str) -> String {
        match self {
            ConfigKey::Own(key) => format!("{table}.{key}"),
            ConfigKey::Scenario(key) => key.clone(),
        }
    }
}

impl std::fmt::Display for ConfigKey {
    /// The key as the controller knows it (relative to its table for [`ConfigKey::Own`]).
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            ConfigKey::Own(key) | ConfigKey::Scenario(key) => f.write_str(key),
        }
    }
}

/// A setting of the controller's own table is invalid.
pub(crate) fn config_error(field: impl Into<String>, reason: impl Into<String>) -> ControlError {
    ControlError::InvalidConfig {
        field: ConfigKey::Own(field.into()),
        reason: reason.into(),
    }
}

/// A scenario setting outside the controller's table (`step_s`, `[reference]`) is invalid.
pub(crate) fn scenario_config_error(
    field: impl Into<String>,
    reason: impl Into<String>,
) -> ControlError {
    ControlError::InvalidConfig {
        field: ConfigKey::Scenario(field.into()),
        reason: reason.into(),
    }
}

impl From<flexlink_core::ampc::AmpcError> for ControlError {
    fn from(e: flexlink_core::ampc::AmpcError) -> Self {
        use flexlink_core::ampc::AmpcError;
        match e {
            AmpcError::Link(e) => ControlError::Model(e.into()),
            AmpcError::Discretize(e) => ControlError::Discretize(e),
            AmpcError::Horizon(e) => e.into(),
            AmpcError::NonFinite => ControlError::NonFinite { what: "move" },
            AmpcError::Setting(field) => config_error(field, "not supported by the core"),
        }
    }
}

impl From<mpc::HorizonError> for ControlError {
    fn from(e: mpc::HorizonError) -> Self {
        match e {
            mpc::HorizonError::NotPositiveDefinite { row, pivot } => {
                ControlError::Hessian { row, pivot }
            }
            mpc::HorizonError::NonFinite => ControlError::NonFinite {
                what: "Hessian or gradient",
            },
        }
    }
}
