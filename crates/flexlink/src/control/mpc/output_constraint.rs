//! Bounds on predicted outputs over the prediction horizon (`[[ampc.constraint]]`):
//! what a user declares, its validation, and the prediction instants it resolves to.
//!
//! A constraint holds at a few instants of the horizon, not at all `Np`: `points = K`
//! spreads `K` instants evenly from the next sample to the end of the horizon, `at`
//! lists them. A soft constraint (the default) gets a slack `eps >= 0` with the exact
//! penalty `penalty * (eps + eps^2 / 2)`: the QP stays feasible whatever the plant does,
//! and when the hard problem is feasible and `penalty` exceeds the constraint's
//! multipliers the slack is exactly zero, so the soft move equals the hard one. The
//! default penalty is, as MATLAB's MPC Toolbox sets its ECR weight, [`PENALTY_FACTOR`]
//! times the largest weight of the MPC cost (5e8 for the paper's tuning; the multipliers
//! of a 5 cm tip bound on paper case 3 reach 7e7).

use crate::control::Output;
use crate::control::{ControlError, config_error};

/// Instants per constraint when neither `points` nor `at` is given.
pub const DEFAULT_POINTS: usize = 20;
/// Slack weight of a soft constraint when `penalty` is not given, relative to the
/// largest weight of the MPC cost.
pub const PENALTY_FACTOR: f64 = 1e5;
/// Most output constraints per controller.
pub const MAX_OUTPUT_CONSTRAINTS: usize = 16;
/// Most prediction instants over all output constraints (each is up to two QP rows,
/// solved every sample).
pub const MAX_CONSTRAINT_INSTANTS: usize = 2000;

/// Where over the horizon a constraint is enforced.
#[derive(Debug, Clone, PartialEq)]
pub enum Instants {
    /// `K` instants spread evenly over `1..=Np` (both ends included).
    Spread(usize),
    /// The given prediction samples (1-based, within `1..=Np`).
    At(Vec<usize>),
}

/// A bound on one predicted output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputConstraint {
    /// The bounded output.
    pub output: Output,
    /// Lower bound, in the output's unit (rad, m, rad/s).
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
    /// Where over the horizon it holds.
    pub instants: Instants,
    /// Soft (slack with an exact penalty) or hard.
    pub soft: bool,
    /// Slack weight of a soft constraint; `None`: [`PENALTY_FACTOR`] times the largest
    /// weight of the MPC cost.
    pub penalty: Option<f64>,
}

impl OutputConstraint {
    /// A soft bound at the default instants.
    pub fn soft(output: Output, min: Option<f64>, max: Option<f64>) -> Self {
        OutputConstraint {
            output,
            min,
            max,
            instants: Instants::Spread(DEFAULT_POINTS),
            soft: true,
            penalty: None,
        }
    }

    /// Checks against the prediction horizon `np`; errors name `constraint[index].<key>`.
    pub fn validate(&self, index: usize, np: usize) -> Result<(), ControlError> {
        let field = |key: &str| format!("constraint[{index}].{key}");
        for (key, v) in [("min", self.min), ("max", self.max)] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(config_error(
                    field(key),
                    format!("must be finite, got {v:?}"),
                ));
            }
        }
        match (self.min, self.max) {
            (None, None) => {
                return Err(config_error(
                    field("max"),
                    "give `min`, `max` or both: a constraint without a bound binds nothing",
                ));
            }
            (Some(lo), Some(hi)) if lo > hi => {
                return Err(config_error(
                    field("min"),
                    format!("must not exceed max = {hi:?}, got {lo:?}"),
                ));
            }
            _ => {}
        }
        match &self.instants {
            Instants::Spread(0) => return Err(config_error(field("points"), "must be at least 1")),
            Instants::Spread(k) if *k > np => {
                return Err(config_error(
                    field("points"),
                    format!("{k} instants do not fit in the prediction horizon np = {np}"),
                ));
            }
            Instants::At(at) if at.is_empty() => {
                return Err(config_error(field("at"), "must list at least one sample"));
            }
            Instants::At(at) => {
                if let Some(j) = at.iter().find(|j| !(1..=np).contains(*j)) {
                    return Err(config_error(
                        field("at"),
                        format!("sample {j} is outside the prediction horizon 1..={np}"),
                    ));
                }
            }
            Instants::Spread(_) => {}
        }
        if let Some(p) = self.penalty
            && !(p.is_finite() && p > 0.0)
        {
            return Err(config_error(
                field("penalty"),
                format!("must be a positive finite number, got {p:?}"),
            ));
        }
        Ok(())
    }

    /// The prediction samples it holds at, ascending, without repeats.
    pub fn resolve_instants(&self, np: usize) -> Vec<usize> {
        let mut js = match &self.instants {
            Instants::Spread(1) => vec![1],
            Instants::Spread(k) => (0..*k)
                .map(|i| 1 + ((i * (np - 1)) as f64 / (*k - 1) as f64).round() as usize)
                .collect(),
            Instants::At(at) => at.clone(),
        };
        js.sort_unstable();
        js.dedup();
        js
    }

    /// `min <= output` and `output <= max` as text, for messages.
    pub fn describe(&self) -> String {
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("{lo:?} <= {} <= {hi:?}", self.output),
            (Some(lo), None) => format!("{} >= {lo:?}", self.output),
            (None, Some(hi)) => format!("{} <= {hi:?}", self.output),
            (None, None) => format!("{} unbounded", self.output),
        }
    }
}

/// All constraints: each valid, within the count limits.
pub fn validate_all(constraints: &[OutputConstraint], np: usize) -> Result<(), ControlError> {
    if constraints.len() > MAX_OUTPUT_CONSTRAINTS {
        return Err(config_error(
            "constraint",
            format!(
                "{} output constraints exceed the limit {MAX_OUTPUT_CONSTRAINTS}",
                constraints.len()
            ),
        ));
    }
    let mut total = 0usize;
    for (i, c) in constraints.iter().enumerate() {
        c.validate(i, np)?;
        total += match &c.instants {
            Instants::Spread(k) => *k,
            Instants::At(at) => at.len(),
        };
    }
    if total > MAX_CONSTRAINT_INSTANTS {
        return Err(config_error(
            "constraint",
            format!(
                "{total} constrained instants in all exceed the limit {MAX_CONSTRAINT_INSTANTS}"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_instants_cover_the_horizon_evenly() {
        let c = OutputConstraint::soft(Output::Tip, None, Some(0.02));
        let js = c.resolve_instants(2000);
        assert_eq!(js.len(), 20);
        assert_eq!((js[0], js[19]), (1, 2000));
        // Gaps of (2000 - 1) / 19 = 105.2 samples, rounded.
        assert!(js.windows(2).all(|w| (105..=106).contains(&(w[1] - w[0]))));
        let few = OutputConstraint {
            instants: Instants::Spread(3),
            ..c.clone()
        };
        assert_eq!(few.resolve_instants(3), vec![1, 2, 3]);
        let at = OutputConstraint {
            instants: Instants::At(vec![50, 5, 50, 1]),
            ..c
        };
        assert_eq!(at.resolve_instants(100), vec![1, 5, 50]);
    }

    #[test]
    fn bad_constraints_name_their_key() {
        let ok = OutputConstraint::soft(Output::Theta, Some(-1.0), Some(1.0));
        let field_of = |c: OutputConstraint| match c.validate(3, 100) {
            Err(ControlError::InvalidConfig { field, .. }) => field.to_string(),
            other => panic!("{other:?}"),
        };
        let cases = [
            (
                OutputConstraint {
                    min: Some(2.0),
                    ..ok.clone()
                },
                "constraint[3].min",
            ),
            (
                OutputConstraint {
                    instants: Instants::Spread(0),
                    ..ok.clone()
                },
                "constraint[3].points",
            ),
            (
                OutputConstraint {
                    instants: Instants::Spread(101),
                    ..ok.clone()
                },
                "constraint[3].points",
            ),
            (
                OutputConstraint {
                    instants: Instants::At(vec![0]),
                    ..ok.clone()
                },
                "constraint[3].at",
            ),
            (
                OutputConstraint {
                    penalty: Some(-1.0),
                    ..ok.clone()
                },
                "constraint[3].penalty",
            ),
            (
                OutputConstraint {
                    min: None,
                    max: None,
                    ..ok.clone()
                },
                "constraint[3].max",
            ),
        ];
        for (c, want) in cases {
            assert_eq!(field_of(c), want);
        }
        assert!(ok.validate(0, 100).is_ok());
    }
}
