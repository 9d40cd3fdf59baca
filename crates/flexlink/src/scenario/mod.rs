//! The TOML scenario format, validated into typed values.
//!
//! Every key is documented in `docs/scenario.md`. Parsing is strict: unknown keys are
//! errors, and every validation error names the field it is about.

// One file per TOML table (named as in docs/scenario.md), then what is built from them.
mod actuator;
mod adapt;
mod ampc;
mod controller;
mod disturbance;
mod estimator;
mod file;
mod fit_key;
mod ism;
mod plant;
mod reference;
mod safety;
mod sensors;

mod blame;
mod error;
mod gain_bounds;
mod key_unit;
mod one_or_many;
mod read;
mod setting;
mod shipped;
mod stack;
mod tuning_rules;

use std::path::Path;

use crate::control::{AmpcConfig, EstimatorConfig, IsmConfig, ReferenceStep, input_gain};
use crate::model::{COEFFICIENTS, DcMotor, FlexibleLink, MAX_STATES};
use crate::sensors::SensorConfig;
use crate::sim::{
    Disturbance, DisturbanceSignal, PlantChange, SimSettings, Trajectory, simulate_into,
};

pub use controller::{ControllerChoice, ControllerKind, ControllerName, KINDS, nominal_controller};
pub use error::{RunError, ScenarioError};
pub use fit_key::{FitKey, KeyError, MAX_FIT_KEYS, lookup};
pub use key_unit::unit_of_key;
pub use read::{MAX_SCENARIO_BYTES, read_scenario_text, read_text_file};
pub use safety::{
    DEFAULT_HOLD_SAMPLES, DEFAULT_RAMP_S, DEFAULT_WATCHDOG_S, Limit, MAX_WATCHDOG_SAMPLES,
    PeriodCheck, SafeStop, SafetyLimits, Trip,
};
pub use setting::{Setting, apply_settings, set_dotted};
pub use shipped::PAPER_SCENARIOS;

pub(crate) use error::parse_error;
use error::{control_error, invalid, model_error};
use file::ScenarioFile;
pub use stack::Stack;
use stack::project_state;

/// Largest accepted integration step (s).
pub const MAX_STEP_S: f64 = 0.1;
/// Longest accepted simulated duration (s).
pub const MAX_DURATION_S: f64 = 3600.0;

/// The setpoints of a scenario (`[reference]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Hub angle setpoint (rad).
    pub theta_rad: f64,
    /// Setpoint of the second predicted output (the first modal coordinate by default).
    pub q: f64,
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
    /// The setpoints (`[reference]`), whatever the controller.
    pub reference: Reference,
    /// The hub-angle setpoints after the first (`[reference] steps`; empty: one move).
    pub reference_steps: Vec<ReferenceStep>,
    /// The AMPC's tuning (`[ampc]`). Every kind has one: the baselines' tuning rules
    /// take the AMPC's bandwidth as their target.
    pub ampc: AmpcConfig,
    /// The nominal controller (`[controller]`): the AMPC or a baseline.
    pub controller_choice: ControllerChoice,
    /// The DC motor (`[actuator] kind = "dc-motor"`): the input is then its voltage.
    pub motor: Option<DcMotor>,
    /// The limit on the plant's input in its unit (the torque limit, or the motor's
    /// `voltage_limit_v`): every command is clipped to it.
    pub input_limit: Option<f64>,
    /// Samples between the measurement a command is computed from and the sample it is
    /// applied from (`[controller] delay_samples`).
    pub delay_samples: usize,
    /// Whether the controller is told each change of the true plant when it happens
    /// (`[controller] oracle = true`, in a simulation): the bound adaptation aims at.
    pub oracle: bool,
    /// Whether the scenario declares the rig's channels (`[sensors]`): the measurement a
    /// rig hands the controller is then those channels; otherwise the full state (with a
    /// bare `[estimator]`, its encoder + tip pair is simulated inside the controller).
    pub sensors_declared: bool,
    /// The sliding-mode layer, if any.
    pub ism: Option<IsmConfig>,
    /// A state estimator between the rig's channels and the controller, with the
    /// channels it reads; `None`: the controller measures the full state (the paper's
    /// assumption).
    pub estimator: Option<EstimatorConfig>,
    /// The disturbance torques, summed.
    pub disturbances: Vec<Disturbance>,
    /// The true plant's changes (`kind = "payload-step"`, the stairs of a
    /// `"stiffness-drift"`), in time order, each over those before it; the controller's
    /// model does not follow them (unless `oracle`).
    pub plant_changes: Vec<PlantChange>,
    /// What `flexlink rig` enforces whatever the controller says (`[safety]`).
    pub safety: Option<SafetyLimits>,
}

impl Scenario {
    /// Parse and validate a scenario from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(parse_error)?;
        if file.adapts() {
            // Adapted keys are resolved by rebuilding the scenario's table.
            return Scenario::from_table(Scenario::parse_table(text)?);
        }
        Scenario::from_file_spec(file).map_err(|e| match Scenario::parse_table(text) {
            Ok(table) => blame::attribute(&table, e),
            Err(_) => e,
        })
    }

    /// Parse TOML text into a table (not yet validated), with the errors of
    /// [`Scenario::from_toml_str`].
    pub fn parse_table(text: &str) -> Result<toml::Table, ScenarioError> {
        toml::from_str(text).map_err(parse_error)
    }

    /// Validate a scenario given as a parsed TOML table (used by sweeps).
    pub fn from_table(table: toml::Table) -> Result<Scenario, ScenarioError> {
        Scenario::validate_table(table.clone()).map_err(|e| blame::attribute(&table, e))
    }

    /// Whether `table` validates, without looking for the key a refusal is about (what
    /// a caller that only needs the verdict and the field's reason wants).
    pub fn validate_only(table: toml::Table) -> Result<Scenario, ScenarioError> {
        Scenario::validate_table(table)
    }

    /// [`Scenario::from_table`] without looking for the key a refusal is about.
    fn validate_table(table: toml::Table) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = table
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| parse_error(e))?;
        let adapt = file
            .estimator
            .as_ref()
            .map(adapt::AdaptSpec::of)
            .transpose()?;
        let mut scenario = Scenario::from_file_spec(file)?;
        if let Some(spec) = adapt.filter(|a| !a.is_empty()) {
            let keys = spec.resolve(&table, &scenario)?;
            if let Some(cfg) = scenario.estimator.as_mut() {
                cfg.adapt = keys;
                cfg.adapt_reset_s = spec.adapt_reset_s;
            }
        }
        Ok(scenario)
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
        let original = read_scenario_text(path)?;
        let text = apply_settings(&original, settings).map_err(in_file)?;
        let scenario = Scenario::from_toml_str(&text).map_err(|e| match e {
            ScenarioError::Parse(_) => {
                setting::malformed_setting(&original, settings).unwrap_or_else(|| in_file(e))
            }
            other => in_file(other),
        })?;
        Ok((scenario, text))
    }

    fn from_file_spec(file: ScenarioFile) -> Result<Scenario, ScenarioError> {
        let name = file.checked_name()?;
        let settings = file.settings()?;
        let step_s = settings.step_s;
        let actuator = actuator::ActuatorSpec::build(file.actuator.as_ref())?;
        let plant = actuator.drive(file.plant.build("plant")?, "plant")?;
        let model = controller_model(&file, &plant, &actuator)?;
        let initial_state =
            file.checked_initial_state(plant.n_states(), settings.divergence_bound)?;

        let controller_spec = file.controller.clone().unwrap_or_default();
        let kind = controller_spec.kind()?;
        if file.ampc.is_some() && kind != ControllerName::Ampc {
            return Err(invalid(
                "ampc",
                format!(
                    "applies to controller.kind = \"ampc\" only (this one is {:?})",
                    kind.name()
                ),
            ));
        }
        let motor = match actuator {
            actuator::Actuator::Torque(_) => None,
            actuator::Actuator::DcMotor(m) => Some(m),
        };
        let input_limit = actuator.input_limit();
        let delay_samples = controller_spec.delay_samples()?;
        let reference = file.reference.build()?;
        let reference_steps = file.reference.steps(settings.duration_s)?;
        let mut ampc =
            file.ampc
                .clone()
                .unwrap_or_default()
                .build(step_s, reference, input_limit)?;
        ampc.command_filter_hz = controller_spec.command_filter_hz();
        // Building the controller validates the tuning against the model (outputs).
        let controller_choice = controller_spec.build(&model, &ampc)?;
        let table = if kind == ControllerName::Ampc {
            "ampc"
        } else {
            "controller"
        };
        nominal_controller(&controller_choice, &model, &ampc, &reference_steps)
            .map_err(|e| control_error(table, e))?;

        let ism = sliding_mode(&file, &model, &initial_state, plant.n_modes(), step_s)?;
        let sensors = file.sensors.as_ref().map(|s| s.build()).transpose()?;
        let estimator = estimator(&file, sensors.as_ref(), &model, step_s)?;
        let volts = plant.coefficients().actuator.is_voltage();
        let safety = file.safety.as_ref().map(|s| s.build(volts)).transpose()?;
        let max_torque_nm = settings.divergence_bound * plant.hub_inertia() / step_s;
        let (disturbances, plant_changes) =
            disturbance::build_all(&file.disturbance, &plant, step_s, max_torque_nm)?;
        Ok(Scenario {
            name,
            settings,
            plant,
            model,
            initial_state,
            reference: Reference {
                theta_rad: reference[0],
                q: reference[1],
            },
            reference_steps,
            ampc,
            controller_choice,
            motor,
            input_limit,
            delay_samples,
            oracle: controller_spec.oracle(),
            sensors_declared: sensors.is_some(),
            ism,
            estimator,
            disturbances,
            plant_changes,
            safety,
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
        for info in COEFFICIENTS {
            let value = |mode| toml::Value::Float(c.value(info.coefficient, mode).unwrap_or(0.0));
            let v = if info.per_mode {
                toml::Value::Array((0..c.modes.len()).map(value).collect())
            } else {
                value(0)
            };
            t.insert(info.key.into(), v);
        }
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
        s.plant_changes.clear();
        s
    }

    /// The rig's channels, when the controller reads sensors rather than the state.
    pub fn sensors(&self) -> Option<&SensorConfig> {
        self.estimator.as_ref().map(|e| &e.sensors)
    }

    /// The metrics of a run of this scenario: of its move to `reference.theta_rad`, on
    /// the samples before the first of `reference_steps` when there are any.
    pub fn metrics_of(&self, traj: &Trajectory) -> crate::metrics::Metrics {
        crate::metrics::first_move(traj, self.reference.theta_rad, &self.reference_steps)
    }

    /// The hub-angle setpoint in force at `t_s`: `reference.theta_rad`, then each of
    /// `reference_steps` from its time on.
    pub fn theta_reference_at(&self, t_s: f64) -> f64 {
        let due = self.reference_steps.partition_point(|s| s.t_s <= t_s);
        match due.checked_sub(1) {
            Some(i) => self.reference_steps[i].theta_rad,
            None => self.reference.theta_rad,
        }
    }

    /// The true value of a scenario key at each of `times` when the simulation changes
    /// it and so knows it: the plant's tip mass (`plant.tip_mass_kg`, with its
    /// `payload-step`s). `None` for any other key.
    pub fn true_value_over(&self, key: &str, times: &[f64]) -> Option<Vec<f64>> {
        (key == "plant.tip_mass_kg").then(|| {
            times
                .iter()
                .map(|&t| {
                    let in_force = self.plant_changes.iter().rev().find(|c| c.t_s <= t);
                    in_force
                        .map_or(&self.plant, |c| &c.plant)
                        .coefficients()
                        .payload
                        .mass_kg
                })
                .collect()
        })
    }

    /// The names of the measurement vector `y` a rig hands the controller, in order:
    /// the `[sensors]` channels; empty when it is the full state.
    pub fn measurement_names(&self) -> Vec<&'static str> {
        match self.sensors() {
            Some(s) if self.sensors_declared => s.names(),
            _ => Vec::new(),
        }
    }

    /// The `[safety]` limits a rig loop enforces: the table's, or without one
    /// [`SafetyLimits::unlimited`] (the rig's clock and the default watchdog still apply).
    pub fn safety_limits(&self) -> SafetyLimits {
        self.safety.unwrap_or_else(SafetyLimits::unlimited)
    }

    /// The unit of the plant's input: `"N m"` or `"V"`.
    pub fn input_unit(&self) -> &'static str {
        self.plant.coefficients().actuator.unit
    }

    /// Simulate this scenario.
    pub fn run(&self, progress: &mut dyn FnMut(usize)) -> Result<Trajectory, RunError> {
        let mut log = Trajectory::default();
        self.run_into(progress, &mut log)?;
        Ok(log)
    }

    /// [`Scenario::run`], logging into `log`: after a failure it holds every sample up
    /// to it.
    pub fn run_into(
        &self,
        progress: &mut dyn FnMut(usize),
        log: &mut Trajectory,
    ) -> Result<(), RunError> {
        let mut controller = self.controller()?;
        let mut disturbance = self.disturbance_signal();
        simulate_into(
            &self.plant,
            controller.as_mut(),
            &mut disturbance,
            &self.initial_state,
            &self.settings,
            progress,
            log,
        )?;
        Ok(())
    }

    /// The disturbance torques and the plant's changes, as every door that steps the
    /// true plant applies them.
    pub fn disturbance_signal(&self) -> DisturbanceSignal {
        DisturbanceSignal::new(&self.disturbances, self.settings.step_s)
            .with_plant_changes(&self.plant_changes)
    }

    /// What looks wrong in the scenario without being invalid, in words: a setpoint
    /// that reads like degrees.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let theta = self.reference.theta_rad;
        if theta.abs() > std::f64::consts::TAU {
            out.push(format!(
                "reference.theta_rad = {theta} rad is {:.1} turns of the hub: a setpoint in \
                 degrees? ({theta}° = {:.4} rad)",
                theta.abs() / std::f64::consts::TAU,
                theta.to_radians()
            ));
        }
        out
    }
}

/// The controller's model: `[model]` over the plant's keys, else the plant as the
/// controller knows it (without the amplifier's dead zone); never more modes than the
/// plant's.
fn controller_model(
    file: &ScenarioFile,
    plant: &FlexibleLink,
    actuator: &actuator::Actuator,
) -> Result<FlexibleLink, ScenarioError> {
    let model = match &file.model {
        // The plant as the controller knows it: without the amplifier's dead zone.
        None if plant.coefficients().actuator.dead_zone == 0.0 => plant.clone(),
        None => {
            let mut c = plant.coefficients().clone();
            c.actuator.dead_zone = 0.0;
            FlexibleLink::new(c).map_err(|e| model_error("model", e))?
        }
        Some(spec) => actuator.drive(spec.clone().overlay(&file.plant).build("model")?, "model")?,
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
    Ok(model)
}

/// The state estimator of `[estimator]`, on the `[sensors]` channels; channels without
/// an estimator are refused (the controller needs a state).
fn estimator(
    file: &ScenarioFile,
    sensors: Option<&SensorConfig>,
    model: &FlexibleLink,
    step_s: f64,
) -> Result<Option<EstimatorConfig>, ScenarioError> {
    Ok(match (&file.estimator, sensors) {
        (Some(e), _) => {
            e.check_adapt()?;
            e.build(sensors, model, step_s)?
        }
        (None, Some(_)) => {
            return Err(invalid(
                "sensors",
                "the controller needs an [estimator] to turn the channels into a state: \
                 add [estimator] with kind = \"ekf\" or \"differentiator\"",
            ));
        }
        (None, None) => None,
    })
}

/// The sliding-mode layer, its input gain checked at the initial state (`plant_modes`:
/// the plant's, whose state the initial state is).
fn sliding_mode(
    file: &ScenarioFile,
    model: &FlexibleLink,
    initial_state: &[f64],
    plant_modes: usize,
    step_s: f64,
) -> Result<Option<IsmConfig>, ScenarioError> {
    Ok(match &file.ism {
        None => None,
        Some(spec) => {
            let cfg = spec.build(model, step_s)?;
            cfg.validate(model.n_states())
                .map_err(|e| control_error("ism", e))?;
            let mut g = [0.0; MAX_STATES];
            let x0_model = project_state(initial_state, plant_modes, model.n_modes());
            input_gain(model, &cfg.f, &x0_model[..model.n_states()], &mut g)
                .map_err(|e| invalid("ism.f", e.to_string()))?;
            Some(cfg)
        }
    })
}
