//! The `[controller]` table: which nominal controller runs (the paper's AMPC or a
//! baseline), its gains, and the tuning rules that fill in the gains not given.

use serde::Deserialize;

use super::error::{ScenarioError, control_error, invalid};
use super::tuning_rules as tuning;
use crate::control::linear::{SampledLink, close_loop, closed_loop_flexible_mode};
use crate::control::{Ampc, ControlError, Lqr, MAX_DELAY_SAMPLES};
use crate::control::{AmpcConfig, LqrConfig, PdConfig, ReferenceStep, Shaper, ShaperKind};
use crate::model::FlexibleLink;
use nalgebra::{DMatrix, DVector};

/// The controller kinds, as `controller.kind` spells them.
pub const KINDS: [&str; 4] = ["ampc", "lqr", "pd", "shaped-pd"];

/// The controller `controller.kind` names, without its gains ([`ControllerKind`] carries
/// them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerName {
    /// The paper's adaptive MPC.
    Ampc,
    /// LQR on the link linearized at rest.
    Lqr,
    /// PD on the hub angle with strain feedback.
    Pd,
    /// PD + strain on an input-shaped reference.
    ShapedPd,
}

impl ControllerName {
    /// Every kind, in the order of [`KINDS`].
    pub const ALL: [ControllerName; 4] = [
        ControllerName::Ampc,
        ControllerName::Lqr,
        ControllerName::Pd,
        ControllerName::ShapedPd,
    ];

    /// As `controller.kind` spells it.
    pub fn name(self) -> &'static str {
        KINDS[ControllerName::ALL
            .iter()
            .position(|k| *k == self)
            .unwrap_or(0)]
    }
}

impl crate::names::Named for ControllerName {
    const WHAT: &'static str = "controller kind";
    const NAMES: &'static [(Self, &'static str)] = &[
        (ControllerName::Ampc, KINDS[0]),
        (ControllerName::Lqr, KINDS[1]),
        (ControllerName::Pd, KINDS[2]),
        (ControllerName::ShapedPd, KINDS[3]),
    ];
}

impl std::str::FromStr for ControllerName {
    type Err = String;

    fn from_str(s: &str) -> Result<ControllerName, String> {
        crate::names::parse(s)
    }
}

/// Length of the AMPC step response the PD bandwidth rule measures (s): the paper's
/// AMPC settles in about 2 s.
const BANDWIDTH_PROBE_S: f64 = 20.0;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ControllerSpec {
    kind: Option<String>,
    shaper: Option<String>,
    q_weights: Option<Vec<f64>>,
    r_weight: Option<f64>,
    integral: Option<bool>,
    q_integral: Option<f64>,
    kp: Option<f64>,
    kd: Option<f64>,
    k_strain: Option<f64>,
    bandwidth_rad_s: Option<f64>,
    delay_samples: Option<usize>,
    command_filter_hz: Option<f64>,
    oracle: Option<bool>,
}

impl ControllerSpec {
    /// `controller.delay_samples`: 0 by default, at most [`MAX_DELAY_SAMPLES`].
    pub(super) fn delay_samples(&self) -> Result<usize, ScenarioError> {
        let d = self.delay_samples.unwrap_or(0);
        if d > MAX_DELAY_SAMPLES {
            return Err(invalid(
                "controller.delay_samples",
                format!("at most {MAX_DELAY_SAMPLES} samples, got {d}"),
            ));
        }
        Ok(d)
    }

    /// `controller.oracle`: false by default.
    pub(super) fn oracle(&self) -> bool {
        self.oracle.unwrap_or(false)
    }

    /// `controller.command_filter_hz`: none by default (checked with the AMPC's tuning).
    pub(super) fn command_filter_hz(&self) -> Option<f64> {
        self.command_filter_hz
    }
}

/// The nominal controller of a scenario, its gains resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerKind {
    /// The paper's adaptive MPC (tuned by `[ampc]`).
    Ampc,
    /// LQR on the link linearized at rest.
    Lqr(LqrConfig),
    /// PD on the hub angle with strain feedback.
    Pd(PdConfig),
    /// PD + strain on an input-shaped reference.
    ShapedPd(PdConfig),
}

impl ControllerKind {
    /// Which kind it is, without its gains.
    pub fn kind(&self) -> ControllerName {
        match self {
            ControllerKind::Ampc => ControllerName::Ampc,
            ControllerKind::Lqr(_) => ControllerName::Lqr,
            ControllerKind::Pd(_) => ControllerName::Pd,
            ControllerKind::ShapedPd(_) => ControllerName::ShapedPd,
        }
    }
}

/// The `[controller]` table resolved: the kind, the shaper on its reference, and how
/// the gains not given were chosen (one line per rule, for reports).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerChoice {
    /// Which controller and its gains.
    pub kind: ControllerKind,
    /// The input shaper on the hub-angle reference, if any.
    pub shaper: Option<Shaper>,
    /// The tuning rules that chose gains, with the values they gave.
    pub tuning: Vec<String>,
}

impl ControllerChoice {
    /// The paper's AMPC, unshaped.
    pub fn ampc() -> Self {
        ControllerChoice {
            kind: ControllerKind::Ampc,
            shaper: None,
            tuning: Vec::new(),
        }
    }

    /// `controller.kind` as written in a scenario.
    pub fn name(&self) -> &'static str {
        self.kind.kind().name()
    }
}

fn positive(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {v:?}"),
        ))
    }
}

impl ControllerSpec {
    /// `controller.kind` (the AMPC when absent).
    pub(super) fn kind(&self) -> Result<ControllerName, ScenarioError> {
        match &self.kind {
            None => Ok(ControllerName::Ampc),
            Some(name) => name
                .parse()
                .map_err(|reason| invalid("controller.kind", reason)),
        }
    }

    /// The keys given, by name, for the wrong-kind check.
    fn given(&self) -> [(&'static str, bool); 11] {
        [
            ("oracle", self.oracle.is_some()),
            ("command_filter_hz", self.command_filter_hz.is_some()),
            ("shaper", self.shaper.is_some()),
            ("q_weights", self.q_weights.is_some()),
            ("r_weight", self.r_weight.is_some()),
            ("integral", self.integral.is_some()),
            ("q_integral", self.q_integral.is_some()),
            ("kp", self.kp.is_some()),
            ("kd", self.kd.is_some()),
            ("k_strain", self.k_strain.is_some()),
            ("bandwidth_rad_s", self.bandwidth_rad_s.is_some()),
        ]
    }

    /// Resolve the table for the controller's `model`; `ampc` is the scenario's AMPC
    /// tuning (the reference and sample time for every kind, and the yardstick of the
    /// tuning rules).
    pub(super) fn build(
        &self,
        model: &FlexibleLink,
        ampc: &AmpcConfig,
    ) -> Result<ControllerChoice, ScenarioError> {
        let kind = self.kind()?;
        let applies: &[&str] = match kind {
            ControllerName::Ampc => &["shaper", "command_filter_hz", "oracle"],
            ControllerName::Lqr => &["shaper", "q_weights", "r_weight", "integral", "q_integral"],
            ControllerName::Pd => &["kp", "kd", "k_strain", "bandwidth_rad_s"],
            ControllerName::ShapedPd => &["shaper", "kp", "kd", "k_strain", "bandwidth_rad_s"],
        };
        if let Some((key, _)) = self
            .given()
            .into_iter()
            .find(|(key, given)| *given && !applies.contains(key))
        {
            let hint = if key == "shaper" && kind == ControllerName::Pd {
                " (a shaped PD is kind = \"shaped-pd\")"
            } else {
                ""
            };
            return Err(invalid(
                format!("controller.{key}"),
                format!("does not apply to kind = \"{}\"{hint}", kind.name()),
            ));
        }
        let shaper_kind = match (&self.shaper, kind) {
            (Some(s), _) => Some(
                s.parse::<ShaperKind>()
                    .map_err(|reason| invalid("controller.shaper", reason))?,
            ),
            (None, ControllerName::ShapedPd) => Some(ShaperKind::Zvd),
            (None, _) => None,
        };
        let mut tuning = Vec::new();
        let kind = match kind {
            ControllerName::Ampc => ControllerKind::Ampc,
            ControllerName::Lqr => ControllerKind::Lqr(self.lqr(model, ampc, &mut tuning)?),
            ControllerName::Pd => ControllerKind::Pd(self.pd(model, ampc, false, &mut tuning)?),
            ControllerName::ShapedPd => {
                ControllerKind::ShapedPd(self.pd(model, ampc, true, &mut tuning)?)
            }
        };
        let shaper = match shaper_kind {
            None => None,
            Some(s) => Some(shaper_for(s, &kind, model, ampc, &mut tuning)?),
        };
        Ok(ControllerChoice {
            kind,
            shaper,
            tuning,
        })
    }

    fn lqr(
        &self,
        model: &FlexibleLink,
        ampc: &AmpcConfig,
        tuning: &mut Vec<String>,
    ) -> Result<LqrConfig, ScenarioError> {
        let n = model.n_states();
        let q_weights = match &self.q_weights {
            Some(q) => q.clone(),
            None => {
                // The AMPC's output weights on the states its outputs are.
                let mut q = vec![0.0; n];
                let mut row = vec![0.0; n];
                for (output, w) in ampc.outputs.iter().zip(ampc.q_weights) {
                    output
                        .row(model, &mut row, "outputs")
                        .map_err(|e| control_error("ampc", e))?;
                    for (qi, ri) in q.iter_mut().zip(&row) {
                        *qi += w * ri * ri;
                    }
                }
                tuning.push(format!(
                    "q_weights = {q:?}: the AMPC's output weights on the states they weigh"
                ));
                q
            }
        };
        let r_weight = match self.r_weight {
            Some(r) => r,
            None => {
                let r = ampc.r_weights[0];
                tuning.push(format!("r_weight = {r:?}: the AMPC's move weight"));
                r
            }
        };
        let integral_weight = match (self.integral.unwrap_or(false), self.q_integral) {
            (false, Some(_)) => {
                return Err(invalid(
                    "controller.q_integral",
                    "applies with integral = true only",
                ));
            }
            (false, None) => None,
            (true, Some(w)) => Some(positive("controller.q_integral", w)?),
            (true, None) => {
                let w = q_weights[0];
                tuning.push(format!("q_integral = {w:?}: the hub-angle weight"));
                Some(w)
            }
        };
        Ok(LqrConfig {
            q_weights,
            r_weight,
            integral_weight,
            theta_ref: ampc.reference[0],
            sample_time_s: ampc.sample_time_s,
        })
    }

    fn pd(
        &self,
        model: &FlexibleLink,
        ampc: &AmpcConfig,
        shaped: bool,
        tuning: &mut Vec<String>,
    ) -> Result<PdConfig, ScenarioError> {
        let (kp, kd) = match (self.kp, self.kd, self.bandwidth_rad_s) {
            (Some(kp), Some(kd), None) => (kp, kd),
            (Some(_), Some(_), Some(_)) => {
                return Err(invalid(
                    "controller.bandwidth_rad_s",
                    "give kp and kd, or bandwidth_rad_s, not both",
                ));
            }
            (Some(_), None, _) | (None, Some(_), _) => {
                let missing = if self.kp.is_none() { "kp" } else { "kd" };
                return Err(invalid(
                    format!("controller.{missing}"),
                    "give both kp and kd (or neither, for the pole-placement rule)",
                ));
            }
            (None, None, given) => {
                let omega = match given {
                    Some(w) => positive("controller.bandwidth_rad_s", w)?,
                    None => {
                        let w = tuning::ampc_bandwidth_rad_s(model, ampc, BANDWIDTH_PROBE_S)
                            .map_err(|e| control_error("controller", e))?;
                        let step = if ampc.reference[0] == 0.0 {
                            format!(
                                "nominal response to a {} rad step: the setpoint is 0",
                                tuning::UNIT_STEP_RAD
                            )
                        } else {
                            "nominal step response".to_string()
                        };
                        tuning.push(format!(
                            "bandwidth {w:.4} rad/s: the critically damped second-order \
                             system with the AMPC's 10-90 % rise time ({step})"
                        ));
                        w
                    }
                };
                let (kp, kd) = tuning::pd_pole_placement(model, omega);
                tuning.push(format!(
                    "kp = {kp:.5} N m/rad, kd = {kd:.5} N m s/rad: rigid-body double pole at \
                     -{omega:.4} rad/s (J = {:.4} kg m^2 about the hub)",
                    model.hub_inertia()
                ));
                (kp, kd)
            }
        };
        let k_strain = match self.k_strain {
            Some(k) => k,
            None if shaped => {
                tuning.push("k_strain = 0: the shaper, not feedback, suppresses vibration".into());
                0.0
            }
            None => {
                let k = tuning::max_damping_strain_gain(model, kp, kd, ampc.sample_time_s)
                    .map_err(|e| control_error("controller", e))?;
                tuning.push(format!(
                    "k_strain = {k:.5} N m/m: the largest least damping ratio of the \
                     closed loop's modes (log grid, 20 per decade)"
                ));
                k
            }
        };
        Ok(PdConfig {
            kp,
            kd,
            k_strain,
            theta_ref: ampc.reference[0],
        })
    }
}

/// The sampled loop `kind` closes on `model` at rest.
fn closed_loop_at_rest(
    kind: &ControllerKind,
    model: &FlexibleLink,
    ampc: &AmpcConfig,
    link: &SampledLink,
) -> Result<DMatrix<f64>, ScenarioError> {
    let controller = |e| control_error("controller", e);
    Ok(match kind {
        ControllerKind::Ampc => {
            let law = Ampc::new(model.clone(), ampc.clone())
                .and_then(|a| a.linear_feedback(&vec![0.0; model.n_states()]))
                .map_err(|e| control_error("ampc", e))?;
            close_loop(&law.a, &law.b, &law.gain)
        }
        ControllerKind::Lqr(cfg) => {
            let (lqr, design) = Lqr::designed(model, cfg).map_err(controller)?;
            close_loop(
                &design.a,
                &design.b,
                &DVector::from_column_slice(lqr.gain()),
            )
        }
        ControllerKind::Pd(cfg) | ControllerKind::ShapedPd(cfg) => close_loop(
            &link.a,
            &link.b,
            &cfg.state_gain(model).map_err(controller)?,
        ),
    })
}

fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// Build `choice`'s nominal controller on `model`: with its shaped reference, if any,
/// and the schedule `steps` of setpoints after the first.
pub fn nominal_controller(
    choice: &ControllerChoice,
    model: &FlexibleLink,
    ampc: &AmpcConfig,
    steps: &[ReferenceStep],
) -> Result<Box<dyn crate::control::Controller + Send>, ControlError> {
    use crate::control::{Controller, Pd, ReferenceSteps, ShapedReference, Tracking};
    fn scheduled<C: Tracking + Send + 'static>(
        c: C,
        steps: &[ReferenceStep],
    ) -> Box<dyn Controller + Send> {
        if steps.is_empty() {
            Box::new(c)
        } else {
            Box::new(ReferenceSteps::new(c, steps))
        }
    }
    fn shaped<C: Tracking + Send + 'static>(
        c: C,
        shaper: Option<Shaper>,
        theta_ref: f64,
        steps: &[ReferenceStep],
    ) -> Box<dyn Controller + Send> {
        match shaper {
            Some(s) => scheduled(ShapedReference::new(c, s, theta_ref), steps),
            None => scheduled(c, steps),
        }
    }
    let theta_ref = ampc.reference[0];
    Ok(match &choice.kind {
        ControllerKind::Ampc => shaped(
            Ampc::new(model.clone(), ampc.clone())?,
            choice.shaper,
            theta_ref,
            steps,
        ),
        ControllerKind::Lqr(cfg) => shaped(Lqr::new(model, cfg)?, choice.shaper, theta_ref, steps),
        ControllerKind::Pd(cfg) | ControllerKind::ShapedPd(cfg) => {
            shaped(Pd::new(model, cfg)?, choice.shaper, theta_ref, steps)
        }
    })
}
/// The input shaper of kind `s` for the loop `kind` closes on `model`, its tuning said
/// into `tuning`.
fn shaper_for(
    s: ShaperKind,
    kind: &ControllerKind,
    model: &FlexibleLink,
    ampc: &AmpcConfig,
    tuning: &mut Vec<String>,
) -> Result<Shaper, ScenarioError> {
    // The shaper's frequency: the first flexible mode of the loop the
    // controller closes on the model at rest.
    let link = SampledLink::at_rest(model, ampc.sample_time_s)
        .map_err(|e| control_error("controller", e))?;
    let closed_loop = closed_loop_at_rest(kind, model, ampc, &link)?;
    let mode = closed_loop_flexible_mode(&link, &closed_loop)
        .map_err(|e| control_error("controller", e))?
        .ok_or_else(|| {
            invalid(
                "controller.shaper",
                "the model has no flexible (oscillatory) mode for a shaper \
                 (every mode overdamped, or the closed loop does not oscillate)",
            )
        })?;
    let shaper = Shaper::new(s, &mode).map_err(|e| control_error("controller", e))?;
    tuning.push(format!(
        "shaper {s}: the closed loop's first flexible mode at rest, {:.4} rad/s, \
         damping {:.4}; impulses {:?} at {:?} s",
        mode.natural_frequency_rad_s,
        mode.damping_ratio,
        shaper
            .amplitudes()
            .iter()
            .map(|a| round4(*a))
            .collect::<Vec<_>>(),
        shaper
            .times_s()
            .iter()
            .map(|t| round4(*t))
            .collect::<Vec<_>>(),
    ));
    Ok(shaper)
}
