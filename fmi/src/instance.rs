//! One FMU instance: its variables' values, its lifecycle, and the plant or controller
//! it runs. Everything here is safe Rust; [`crate::api`] only converts C arguments.

use flexlink::control::{Command, Measured, Parameters};
use flexlink::model::{FlexibleLink, LinkCoefficients};
use flexlink::scenario::{ControllerKind, Scenario, Stack, set_dotted};
use flexlink::sensors::{MAX_CHANNELS, SensorSet};
use flexlink::sim::PlantStepper;

use crate::ffi::Log;
use crate::variables::{Causality, CommandPart, Role, Unit, Variable, variables};

/// Where an instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`: parameters may be set.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Stepping,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an error: only reset, terminate or free.
    Failed,
}

/// Why a call is refused; logged and returned as `fmi2Error`.
pub type Refusal = String;

struct PlantRun {
    /// The plant and its state: the stepper and guards of `flexlink run`.
    plant: PlantStepper,
    step_s: f64,
    /// The rig's channels (`[sensors]`), read once per communication point.
    sensors: Option<SensorSet>,
    y: [f64; MAX_CHANNELS],
}

struct ControllerRun {
    measured: Measured<Stack>,
    step_s: f64,
    /// The measurement, filled from the inputs.
    y: Vec<f64>,
    /// The communication point whose command the outputs hold, once computed.
    computed_at: Option<f64>,
    /// Whether an input was set since the command was last computed.
    inputs_set: bool,
}

enum Run {
    None,
    Plant(Box<PlantRun>),
    Controller(Box<ControllerRun>),
}

/// An FMU instance.
pub struct Instance {
    /// The unit it is.
    pub unit: Unit,
    /// Messages to the importer.
    pub log: Log,
    /// The phase of the lifecycle.
    pub phase: Phase,
    table: toml::Table,
    scenario: Scenario,
    vars: Vec<Variable>,
    values: Vec<f64>,
    time: f64,
    run: Run,
}

impl Instance {
    /// An instance of `unit` for the packaged scenario `scenario_text`.
    pub fn new(unit: Unit, scenario_text: &str, log: Log) -> Result<Instance, Refusal> {
        let table = Scenario::parse_table(scenario_text)
            .map_err(|e| format!("resources/scenario.toml: {e}"))?;
        let scenario = Scenario::from_table(table.clone())
            .map_err(|e| format!("resources/scenario.toml: {e}"))?;
        let vars = variables(unit, &scenario);
        let values = vars.iter().map(|v| v.start).collect();
        Ok(Instance {
            unit,
            log,
            phase: Phase::Instantiated,
            table,
            scenario,
            vars,
            values,
            time: 0.0,
            run: Run::None,
        })
    }

    /// The GUID of this unit's model description.
    pub fn guid(&self) -> String {
        crate::description::unit_guid(self.unit, &self.scenario)
    }

    /// Whether initialization completed (a plant or controller was built): the error
    /// state reached after it may still be terminated, the one before it not.
    pub fn initialized(&self) -> bool {
        !matches!(self.run, Run::None)
    }

    /// Back to the state after instantiation (`fmi2Reset`).
    pub fn reset(&mut self) {
        self.values = self.vars.iter().map(|v| v.start).collect();
        self.run = Run::None;
        self.time = 0.0;
        self.phase = Phase::Instantiated;
    }

    fn variable(&self, vr: u32, integer: bool) -> Result<&Variable, Refusal> {
        let v = self
            .vars
            .get(vr as usize)
            .ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.integer != integer {
            let kind = if v.integer { "Integer" } else { "Real" };
            return Err(format!(
                "`{}` (value reference {vr}) is a {kind} variable",
                v.name
            ));
        }
        Ok(v)
    }

    /// `fmi2GetReal` / `fmi2GetInteger` (as f64) of one variable. The controller's
    /// outputs depend directly on its inputs: read after inputs were set at this
    /// communication point, they are the command for those inputs (computed here, once).
    pub fn get(&mut self, vr: u32, integer: bool) -> Result<f64, Refusal> {
        let output = self.variable(vr, integer)?.causality == Causality::Output;
        if output
            && let Run::Controller(c) = &self.run
            && c.inputs_set
            && !c.computed_at.is_some_and(|at| same_point(at, self.time))
        {
            self.compute_command(self.time)?;
        }
        Ok(self.values[vr as usize])
    }

    /// The controller's command for the inputs as set, at communication point `t`.
    fn compute_command(&mut self, t: f64) -> Result<(), Refusal> {
        let Instance {
            vars, values, run, ..
        } = self;
        let Run::Controller(c) = run else {
            return Ok(());
        };
        for (v, value) in vars.iter().zip(values.iter()) {
            match (v.causality, &v.role) {
                (Causality::Input, Role::State(i)) | (Causality::Input, Role::Measurement(i)) => {
                    c.y[*i] = *value
                }
                _ => {}
            }
        }
        let command = c
            .measured
            .step_measured(t, &c.y)
            .map_err(|e| format!("controller at t = {t}: {e}"))?;
        write_command(vars, values, &command);
        write_estimates(vars, values, c.measured.parameters());
        c.computed_at = Some(t);
        c.inputs_set = false;
        Ok(())
    }

    /// `fmi2SetReal` / `fmi2SetInteger` of one variable.
    pub fn set(&mut self, vr: u32, integer: bool, value: f64) -> Result<(), Refusal> {
        let v = self.variable(vr, integer)?.clone();
        if !value.is_finite() {
            return Err(format!("`{}` must be finite, got {value:?}", v.name));
        }
        match v.causality {
            Causality::Output => {
                return Err(format!("`{}` is an output: it cannot be set", v.name));
            }
            Causality::Parameter
                if self.phase != Phase::Instantiated && self.phase != Phase::Initialization =>
            {
                return Err(format!(
                    "`{}` is a fixed parameter: set it before initialization ends",
                    v.name
                ));
            }
            _ => {}
        }
        if v.causality == Causality::Input
            && let Run::Controller(c) = &mut self.run
        {
            // The command at this point is computed once (the controller's state moves
            // on); changing an input it was computed from cannot be honoured.
            if c.computed_at.is_some_and(|at| same_point(at, self.time))
                && self.values[vr as usize] != value
            {
                return Err(format!(
                    "`{}` changed after the command for t = {} s was computed from it: the \
                     controller steps once per communication point",
                    v.name, self.time
                ));
            }
            c.inputs_set = true;
        }
        self.values[vr as usize] = value;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: build the plant or the controller from the
    /// parameters, and compute the initial outputs.
    pub fn initialize(&mut self) -> Result<(), Refusal> {
        self.run = match self.unit {
            Unit::Plant => Run::Plant(Box::new(self.build_plant()?)),
            Unit::Controller => Run::Controller(Box::new(self.build_controller()?)),
        };
        if let Run::Plant(p) = &mut self.run {
            write_plant_outputs(&self.vars, &mut self.values, p);
        }
        self.time = 0.0;
        Ok(())
    }

    fn build_plant(&self) -> Result<PlantRun, Refusal> {
        let mut c: LinkCoefficients = self.scenario.plant.coefficients().clone();
        let n = self.scenario.plant.n_states();
        let mut x = vec![0.0; n];
        let mut step_s = self.scenario.settings.step_s;
        for (v, &value) in self.vars.iter().zip(&self.values) {
            match v.role {
                Role::Coefficient(k, mode) => {
                    if let Some(slot) = c.slot(k, mode) {
                        *slot = value;
                    }
                }
                Role::InitialState(i) => x[i] = value,
                Role::StepSize => step_s = value,
                _ => {}
            }
        }
        if !(step_s > 0.0 && step_s <= flexlink::scenario::MAX_STEP_S) {
            return Err(format!(
                "parameter `step_s` must be in (0, {}] s, got {step_s:?}",
                flexlink::scenario::MAX_STEP_S
            ));
        }
        let link = FlexibleLink::new(c).map_err(|e| self.plant_refusal(e))?;
        let sensors = self
            .scenario
            .sensors()
            .filter(|_| self.scenario.sensors_declared)
            .map(|cfg| SensorSet::new(cfg, &link));
        let plant = PlantStepper::new(link, &x, self.scenario.settings.divergence_bound)
            .map_err(|e| format!("initial state: {e}"))?;
        Ok(PlantRun {
            plant,
            step_s,
            sensors,
            y: [0.0; MAX_CHANNELS],
        })
    }

    fn build_controller(&self) -> Result<ControllerRun, Refusal> {
        let mut table = self.table.clone();
        let mut weights = self.scenario.ampc.q_weights;
        for (v, &value) in self.vars.iter().zip(&self.values) {
            if let Role::Tuning { key, entry } = &v.role {
                match entry {
                    Some(i) => weights[*i] = value,
                    None => {
                        let toml_value = if v.integer {
                            toml::Value::Integer(value as i64)
                        } else {
                            toml::Value::Float(value)
                        };
                        set_dotted(&mut table, key, toml_value)?;
                    }
                }
            }
        }
        if self.scenario.controller_choice.kind == ControllerKind::Ampc {
            set_dotted(
                &mut table,
                "ampc.q_weights",
                toml::Value::Array(weights.iter().map(|w| toml::Value::Float(*w)).collect()),
            )?;
        }
        let scenario = Scenario::from_table(table).map_err(|e| self.controller_refusal(e))?;
        let measured = scenario
            .measured_controller()
            .map_err(|e| format!("controller parameters: {e}"))?;
        Ok(ControllerRun {
            y: vec![0.0; measured.measurement_len()],
            measured,
            step_s: scenario.settings.step_s,
            computed_at: None,
            inputs_set: false,
        })
    }

    /// The model's refusal of the plant's coefficients, naming the parameter as this
    /// unit calls it (`modal_mass_2` for the model's `modes[1].modal_mass`).
    fn plant_refusal(&self, e: flexlink::model::ModelError) -> Refusal {
        let flexlink::model::ModelError::InvalidParameter { name, reason } = &e else {
            return format!("plant parameters: {e}");
        };
        let (mode, key) = match name.strip_prefix("modes[").and_then(|r| r.split_once("].")) {
            Some((i, key)) => (i.parse().unwrap_or(0), key),
            None => (0, name.as_str()),
        };
        let var = self.vars.iter().find(
            |v| matches!(v.role, Role::Coefficient(k, m) if k.info().key == key && m == mode),
        );
        match var {
            Some(v) => format!("plant parameter `{}`: {reason}", v.name),
            None => format!("plant parameters: {e}"),
        }
    }

    /// The scenario's refusal of the controller's tuning, naming the parameter as this
    /// unit calls it (`q_theta` for the scenario's `ampc.q_weights[0]`).
    fn controller_refusal(&self, e: flexlink::scenario::ScenarioError) -> Refusal {
        let flexlink::scenario::ScenarioError::Invalid { field, reason } = &e else {
            return format!("controller parameters: {e}");
        };
        let var = self.vars.iter().find(|v| match &v.role {
            Role::Tuning { key, entry: None } => field == key,
            Role::Tuning {
                key,
                entry: Some(i),
            } => *field == format!("{key}[{i}]"),
            _ => false,
        });
        match var {
            Some(v) => format!("controller parameter `{}` (`{field}`): {reason}", v.name),
            None => format!("controller parameters: {e}"),
        }
    }

    /// `fmi2DoStep(t, h)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Refusal> {
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return Err(format!(
                "doStep needs a finite time and a positive step, got t = {t:?}, h = {h:?}"
            ));
        }
        // The communication point is where the last step ended (the units keep no
        // history to jump back to, nor skip ahead without stepping), to rounding of the
        // sum of the steps.
        if !same_point(t, self.time) {
            return Err(format!(
                "currentCommunicationPoint = {t:?} s, but the unit is at t = {:?} s",
                self.time
            ));
        }
        let Instance {
            vars, values, run, ..
        } = self;
        match run {
            Run::None => return Err("doStep before initialization".to_string()),
            Run::Plant(p) => {
                let tau = vars
                    .iter()
                    .zip(values.iter())
                    .find(|(v, _)| v.role == Role::Torque)
                    .map_or(0.0, |(_, x)| *x);
                let p = p.as_mut();
                // Substeps of at most step_s: one RK4 step when h = step_s, as `run`.
                let n = ((h / p.step_s) * (1.0 - 1e-12)).ceil().max(1.0);
                if n > 1e7 {
                    return Err(format!(
                        "a step of {h:?} s would take {n:e} substeps of step_s = {:?} s",
                        p.step_s
                    ));
                }
                let dt = h / n;
                for i in 0..n as usize {
                    let (from, to) = (t + i as f64 * dt, t + (i + 1) as f64 * dt);
                    p.plant.step(tau, dt, from, to).map_err(|e| e.to_string())?;
                }
                write_plant_outputs(vars, values, p);
            }
            Run::Controller(c) => {
                if (h - c.step_s).abs() > 1e-9 * c.step_s {
                    return Err(format!(
                        "the controller is sampled: the communication step must be the scenario's step_s = {:?} s, got {h:?} s",
                        c.step_s
                    ));
                }
                // Commit the command for t: computed now from the inputs unless an
                // output was read after they were set (then it already is).
                if !c.computed_at.is_some_and(|at| same_point(at, t)) {
                    self.compute_command(t)?;
                }
            }
        }
        self.time = t + h;
        Ok(())
    }

    /// The time reached by the last step.
    pub fn time(&self) -> f64 {
        self.time
    }
}

/// Whether two communication times are the same point: equal to the rounding of a sum
/// of steps (`t_k + h` against the master's `(k + 1) h`).
fn same_point(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

/// The plant's outputs (state entries, tip deflection, energy, the rig's channels) at
/// its current state; the channels are read (noise drawn) once per call.
fn write_plant_outputs(vars: &[Variable], values: &mut [f64], p: &mut PlantRun) {
    let (link, x): (&FlexibleLink, &[f64]) = (p.plant.plant(), p.plant.state());
    let (tip, energy) = (link.tip_deflection(x), link.energy(x));
    if let Some(s) = &mut p.sensors {
        s.measure(x, &mut p.y);
    }
    for (v, value) in vars.iter().zip(values.iter_mut()) {
        match v.role {
            Role::State(i) => *value = x[i],
            Role::TipDeflection => *value = tip,
            Role::Energy => *value = energy,
            Role::Measurement(i) => *value = p.y[i],
            _ => {}
        }
    }
}

/// The adapted keys' estimates and standard deviations after the step.
fn write_estimates(vars: &[Variable], values: &mut [f64], p: Option<Parameters<'_>>) {
    let Some(p) = p else { return };
    for (v, value) in vars.iter().zip(values.iter_mut()) {
        if let Role::Estimate { index, std } = v.role {
            let series = if std { p.std } else { p.values };
            if let Some(x) = series.get(index) {
                *value = *x;
            }
        }
    }
}

/// The controller's outputs from its command.
fn write_command(vars: &[Variable], values: &mut [f64], c: &Command) {
    for (v, value) in vars.iter().zip(values.iter_mut()) {
        if let Role::Command(part) = v.role {
            *value = match part {
                CommandPart::Torque => c.torque(),
                CommandPart::Nominal => c.u_nom,
                CommandPart::SlidingMode => c.u_ism,
                CommandPart::Surface => c.s,
                CommandPart::Slack => c.slack,
            };
        }
    }
}
