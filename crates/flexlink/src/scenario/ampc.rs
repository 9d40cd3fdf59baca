//! The `[ampc]` table and its `[[ampc.constraint]]` tables.

use serde::Deserialize;

use super::error::{ScenarioError, invalid};
use super::one_or_many::OneOrMany;
use crate::control::{
    AmpcConfig, DEFAULT_POINTS, HorizonMethod, InputConstraints, Instants, Output, OutputConstraint,
};
use crate::numerics::Discretization;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct AmpcSpec {
    pub(super) np: usize,
    pub(super) nc: usize,
    pub(super) q_weights: Vec<f64>,
    pub(super) r_weight: OneOrMany,
    pub(super) discretization: Discretization,
    pub(super) horizon: HorizonMethod,
    pub(super) u_min_nm: Option<f64>,
    pub(super) u_max_nm: Option<f64>,
    pub(super) du_max_nm: Option<f64>,
    pub(super) outputs: Vec<String>,
    pub(super) constraint: Vec<ConstraintSpec>,
}

/// One `[[ampc.constraint]]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConstraintSpec {
    pub(super) output: String,
    pub(super) min: Option<f64>,
    pub(super) max: Option<f64>,
    pub(super) points: Option<usize>,
    pub(super) at: Option<Vec<usize>>,
    #[serde(default = "default_soft")]
    pub(super) soft: bool,
    pub(super) penalty: Option<f64>,
}

pub(super) fn default_soft() -> bool {
    true
}

impl ConstraintSpec {
    pub(super) fn build(&self, i: usize) -> Result<OutputConstraint, ScenarioError> {
        let field = |key: &str| format!("ampc.constraint[{i}].{key}");
        let output = self
            .output
            .parse::<Output>()
            .map_err(|reason| invalid(field("output"), reason))?;
        let instants = match (&self.points, &self.at) {
            (Some(_), Some(_)) => {
                return Err(invalid(field("at"), "give `points` or `at`, not both"));
            }
            (Some(k), None) => Instants::Spread(*k),
            (None, Some(at)) => Instants::At(at.clone()),
            (None, None) => Instants::Spread(DEFAULT_POINTS),
        };
        if !self.soft && self.penalty.is_some() {
            return Err(invalid(
                field("penalty"),
                "applies to soft constraints only (this one has `soft = false`)",
            ));
        }
        Ok(OutputConstraint {
            output,
            min: self.min,
            max: self.max,
            instants,
            soft: self.soft,
            penalty: self.penalty,
        })
    }
}

impl Default for AmpcSpec {
    fn default() -> Self {
        let d = AmpcConfig::default();
        AmpcSpec {
            np: d.np,
            nc: d.nc,
            q_weights: d.q_weights.to_vec(),
            r_weight: OneOrMany::One(d.r_weights[0]),
            discretization: d.discretization,
            horizon: d.horizon,
            u_min_nm: None,
            u_max_nm: None,
            du_max_nm: None,
            outputs: vec!["theta".to_string(), "q1".to_string()],
            constraint: Vec::new(),
        }
    }
}

impl AmpcSpec {
    /// The AMPC's configuration at the sample time `step_s`, for the setpoints
    /// `reference`; it plans with the actuator's `torque_limit_nm` unless `u_min_nm` or
    /// `u_max_nm` say otherwise.
    pub(super) fn build(
        &self,
        step_s: f64,
        reference: [f64; 2],
        torque_limit_nm: Option<f64>,
    ) -> Result<AmpcConfig, ScenarioError> {
        let spec = self;
        if spec.q_weights.len() != 2 {
            return Err(invalid(
                "ampc.q_weights",
                format!(
                    "expected 2 weights [theta, q_1], got {}",
                    spec.q_weights.len()
                ),
            ));
        }
        if spec.outputs.len() != 2 {
            return Err(invalid(
                "ampc.outputs",
                format!("expected 2 outputs, got {}", spec.outputs.len()),
            ));
        }
        let parse_output = |s: &String| {
            s.parse::<Output>()
                .map_err(|reason| invalid("ampc.outputs", reason))
        };
        let outputs = [
            parse_output(&spec.outputs[0])?,
            parse_output(&spec.outputs[1])?,
        ];
        Ok(AmpcConfig {
            outputs,
            np: spec.np,
            nc: spec.nc,
            q_weights: [spec.q_weights[0], spec.q_weights[1]],
            r_weights: match &spec.r_weight {
                OneOrMany::One(r) => vec![*r],
                OneOrMany::Many(rs) => rs.clone(),
            },
            discretization: spec.discretization,
            horizon: spec.horizon,
            sample_time_s: step_s,
            reference,
            constraints: InputConstraints {
                // The MPC plans with the actuator's limit unless told otherwise.
                u_min_nm: spec.u_min_nm.or(match (spec.u_max_nm, torque_limit_nm) {
                    (None, Some(l)) => Some(-l),
                    _ => None,
                }),
                u_max_nm: spec.u_max_nm.or(match (spec.u_min_nm, torque_limit_nm) {
                    (None, Some(l)) => Some(l),
                    _ => None,
                }),
                du_max_nm: spec.du_max_nm,
            },
            output_constraints: spec
                .constraint
                .iter()
                .enumerate()
                .map(|(i, c)| c.build(i))
                .collect::<Result<_, _>>()?,
            // `[controller] command_filter_hz`, set with the controller table.
            command_filter_hz: None,
        })
    }
}
