//! The TOML scenario format, validated into typed values.
//!
//! Every key is documented in `docs/scenario.md`. Parsing is strict: unknown keys are
//! errors, and every validation error names the field it is about.

mod controller_spec;
mod setting;
mod tuning_rules;

use std::path::Path;

use serde::Deserialize;
use thiserror::Error;

use crate::control::{
    AmpcConfig, Command, ControlError, Controller, DEFAULT_POINTS, EstimatorConfig, HorizonMethod,
    InputConstraints, Instants, IsmConfig, IsmLaw, Observed, Output, OutputConstraint,
    PerturbationBounds, Saturated, SlidingModeLayer, SuperTwistingForm, input_gain,
};
use crate::model::{
    BeamParameters, FlexibleLink, LinkCoefficients, MAX_STATES, ModeNormalization, ModelError,
    PAPER_DAMPING_RATIO,
};
use crate::numerics::Discretization;
use crate::sim::{
    DEFAULT_DIVERGENCE_BOUND, Disturbance, DisturbanceSignal, SimError, SimSettings, Trajectory,
    simulate,
};

pub use controller_spec::{ControllerChoice, ControllerKind, KINDS, nominal_controller};
pub use setting::{Setting, apply_settings};

/// Largest accepted integration step (s).
pub const MAX_STEP_S: f64 = 0.1;
/// Longest accepted simulated duration (s).
pub const MAX_DURATION_S: f64 = 3600.0;
pub use crate::sim::MAX_STEPS;

/// Why a scenario could not be loaded.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario `{path}`: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not TOML of the scenario's shape.
    #[error("malformed scenario: {0}")]
    Parse(String),
    /// A field's value is not acceptable.
    #[error("invalid scenario field `{field}`: {reason}")]
    Invalid {
        /// The dotted TOML key.
        field: String,
        /// Why.
        reason: String,
    },
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Prefix a model or controller error's field with the scenario table it came from.
fn model_error(table: &str, e: ModelError) -> ScenarioError {
    match e {
        ModelError::InvalidParameter { name, reason } => invalid(format!("{table}.{name}"), reason),
        other => invalid(table, other.to_string()),
    }
}

fn control_error(table: &str, e: ControlError) -> ScenarioError {
    match e {
        ControlError::InvalidConfig { field, reason } => {
            // Controller fields are relative to their table, except the top-level
            // `[reference]` table and sample time.
            let field = if field.starts_with("reference.") || field == "step_s" {
                field
            } else {
                format!("{table}.{field}")
            };
            invalid(field, reason)
        }
        other => invalid(table, other.to_string()),
    }
}

/// A number, or an array of numbers (one per mode or per move).
#[derive(Debug, Clone)]
enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<OneOrMany, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    if values.len() == MAX_ARRAY_LEN {
                        return Err(serde::de::Error::custom(format!(
                            "more than {MAX_ARRAY_LEN} values"
                        )));
                    }
                    values.push(v);
                }
                Ok(OneOrMany::Many(values))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Longest array a per-mode or per-move key accepts (more than any model has modes or
/// any controller moves).
const MAX_ARRAY_LEN: usize = 1000;

/// Longest scenario name (it titles figures and reports).
const MAX_NAME_CHARS: usize = 200;

/// A parse error's message, each line cut short: a 2 MB line is no help in a message.
pub(crate) fn parse_error(e: impl std::fmt::Display) -> ScenarioError {
    const MAX_LINE: usize = 400;
    let lines: Vec<String> = e
        .to_string()
        .lines()
        .map(|l| match l.char_indices().nth(MAX_LINE) {
            None => l.to_string(),
            Some((cut, _)) => format!("{}…", &l[..cut]),
        })
        .collect();
    ScenarioError::Parse(lines.join("\n"))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum Preset {
    Paper,
    Beam,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct BeamSpec {
    rho_a: Option<f64>,
    length_m: Option<f64>,
    ei: Option<f64>,
    rho_i: Option<f64>,
    hub_inertia: Option<f64>,
    modes: Option<usize>,
    normalization: Option<ModeNormalization>,
}

impl BeamSpec {
    fn overlay(self, base: BeamSpec) -> BeamSpec {
        BeamSpec {
            rho_a: self.rho_a.or(base.rho_a),
            length_m: self.length_m.or(base.length_m),
            ei: self.ei.or(base.ei),
            rho_i: self.rho_i.or(base.rho_i),
            hub_inertia: self.hub_inertia.or(base.hub_inertia),
            modes: self.modes.or(base.modes),
            normalization: self.normalization.or(base.normalization),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantSpec {
    preset: Option<Preset>,
    damping_ratio: Option<OneOrMany>,
    viscous_friction: Option<f64>,
    rigid_inertia: Option<f64>,
    coupling: Option<OneOrMany>,
    modal_mass: Option<OneOrMany>,
    stiffness: Option<OneOrMany>,
    tip_mass_kg: Option<f64>,
    tip_inertia_kg_m2: Option<f64>,
    beam: Option<BeamSpec>,
}

impl PlantSpec {
    /// `self`'s keys over `base`'s: how `[model]` inherits from `[plant]`.
    fn overlay(self, base: &PlantSpec) -> PlantSpec {
        let base = base.clone();
        PlantSpec {
            preset: self.preset.or(base.preset),
            damping_ratio: self.damping_ratio.or(base.damping_ratio),
            viscous_friction: self.viscous_friction.or(base.viscous_friction),
            rigid_inertia: self.rigid_inertia.or(base.rigid_inertia),
            coupling: self.coupling.or(base.coupling),
            modal_mass: self.modal_mass.or(base.modal_mass),
            stiffness: self.stiffness.or(base.stiffness),
            tip_mass_kg: self.tip_mass_kg.or(base.tip_mass_kg),
            tip_inertia_kg_m2: self.tip_inertia_kg_m2.or(base.tip_inertia_kg_m2),
            beam: match (self.beam, base.beam) {
                (Some(own), Some(inherited)) => Some(own.overlay(inherited)),
                (own, inherited) => own.or(inherited),
            },
        }
    }

    fn build(&self, table: &str) -> Result<FlexibleLink, ScenarioError> {
        let preset = self.preset.unwrap_or(Preset::Paper);
        let mut coeffs = match preset {
            Preset::Paper => {
                if self.beam.is_some() {
                    return Err(invalid(
                        format!("{table}.beam"),
                        "a beam table needs preset = \"beam\"",
                    ));
                }
                LinkCoefficients::paper(PAPER_DAMPING_RATIO)
            }
            Preset::Beam => {
                let spec = self.beam.clone().unwrap_or_default();
                let d = BeamParameters::default();
                let beam = BeamParameters {
                    rho_a: spec.rho_a.unwrap_or(d.rho_a),
                    length_m: spec.length_m.unwrap_or(d.length_m),
                    ei: spec.ei.unwrap_or(d.ei),
                    rho_i: spec.rho_i.unwrap_or(d.rho_i),
                    hub_inertia: spec.hub_inertia.unwrap_or(d.hub_inertia),
                    modes: spec.modes.unwrap_or(d.modes),
                    normalization: spec.normalization.unwrap_or(d.normalization),
                    ..d
                };
                beam.coefficients()
                    .map_err(|e| model_error(&format!("{table}.beam"), e))?
            }
        };
        let n = coeffs.modes.len();
        if let Some(v) = self.viscous_friction {
            coeffs.viscous_friction = v;
        }
        if let Some(v) = self.rigid_inertia {
            coeffs.rigid_inertia = v;
        }
        if let Some(v) = self.tip_mass_kg {
            coeffs.payload.mass_kg = v;
        }
        if let Some(v) = self.tip_inertia_kg_m2 {
            coeffs.payload.inertia_kg_m2 = v;
        }
        let per_mode = |key: &str, value: &Option<OneOrMany>, broadcast: bool| {
            let field = format!("{table}.{key}");
            match value {
                None => Ok(None),
                Some(OneOrMany::One(v)) if broadcast || n == 1 => Ok(Some(vec![*v; n])),
                Some(OneOrMany::One(_)) => Err(invalid(
                    field,
                    format!("the model has {n} modes: give an array of {n} values"),
                )),
                Some(OneOrMany::Many(vs)) if vs.len() == n => Ok(Some(vs.clone())),
                Some(OneOrMany::Many(vs)) => Err(invalid(
                    field,
                    format!("expected {n} values (one per mode), got {}", vs.len()),
                )),
            }
        };
        let overrides = [
            per_mode("damping_ratio", &self.damping_ratio, true)?,
            per_mode("coupling", &self.coupling, false)?,
            per_mode("modal_mass", &self.modal_mass, false)?,
            per_mode("stiffness", &self.stiffness, false)?,
        ];
        for (i, mode) in coeffs.modes.iter_mut().enumerate() {
            let slots = [
                &mut mode.damping_ratio,
                &mut mode.coupling,
                &mut mode.modal_mass,
                &mut mode.stiffness,
            ];
            for (slot, value) in slots.into_iter().zip(&overrides) {
                if let Some(vs) = value {
                    *slot = vs[i];
                }
            }
        }
        FlexibleLink::new(coeffs).map_err(|e| model_error(table, e))
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ReferenceSpec {
    theta_rad: f64,
    q: f64,
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec {
            theta_rad: std::f64::consts::FRAC_PI_2,
            q: 0.0,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AmpcSpec {
    np: usize,
    nc: usize,
    q_weights: Vec<f64>,
    r_weight: OneOrMany,
    discretization: Discretization,
    horizon: HorizonMethod,
    u_min_nm: Option<f64>,
    u_max_nm: Option<f64>,
    du_max_nm: Option<f64>,
    outputs: Vec<String>,
    constraint: Vec<ConstraintSpec>,
}

/// One `[[ampc.constraint]]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintSpec {
    output: String,
    min: Option<f64>,
    max: Option<f64>,
    points: Option<usize>,
    at: Option<Vec<usize>>,
    #[serde(default = "default_soft")]
    soft: bool,
    penalty: Option<f64>,
}

fn default_soft() -> bool {
    true
}

impl ConstraintSpec {
    fn build(&self, i: usize) -> Result<OutputConstraint, ScenarioError> {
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum IsmKind {
    SuperTwisting,
    Sign,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FormSpec {
    Eq34,
    Eq35,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct IsmSpec {
    kind: IsmKind,
    form: Option<FormSpec>,
    alpha: Option<f64>,
    lambda: Option<f64>,
    v_m: Option<f64>,
    k: Option<f64>,
    f: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum EstimatorKind {
    Ekf,
}

fn default_theta_noise() -> f64 {
    1e-4
}

fn default_tip_noise() -> f64 {
    1e-3
}

fn default_torque_noise() -> f64 {
    0.1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct EstimatorSpec {
    #[allow(dead_code)] // one kind for now; the key is required so files stay explicit
    kind: EstimatorKind,
    #[serde(default = "default_theta_noise")]
    theta_noise_rad: f64,
    #[serde(default = "default_tip_noise")]
    tip_noise_m: f64,
    #[serde(default = "default_torque_noise")]
    torque_noise_nm: f64,
    #[serde(default)]
    seed: u64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum DisturbanceSpec {
    Sine {
        amplitude_nm: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_rad: f64,
    },
    Step {
        time_s: f64,
        size_nm: f64,
    },
    Noise {
        std_nm: f64,
        bandwidth_hz: f64,
        #[serde(default)]
        seed: u64,
    },
}

fn default_duration() -> f64 {
    10.0
}

fn default_step() -> f64 {
    0.001
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    #[serde(default = "default_duration")]
    duration_s: f64,
    #[serde(default = "default_step")]
    step_s: f64,
    divergence_bound: Option<f64>,
    initial_state: Option<Vec<f64>>,
    #[serde(default)]
    plant: PlantSpec,
    model: Option<PlantSpec>,
    #[serde(default)]
    reference: ReferenceSpec,
    ampc: Option<AmpcSpec>,
    controller: Option<controller_spec::ControllerSpec>,
    actuator: Option<ActuatorSpec>,
    ism: Option<IsmSpec>,
    estimator: Option<EstimatorSpec>,
    #[serde(default)]
    disturbance: Vec<DisturbanceSpec>,
}

/// The `[actuator]` table: what the motor can give, whatever the controller asks.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorSpec {
    torque_limit_nm: Option<f64>,
}

/// A validated scenario: everything a closed-loop run needs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario's `name`.
    pub name: String,
    /// Step, duration and the divergence guard.
    pub settings: SimSettings,
    /// The simulated (true) plant.
    pub plant: FlexibleLink,
    /// The controller's nominal model (may have fewer modes than the plant).
    pub model: FlexibleLink,
    /// The plant's state at `t = 0`.
    pub initial_state: Vec<f64>,
    /// The AMPC's tuning; its reference and sample time serve every controller kind.
    pub ampc: AmpcConfig,
    /// The nominal controller (`[controller]`): the AMPC or a baseline.
    pub controller_choice: ControllerChoice,
    /// The actuator's torque limit (N m): every command is clipped to it.
    pub torque_limit_nm: Option<f64>,
    /// The sliding-mode layer, if any.
    pub ism: Option<IsmConfig>,
    /// A state estimator between the plant's sensors and the controller; `None`: the
    /// controller measures the full state (the paper's assumption).
    pub estimator: Option<EstimatorConfig>,
    /// The disturbance torques, summed.
    pub disturbances: Vec<Disturbance>,
}

fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be finite, got {v:?}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if finite(field, v)? < 0.0 {
        return Err(invalid(field, format!("must not be negative, got {v:?}")));
    }
    Ok(v)
}

impl DisturbanceSpec {
    fn build(&self, i: usize, step_s: f64) -> Result<Disturbance, ScenarioError> {
        let field = |k: &str| format!("disturbance[{i}].{k}");
        // Above the Nyquist frequency of the sample step a sine or a noise band is only
        // aliasing (and at absurd frequencies its phase overflows).
        let nyquist_hz = 0.5 / step_s;
        let below_nyquist = |key: &str, f: f64| {
            if f > nyquist_hz {
                Err(invalid(
                    field(key),
                    format!("{f:?} Hz is above the Nyquist frequency {nyquist_hz:?} Hz of step_s"),
                ))
            } else {
                Ok(f)
            }
        };
        Ok(match *self {
            DisturbanceSpec::Sine {
                amplitude_nm,
                frequency_hz,
                phase_rad,
            } => Disturbance::Sine {
                amplitude_nm: finite(&field("amplitude_nm"), amplitude_nm)?,
                frequency_hz: below_nyquist(
                    "frequency_hz",
                    non_negative(&field("frequency_hz"), frequency_hz)?,
                )?,
                phase_rad: finite(&field("phase_rad"), phase_rad)?,
            },
            DisturbanceSpec::Step { time_s, size_nm } => Disturbance::Step {
                time_s: non_negative(&field("time_s"), time_s)?,
                size_nm: finite(&field("size_nm"), size_nm)?,
            },
            DisturbanceSpec::Noise {
                std_nm,
                bandwidth_hz,
                seed,
            } => {
                if non_negative(&field("bandwidth_hz"), bandwidth_hz)? == 0.0 {
                    return Err(invalid(field("bandwidth_hz"), "must be positive"));
                }
                below_nyquist("bandwidth_hz", bandwidth_hz)?;
                Disturbance::Noise {
                    std_nm: non_negative(&field("std_nm"), std_nm)?,
                    bandwidth_hz,
                    seed,
                }
            }
        })
    }
}

impl IsmSpec {
    fn build(&self, model: &FlexibleLink, step_s: f64) -> Result<IsmConfig, ScenarioError> {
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

impl Scenario {
    /// Parse and validate a scenario from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(parse_error)?;
        Scenario::from_file_spec(file)
    }

    /// Parse TOML text into a table (not yet validated), with the errors of
    /// [`Scenario::from_toml_str`].
    pub fn parse_table(text: &str) -> Result<toml::Table, ScenarioError> {
        toml::from_str(text).map_err(parse_error)
    }

    /// Validate a scenario given as a parsed TOML table (used by sweeps).
    pub fn from_table(table: toml::Table) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = table
            .try_into()
            .map_err(|e: toml::de::Error| parse_error(e))?;
        Scenario::from_file_spec(file)
    }

    /// Read, parse and validate a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::from_path_with(path, &[]).map(|(scenario, _)| scenario)
    }

    /// The scenario file `path` with `settings` applied before validation (as
    /// `flexlink run --set`), and the text it was built from (the file's own text when
    /// there are no settings).
    pub fn from_path_with(
        path: &Path,
        settings: &[Setting],
    ) -> Result<(Scenario, String), ScenarioError> {
        let in_file = |e| match e {
            ScenarioError::Parse(msg) => ScenarioError::Parse(format!("{}: {msg}", path.display())),
            other => other,
        };
        let text = apply_settings(&read_scenario_text(path)?, settings).map_err(in_file)?;
        let scenario = Scenario::from_toml_str(&text).map_err(in_file)?;
        Ok((scenario, text))
    }

    fn from_file_spec(file: ScenarioFile) -> Result<Scenario, ScenarioError> {
        let step_s = finite("step_s", file.step_s)?;
        if step_s <= 0.0 || step_s > MAX_STEP_S {
            return Err(invalid(
                "step_s",
                format!("must be in (0, {MAX_STEP_S}] s, got {step_s:?}"),
            ));
        }
        let duration_s = finite("duration_s", file.duration_s)?;
        if duration_s < step_s || duration_s > MAX_DURATION_S {
            return Err(invalid(
                "duration_s",
                format!("must be in [step_s, {MAX_DURATION_S}] s, got {duration_s:?}"),
            ));
        }
        let divergence_bound = file.divergence_bound.unwrap_or(DEFAULT_DIVERGENCE_BOUND);
        if !(divergence_bound.is_finite() && divergence_bound > 0.0) {
            return Err(invalid("divergence_bound", "must be positive and finite"));
        }
        let settings = SimSettings {
            step_s,
            duration_s,
            divergence_bound,
        };
        // What is left to check is the step count (MAX_STEPS), a rule of the simulator.
        settings.validate().map_err(|e| match e {
            SimError::InvalidSettings { reason } => invalid("duration_s", reason),
            other => invalid("duration_s", other.to_string()),
        })?;

        let plant = file.plant.build("plant")?;
        let model = match file.model {
            None => plant.clone(),
            Some(spec) => spec.overlay(&file.plant).build("model")?,
        };
        if model.n_modes() > plant.n_modes() {
            return Err(invalid(
                "model",
                format!(
                    "the controller's model has {} modes but the plant only {}",
                    model.n_modes(),
                    plant.n_modes()
                ),
            ));
        }
        let n = plant.n_states();
        let initial_state = match file.initial_state {
            None => vec![0.0; n],
            Some(x) if x.len() != n => {
                return Err(invalid(
                    "initial_state",
                    format!(
                        "expected {n} entries for the plant's state, got {}",
                        x.len()
                    ),
                ));
            }
            Some(x) => {
                for (i, v) in x.iter().enumerate() {
                    let field = format!("initial_state[{i}]");
                    if finite(&field, *v)?.abs() > divergence_bound {
                        return Err(invalid(
                            field,
                            format!(
                                "|{v:?}| exceeds divergence_bound = {divergence_bound:?}: \
                                 the run would stop at t = 0"
                            ),
                        ));
                    }
                }
                x
            }
        };

        let controller_spec = file.controller.clone().unwrap_or_default();
        let kind = controller_spec.kind_name();
        if file.ampc.is_some() && kind != "ampc" {
            return Err(invalid(
                "ampc",
                format!("applies to controller.kind = \"ampc\" only (this one is {kind:?})"),
            ));
        }
        let torque_limit_nm = match file.actuator.as_ref().and_then(|a| a.torque_limit_nm) {
            None => None,
            Some(l) if l.is_finite() && l > 0.0 => Some(l),
            Some(l) => {
                return Err(invalid(
                    "actuator.torque_limit_nm",
                    format!("must be positive and finite, got {l:?}"),
                ));
            }
        };
        let spec = &file.ampc.clone().unwrap_or_default();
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
        let ampc = AmpcConfig {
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
            reference: [
                finite("reference.theta_rad", file.reference.theta_rad)?,
                finite("reference.q", file.reference.q)?,
            ],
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
        };
        // Building the controller validates the tuning against the model (outputs).
        let controller_choice = controller_spec.build(&model, &ampc)?;
        let table = if kind == "ampc" { "ampc" } else { "controller" };
        nominal_controller(&controller_choice, &model, &ampc)
            .map_err(|e| control_error(table, e))?;

        let ism = match &file.ism {
            None => None,
            Some(spec) => {
                let cfg = spec.build(&model, step_s)?;
                cfg.validate(model.n_states())
                    .map_err(|e| control_error("ism", e))?;
                let mut g = [0.0; MAX_STATES];
                let x0_model = project_state(&initial_state, plant.n_modes(), model.n_modes());
                input_gain(&model, &cfg.f, &x0_model[..model.n_states()], &mut g)
                    .map_err(|e| invalid("ism.f", e.to_string()))?;
                Some(cfg)
            }
        };
        let estimator = match &file.estimator {
            None => None,
            Some(e) => {
                let cfg = EstimatorConfig {
                    theta_noise_rad: e.theta_noise_rad,
                    tip_noise_m: e.tip_noise_m,
                    torque_noise_nm: e.torque_noise_nm,
                    seed: e.seed,
                    sample_time_s: step_s,
                };
                cfg.validate().map_err(|e| control_error("estimator", e))?;
                Some(cfg)
            }
        };
        let disturbances = file
            .disturbance
            .iter()
            .enumerate()
            .map(|(i, d)| d.build(i, step_s))
            .collect::<Result<Vec<_>, _>>()?;
        let name = file.name.unwrap_or_else(|| "unnamed".to_string());
        if let Some(c) = name.chars().find(|c| c.is_control()) {
            return Err(invalid(
                "name",
                format!("contains the control character {:?}", c),
            ));
        }
        if name.chars().count() > MAX_NAME_CHARS {
            return Err(invalid(
                "name",
                format!("longer than {MAX_NAME_CHARS} characters"),
            ));
        }
        Ok(Scenario {
            name,
            settings,
            plant,
            model,
            initial_state,
            ampc,
            controller_choice,
            torque_limit_nm,
            ism,
            estimator,
            disturbances,
        })
    }

    /// A `[model]` table that pins every coefficient of this scenario's controller model
    /// explicitly, so that it no longer inherits anything from `[plant]`. `original` is
    /// the scenario's own TOML, whose preset and beam geometry are kept.
    pub fn frozen_model_table(&self, original: &toml::Table) -> toml::Table {
        // Preset and beam table (the mode count, the shapes at the tip) as the model had
        // them; all coefficients are then pinned below.
        let mut t = toml::Table::new();
        for key in ["preset", "beam"] {
            let own = original.get("model").and_then(|m| m.get(key));
            let inherited = original.get("plant").and_then(|p| p.get(key));
            if let Some(v) = own.or(inherited) {
                t.insert(key.to_string(), v.clone());
            }
        }
        let c = self.model.coefficients();
        let per_mode = |f: fn(&crate::model::ModeCoefficients) -> f64| {
            toml::Value::Array(c.modes.iter().map(|m| toml::Value::Float(f(m))).collect())
        };
        t.insert("rigid_inertia".into(), c.rigid_inertia.into());
        t.insert("viscous_friction".into(), c.viscous_friction.into());
        t.insert("coupling".into(), per_mode(|m| m.coupling));
        t.insert("modal_mass".into(), per_mode(|m| m.modal_mass));
        t.insert("stiffness".into(), per_mode(|m| m.stiffness));
        t.insert("damping_ratio".into(), per_mode(|m| m.damping_ratio));
        t.insert("tip_mass_kg".into(), c.payload.mass_kg.into());
        t.insert("tip_inertia_kg_m2".into(), c.payload.inertia_kg_m2.into());
        t
    }

    /// The same scenario with every mode of both the plant and the model at damping
    /// ratio `xi` (the paper's missing parameter).
    pub fn with_damping_ratio(&self, xi: f64) -> Result<Scenario, ScenarioError> {
        let set = |link: &FlexibleLink, table: &str| {
            let mut c = link.coefficients().clone();
            for m in &mut c.modes {
                m.damping_ratio = xi;
            }
            FlexibleLink::new(c).map_err(|e| model_error(table, e))
        };
        let mut s = self.clone();
        s.plant = set(&self.plant, "plant")?;
        s.model = set(&self.model, "model")?;
        Ok(s)
    }

    /// Bounds for the gain guidance: the configured disturbances' size and rate, and
    /// `F g` of the controller's model along `reference_run`.
    pub fn perturbation_bounds(&self, reference_run: &Trajectory) -> PerturbationBounds {
        let scenario = self;
        let (d, d_rate) = scenario
            .disturbances
            .iter()
            .map(Disturbance::bounds)
            .fold((0.0, 0.0), |acc, b| (acc.0 + b.0, acc.1 + b.1));
        let f = scenario
            .ism
            .as_ref()
            .map(|i| i.f.clone())
            .unwrap_or_default();
        let model = &scenario.model;
        let (nm, np) = (model.n_coords(), reference_run.n_states / 2);
        let mut g = vec![0.0; model.n_states()];
        let mut x = vec![0.0; model.n_states()];
        let mut fg: Vec<f64> = Vec::with_capacity(reference_run.len());
        for k in 0..reference_run.len() {
            let full = reference_run.state(k);
            x[..nm].copy_from_slice(&full[..nm]);
            x[nm..].copy_from_slice(&full[np..np + nm]);
            if model.input_vector(&x, &mut g).is_ok() {
                fg.push(f.iter().zip(&g).map(|(a, b)| a * b).sum());
            }
        }
        let dt = scenario.settings.step_s;
        PerturbationBounds {
            disturbance_nm: d,
            disturbance_rate_nm_per_s: d_rate,
            fg_min: fg.iter().copied().fold(f64::INFINITY, f64::min),
            fg_max: fg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            fg_rate_max: fg
                .windows(2)
                .map(|w| ((w[1] - w[0]) / dt).abs())
                .fold(0.0, f64::max),
        }
    }

    /// The controller stack this scenario describes, on the controller's model.
    pub fn controller(&self) -> Result<Box<dyn Controller + Send>, ControlError> {
        let nominal = nominal_controller(&self.controller_choice, &self.model, &self.ampc)?;
        let mut stack: Box<dyn Controller + Send> = match &self.ism {
            None => nominal,
            Some(cfg) => Box::new(SlidingModeLayer::new(
                nominal,
                self.model.clone(),
                cfg.clone(),
            )?),
        };
        if let Some(limit) = self.torque_limit_nm {
            stack = Box::new(Saturated::new(stack, limit));
        }
        if let Some(cfg) = &self.estimator {
            // The sensors see the true plant (all its modes); the filter runs on the model.
            return Ok(Box::new(Observed::new(
                stack,
                self.model.clone(),
                &self.plant,
                cfg,
            )?));
        }
        if self.model.n_modes() < self.plant.n_modes() {
            Ok(Box::new(ReducedMeasurement {
                inner: stack,
                plant_modes: self.plant.n_modes(),
                model_modes: self.model.n_modes(),
                buffer: [0.0; MAX_STATES],
            }))
        } else {
            Ok(stack)
        }
    }

    /// The nominal twin of this scenario: the true plant replaced by the controller's
    /// model, no disturbance and no sliding-mode layer.
    pub fn nominal(&self) -> Scenario {
        let mut s = self.clone();
        s.name = format!("{} (nominal)", self.name);
        s.initial_state = project_state(
            &self.initial_state,
            self.plant.n_modes(),
            self.model.n_modes(),
        )[..self.model.n_states()]
            .to_vec();
        s.plant = self.model.clone();
        s.ism = None;
        s.estimator = None;
        s.disturbances.clear();
        s
    }

    /// Simulate this scenario.
    pub fn run(&self, progress: &mut dyn FnMut(usize)) -> Result<Trajectory, RunError> {
        let mut controller = self.controller()?;
        let mut disturbance = DisturbanceSignal::new(&self.disturbances, self.settings.step_s);
        Ok(simulate(
            &self.plant,
            controller.as_mut(),
            &mut disturbance,
            &self.initial_state,
            &self.settings,
            progress,
        )?)
    }
}

/// Largest scenario file read (bytes): scenarios are a few hundred bytes; this keeps a
/// wrong path (a disk image, a device) from being read into memory.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The text of a scenario file, refused before reading if it is not a regular file of
/// at most [`MAX_SCENARIO_BYTES`].
pub fn read_scenario_text(path: &Path) -> Result<String, ScenarioError> {
    read_text_file(path, MAX_SCENARIO_BYTES).map_err(|source| ScenarioError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The text of the regular file `path`, refused if it is larger than `max_bytes`.
///
/// The file is opened without blocking (a FIFO or a device would otherwise block the
/// open forever), and anything but a regular file is refused before a byte is read.
pub fn read_text_file(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    if !file.metadata()?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    let mut text = String::new();
    file.take(max_bytes + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max_bytes {
        return Err(std::io::Error::other(format!(
            "larger than the limit of {max_bytes} bytes"
        )));
    }
    Ok(text)
}

/// Set the dotted `key` (`ampc.np`, `plant.beam.length_m`) of a scenario's TOML to
/// `value`, creating tables on the way (as `--set` does); validation comes after.
pub fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut here = table;
    for part in parts {
        here = here
            .entry(part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{part}` is not a table"))?;
    }
    here.insert(last.to_string(), value);
    Ok(())
}

/// Why a scenario run failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// The controller stack could not be built.
    #[error("cannot build the controller: {0}")]
    Controller(#[from] ControlError),
    /// The simulation stopped early.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// The plant's state seen by a model of fewer modes: `theta`, the first modes, and
/// their rates.
fn project_state(x: &[f64], plant_modes: usize, model_modes: usize) -> [f64; MAX_STATES] {
    let mut out = [0.0; MAX_STATES];
    let (pp, pm) = (plant_modes + 1, model_modes + 1);
    out[..pm].copy_from_slice(&x[..pm]);
    out[pm..2 * pm].copy_from_slice(&x[pp..pp + pm]);
    out
}

/// A controller designed on fewer modes than the plant has: it measures `theta`, the
/// first modes and their rates (the unmodelled modes spill over).
struct ReducedMeasurement {
    inner: Box<dyn Controller + Send>,
    plant_modes: usize,
    model_modes: usize,
    buffer: [f64; MAX_STATES],
}

impl Controller for ReducedMeasurement {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        self.buffer = project_state(x, self.plant_modes, self.model_modes);
        let n = 2 * (self.model_modes + 1);
        self.inner.control(t_s, &self.buffer[..n])
    }
}

/// The paper's shipped scenarios, by file name.
pub const PAPER_SCENARIOS: [(&str, &str); 3] = [
    (
        "paper_case1.toml",
        include_str!("../../../../scenarios/paper_case1.toml"),
    ),
    (
        "paper_case2.toml",
        include_str!("../../../../scenarios/paper_case2.toml"),
    ),
    (
        "paper_case3.toml",
        include_str!("../../../../scenarios/paper_case3.toml"),
    ),
];
