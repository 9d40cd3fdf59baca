//! The `[ism]` table: the sliding-mode layer's law, gains and surface.

use serde::Deserialize;

use super::error::{ScenarioError, invalid};
use crate::control::{IsmConfig, IsmLaw, SuperTwistingForm};
use crate::model::FlexibleLink;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum IsmKind {
    SuperTwisting,
    Sign,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum FormSpec {
    Eq34,
    Eq35,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct IsmSpec {
    pub(super) kind: IsmKind,
    pub(super) form: Option<FormSpec>,
    pub(super) alpha: Option<f64>,
    pub(super) lambda: Option<f64>,
    pub(super) v_m: Option<f64>,
    pub(super) k: Option<f64>,
    pub(super) f: Option<Vec<f64>>,
}

impl IsmSpec {
    pub(super) fn build(
        &self,
        model: &FlexibleLink,
        step_s: f64,
    ) -> Result<IsmConfig, ScenarioError> {
        let misplaced = |key: &str, kind: &str| {
            invalid(
                format!("ism.{key}"),
                format!("does not apply to kind = \"{kind}\""),
            )
        };
        let law = match self.kind {
            IsmKind::SuperTwisting => {
                if self.v_m.is_some() {
                    return Err(misplaced("v_m", "super-twisting"));
                }
                if self.k.is_some() {
                    return Err(misplaced("k", "super-twisting"));
                }
                IsmLaw::SuperTwisting {
                    form: match self.form.unwrap_or(FormSpec::Eq35) {
                        FormSpec::Eq34 => SuperTwistingForm::Eq34,
                        FormSpec::Eq35 => SuperTwistingForm::Eq35,
                    },
                    alpha: self.alpha.unwrap_or(5.0),
                    lambda: self.lambda.unwrap_or(2.0),
                }
            }
            IsmKind::Sign => {
                for (key, present) in [
                    ("form", self.form.is_some()),
                    ("alpha", self.alpha.is_some()),
                    ("lambda", self.lambda.is_some()),
                ] {
                    if present {
                        return Err(misplaced(key, "sign"));
                    }
                }
                IsmLaw::Sign {
                    v_m: self.v_m.unwrap_or(0.4),
                    k: self.k.unwrap_or(1.0),
                }
            }
        };
        let f = surface_vector(self.f.as_deref(), model.n_modes())?;
        Ok(IsmConfig {
            law,
            f,
            sample_time_s: step_s,
        })
    }
}

/// The sliding-surface vector for a model of `n_modes` modes: given in full, given as
/// the four entries `[theta, q_1, theta_dot, q_1_dot]` (zeros elsewhere), or the
/// paper's default `[0, 0, 1, 1]`.
fn surface_vector(given: Option<&[f64]>, n_modes: usize) -> Result<Vec<f64>, ScenarioError> {
    let n = 2 * (n_modes + 1);
    let p = n_modes + 1;
    let four = [0.0, 0.0, 1.0, 1.0];
    let given = given.unwrap_or(&four);
    if given.iter().any(|v| !v.is_finite()) {
        return Err(invalid("ism.f", "entries must be finite"));
    }
    if given.len() == n {
        return Ok(given.to_vec());
    }
    if given.len() == 4 {
        let mut f = vec![0.0; n];
        f[0] = given[0];
        f[1] = given[1];
        f[p] = given[2];
        f[p + 1] = given[3];
        return Ok(f);
    }
    Err(invalid(
        "ism.f",
        format!(
            "must have {n} entries (one per state) or 4 ([theta, q_1, theta_dot, q_1_dot]), got {}",
            given.len()
        ),
    ))
}
