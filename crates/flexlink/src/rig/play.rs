//! What `flexlink rig --play FILE` answers a rig with instead of a controller: a logged
//! input profile (an identification experiment of `flexlink excite`), optionally under
//! the proportional hub-angle loop the experiment was designed with, so that the
//! experiment runs on the arm through the same safety layer as a controller would.

use crate::control::{Command, ControlError, Measured, Parameters};
use crate::scenario::Scenario;
use crate::sensors::ChannelKind;
use crate::sim::InputProfile;

use super::RigError;

/// What the rig server drives: a measurement in, a command out.
pub trait RigController {
    /// How many values a measurement has.
    fn measurement_len(&self) -> usize;
    /// The command for measurement `y` read at rig time `t_s`.
    fn step_measured(&mut self, t_s: f64, y: &[f64]) -> Result<Command, ControlError>;
    /// The state estimate behind the last command, if any (logged; `[safety]`'s
    /// `tip_limit_m` and rate limit read it).
    fn estimate(&self) -> Option<&[f64]>;
    /// The adapted keys' estimates behind the last command (`[estimator] adapt`;
    /// logged as `p_<key>`).
    fn parameters(&self) -> Option<Parameters<'_>> {
        None
    }
}

impl<C: crate::control::Controller> RigController for Measured<C> {
    fn measurement_len(&self) -> usize {
        Measured::measurement_len(self)
    }
    fn step_measured(&mut self, t_s: f64, y: &[f64]) -> Result<Command, ControlError> {
        Measured::step_measured(self, t_s, y)
    }
    fn estimate(&self) -> Option<&[f64]> {
        Measured::estimate(self)
    }
    fn parameters(&self) -> Option<Parameters<'_>> {
        Measured::parameters(self)
    }
}

/// A profile played as the command: `u = profile(t) - kp (theta_encoder - theta_0)`.
pub struct Player {
    profile: InputProfile,
    kp: Option<f64>,
    encoder: usize,
    theta0: f64,
    m: usize,
}

impl Player {
    /// Play `profile` on `scenario`'s rig; `kp` closes the P loop on its encoder channel
    /// (the one `flexlink excite --closed-loop-kp` simulated).
    pub fn new(
        scenario: &Scenario,
        profile: InputProfile,
        kp: Option<f64>,
    ) -> Result<Player, RigError> {
        let names = scenario.measurement_names();
        let m = if names.is_empty() {
            scenario.plant.n_states()
        } else {
            names.len()
        };
        // Without [sensors] the measurement is the state, whose first entry is theta.
        let encoder = if names.is_empty() {
            Some(0)
        } else {
            names.iter().position(|n| *n == ChannelKind::Encoder.name())
        };
        if let Some(k) = kp
            && !(k.is_finite() && k >= 0.0)
        {
            return Err(RigError::Setup(format!(
                "closed_loop_kp (the P hub loop's gain) must be finite and not negative, got {k}"
            )));
        }
        let encoder = match (kp, encoder) {
            (Some(_), None) => {
                return Err(RigError::Setup(
                    "closed_loop_kp closes the loop on the encoder, which the scenario's \
                     [sensors] do not list"
                        .to_string(),
                ));
            }
            (_, e) => e.unwrap_or(0),
        };
        Ok(Player {
            profile,
            kp,
            encoder,
            theta0: scenario.initial_state[0],
            m,
        })
    }
}

impl RigController for Player {
    fn measurement_len(&self) -> usize {
        self.m
    }

    fn step_measured(&mut self, t_s: f64, y: &[f64]) -> Result<Command, ControlError> {
        if y.len() != self.m {
            return Err(ControlError::Measurement {
                reason: format!("y has {} values, expected {}", y.len(), self.m),
            });
        }
        let mut u = self.profile.at(self.profile.start_s() + t_s);
        if let Some(kp) = self.kp {
            u -= kp * (y[self.encoder] - self.theta0);
        }
        Ok(Command {
            u_nom: u,
            ..Command::default()
        })
    }

    fn estimate(&self) -> Option<&[f64]> {
        None
    }
}
