//! The signals a controller can predict or constrain: the hub angle, a modal coordinate,
//! the tip deflection, the hub rate.

use serde::{Deserialize, Serialize};

use super::{ControlError, config_error};
use crate::model::FlexibleLink;

/// A predicted output of the MPC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Output {
    /// The hub angle (rad).
    Theta,
    /// Modal coordinate `i` (1-based).
    Mode(usize),
    /// The tip deflection `w(L) = sum phi_i(L) q_i` (m).
    Tip,
    /// The hub rate (rad/s).
    ThetaDot,
}

impl Output {
    /// The row `c` with `y = c x`, for a model of `n_modes` modes.
    /// `field` names the setting for an error (a mode the model lacks).
    pub fn row(
        &self,
        model: &FlexibleLink,
        c: &mut [f64],
        field: &str,
    ) -> Result<(), ControlError> {
        c.fill(0.0);
        match *self {
            Output::Theta => c[0] = 1.0,
            Output::ThetaDot => c[1 + model.n_modes()] = 1.0,
            Output::Mode(i) if (1..=model.n_modes()).contains(&i) => c[i] = 1.0,
            Output::Mode(i) => {
                return Err(config_error(
                    field,
                    format!(
                        "mode {i} does not exist in a {}-mode model",
                        model.n_modes()
                    ),
                ));
            }
            Output::Tip => {
                for (i, m) in model.coefficients().modes.iter().enumerate() {
                    c[1 + i] = m.tip_shape;
                }
            }
        }
        Ok(())
    }
}

impl std::str::FromStr for Output {
    type Err = String;

    /// `"theta"`, `"q1"`..`"q5"`, `"tip"` or `"theta_dot"`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "theta" => Ok(Output::Theta),
            "tip" => Ok(Output::Tip),
            "theta_dot" => Ok(Output::ThetaDot),
            _ => s
                .strip_prefix('q')
                .and_then(|i| i.parse::<usize>().ok())
                .filter(|i| (1..=crate::model::MAX_MODES).contains(i))
                .map(Output::Mode)
                .ok_or_else(|| {
                    format!("unknown output {s:?}: use theta, q1..q5, tip or theta_dot")
                }),
        }
    }
}

impl Output {
    /// The output's unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Output::Theta => "rad",
            Output::Mode(_) => "modal coordinate",
            Output::Tip => "m",
            Output::ThetaDot => "rad/s",
        }
    }
}

impl std::fmt::Display for Output {
    /// The name `from_str` reads.
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Output::Theta => write!(f, "theta"),
            Output::Mode(i) => write!(f, "q{i}"),
            Output::Tip => write!(f, "tip"),
            Output::ThetaDot => write!(f, "theta_dot"),
        }
    }
}
