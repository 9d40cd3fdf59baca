//! The variables of each unit, derived from its scenario: the one table that both the
//! model description and the runtime read, so that value references cannot drift apart.

use flexlink::control::IsmLaw;
use flexlink::model::{COEFFICIENTS, Coefficient, CoefficientInfo};
use flexlink::scenario::{ControllerKind, Scenario};
use flexlink::sim::state_columns;

/// Which unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// The flexible link: torque in, state out.
    Plant,
    /// The controller stack: the rig's measurement in, the plant's input out.
    Controller,
}

impl Unit {
    /// The model identifier (and the shared library's name inside the `.fmu`).
    pub fn model_identifier(self) -> &'static str {
        match self {
            Unit::Plant => "flexlink_plant",
            Unit::Controller => "flexlink_controller",
        }
    }

    /// The name in `resources/unit.txt`.
    pub fn from_name(name: &str) -> Option<Unit> {
        match name.trim() {
            "plant" => Some(Unit::Plant),
            "controller" => Some(Unit::Controller),
            _ => None,
        }
    }

    /// The inverse of [`Unit::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            Unit::Plant => "plant",
            Unit::Controller => "controller",
        }
    }
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// A fixed parameter, set before initialization.
    Parameter,
    /// An input, set before each step.
    Input,
    /// An output, computed.
    Output,
}

/// What a variable stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// Plant: a coefficient (of mode `.1` for the per-mode ones), written into the
    /// model at initialization.
    Coefficient(Coefficient, usize),
    /// Plant: the initial value of state entry `i`.
    InitialState(usize),
    /// Plant: the internal integration step (s).
    StepSize,
    /// Plant: its input (the hub torque, or a motor's voltage).
    Torque,
    /// Plant output / controller input: state entry `i` (the model's state order).
    State(usize),
    /// Plant output / controller input: channel `i` of the scenario's `[sensors]`.
    Measurement(usize),
    /// Plant output: the tip deflection.
    TipDeflection,
    /// Plant output: the mechanical energy.
    Energy,
    /// Controller: a tuning value, the scenario key it sets (`ampc.np`), and for a
    /// two-entry key (`ampc.q_weights`) which entry.
    Tuning {
        /// The scenario key.
        key: &'static str,
        /// Which entry of an array key.
        entry: Option<usize>,
    },
    /// Controller output: a part of the command.
    Command(CommandPart),
    /// Controller output: adapted key `index`'s estimate, or its standard deviation.
    Estimate {
        /// Which key of `[estimator] adapt`.
        index: usize,
        /// The standard deviation rather than the estimate.
        std: bool,
    },
}

/// Parts of the controller's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandPart {
    /// The torque to apply.
    Torque,
    /// AMPC torque.
    Nominal,
    /// Sliding-mode torque.
    SlidingMode,
    /// Sliding variable.
    Surface,
    /// Largest slack of soft output constraints.
    Slack,
}

/// One model variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name (the names of `trajectory.csv` for states).
    pub name: String,
    /// Integer (`np`, `nc`) or Real.
    pub integer: bool,
    /// Parameter, input or output.
    pub causality: Causality,
    /// Start value (parameters and inputs).
    pub start: f64,
    /// Unit name, declared in the model description's unit definitions.
    pub unit: Option<&'static str>,
    /// A line of description.
    pub description: String,
    /// What it stands for.
    pub role: Role,
}

impl Variable {
    fn real(
        name: impl Into<String>,
        causality: Causality,
        start: f64,
        unit: Option<&'static str>,
        description: impl Into<String>,
        role: Role,
    ) -> Variable {
        Variable {
            name: name.into(),
            integer: false,
            causality,
            start,
            unit,
            description: description.into(),
            role,
        }
    }
}

/// The unit of state entry `name`.
fn state_unit(name: &str) -> Option<&'static str> {
    match name {
        "theta" => Some("rad"),
        "theta_dot" => Some("rad/s"),
        n if n.ends_with("_dot") => Some("1/s"),
        _ => None,
    }
}

/// The unit of a measurement channel (a strain gauge's depends on its calibration).
fn channel_unit(name: &str) -> Option<&'static str> {
    match name {
        "encoder" => Some("rad"),
        "tip" => Some("m"),
        "tachometer" => Some("rad/s"),
        _ => None,
    }
}

/// Suffix of mode `i` (0-based) as in the state names: `""`, `"2"`, `"3"`, ...
fn mode_suffix(i: usize) -> String {
    if i == 0 {
        String::new()
    } else {
        (i + 1).to_string()
    }
}

/// The variables of `unit` for `scenario`, in value-reference order (vr = index).
pub fn variables(unit: Unit, scenario: &Scenario) -> Vec<Variable> {
    use Causality::*;
    let plant = &scenario.plant;
    let states = state_columns(plant);
    let mut v = Vec::new();
    match unit {
        Unit::Plant => {
            let c = plant.coefficients();
            // The plant's input: the hub torque, or a motor's voltage.
            let (input, unit, what) = if scenario.input_unit() == "V" {
                ("u_v", "V", "motor voltage, held over each step")
            } else {
                ("tau", "N.m", "hub torque, held over each step")
            };
            v.push(Variable::real(
                input,
                Input,
                0.0,
                Some(unit),
                what,
                Role::Torque,
            ));
            for (name, i) in &states {
                v.push(Variable::real(
                    name,
                    Output,
                    0.0,
                    state_unit(name),
                    format!("state `{name}`"),
                    Role::State(*i),
                ));
            }
            v.push(Variable::real(
                "tip_deflection",
                Output,
                0.0,
                Some("m"),
                "tip deflection w(L)",
                Role::TipDeflection,
            ));
            v.push(Variable::real(
                "energy",
                Output,
                0.0,
                Some("J"),
                "mechanical energy",
                Role::Energy,
            ));
            // The rig's channels, as the controller unit's inputs of the same names.
            for (i, name) in scenario.measurement_names().into_iter().enumerate() {
                v.push(Variable::real(
                    name,
                    Output,
                    0.0,
                    channel_unit(name),
                    format!("the `{name}` channel of [sensors], read at the communication point"),
                    Role::Measurement(i),
                ));
            }
            // The coefficients' table: the link-wide ones, then each mode's, then the
            // payload's (the value-reference order of earlier releases).
            let first_per_mode = COEFFICIENTS.iter().position(|k| k.per_mode).unwrap_or(0);
            let (before, rest) = COEFFICIENTS.split_at(first_per_mode);
            let (per_mode, after): (Vec<&CoefficientInfo>, Vec<&CoefficientInfo>) =
                rest.iter().partition(|k| k.per_mode);
            let unit = |k: &CoefficientInfo| (!k.unit.is_empty()).then_some(k.unit);
            let value = |k: &CoefficientInfo, i: usize| c.value(k.coefficient, i).unwrap_or(0.0);
            let scalar = |k: &CoefficientInfo| {
                Variable::real(
                    k.key,
                    Parameter,
                    value(k, 0),
                    unit(k),
                    k.meaning,
                    Role::Coefficient(k.coefficient, 0),
                )
            };
            v.extend(before.iter().map(scalar));
            for i in 0..c.modes.len() {
                for k in &per_mode {
                    v.push(Variable::real(
                        format!("{}{}", k.key, mode_suffix(i)),
                        Parameter,
                        value(k, i),
                        unit(k),
                        format!("{} of mode {}", k.meaning, i + 1),
                        Role::Coefficient(k.coefficient, i),
                    ));
                }
            }
            v.extend(after.iter().map(|k| scalar(k)));
            for (name, i) in &states {
                v.push(Variable::real(
                    format!("{name}0"),
                    Parameter,
                    scenario.initial_state[*i],
                    state_unit(name),
                    format!("initial `{name}`"),
                    Role::InitialState(*i),
                ));
            }
            v.push(Variable::real(
                "step_s",
                Parameter,
                scenario.settings.step_s,
                Some("s"),
                "internal RK4 step: a communication step is split into steps of at most this",
                Role::StepSize,
            ));
        }
        Unit::Controller => {
            let names = scenario.measurement_names();
            if names.is_empty() {
                for (name, i) in &states {
                    v.push(Variable::real(
                        name,
                        Input,
                        0.0,
                        state_unit(name),
                        format!("measured `{name}`"),
                        Role::State(*i),
                    ));
                }
            }
            for (i, name) in names.into_iter().enumerate() {
                v.push(Variable::real(
                    name,
                    Input,
                    0.0,
                    channel_unit(name),
                    format!("channel {i} of the rig's measurement (`{name}` of [sensors])"),
                    Role::Measurement(i),
                ));
            }
            let input_unit = if scenario.input_unit() == "V" {
                "V"
            } else {
                "N.m"
            };
            for (name, part, desc) in [
                (
                    "u",
                    CommandPart::Torque,
                    "input to apply from this communication point, u_nom + u_ism (N m, or V for a motor)",
                ),
                (
                    "u_nom",
                    CommandPart::Nominal,
                    "nominal input (the AMPC or the baseline)",
                ),
                ("u_ism", CommandPart::SlidingMode, "sliding-mode correction"),
                ("s", CommandPart::Surface, "integral sliding variable"),
                (
                    "slack",
                    CommandPart::Slack,
                    "largest slack of the soft output constraints",
                ),
            ] {
                let unit = if name == "s" || name == "slack" {
                    None
                } else {
                    Some(input_unit)
                };
                v.push(Variable::real(
                    name,
                    Output,
                    0.0,
                    unit,
                    desc,
                    Role::Command(part),
                ));
            }
            let a = &scenario.ampc;
            let mut int = |name: &str, start: usize, key: &'static str, desc: &str| {
                v.push(Variable {
                    integer: true,
                    ..Variable::real(
                        name,
                        Parameter,
                        start as f64,
                        None,
                        desc,
                        Role::Tuning { key, entry: None },
                    )
                })
            };
            // The AMPC's tuning; a baseline controller keeps its scenario's gains.
            if scenario.controller_choice.kind == ControllerKind::Ampc {
                int("np", a.np, "ampc.np", "prediction horizon (samples)");
                int("nc", a.nc, "ampc.nc", "control horizon (samples)");
                v.push(Variable::real(
                    "q_theta",
                    Parameter,
                    a.q_weights[0],
                    None,
                    "weight of the first predicted output",
                    Role::Tuning {
                        key: "ampc.q_weights",
                        entry: Some(0),
                    },
                ));
                v.push(Variable::real(
                    "q_q1",
                    Parameter,
                    a.q_weights[1],
                    None,
                    "weight of the second predicted output",
                    Role::Tuning {
                        key: "ampc.q_weights",
                        entry: Some(1),
                    },
                ));
                v.push(Variable::real(
                    "r",
                    Parameter,
                    a.r_weights[0],
                    None,
                    "input increment weight (every move)",
                    Role::Tuning {
                        key: "ampc.r_weight",
                        entry: None,
                    },
                ));
            }
            v.push(Variable::real(
                "theta_ref",
                Parameter,
                a.reference[0],
                Some("rad"),
                "hub angle setpoint",
                Role::Tuning {
                    key: "reference.theta_rad",
                    entry: None,
                },
            ));
            v.push(Variable::real(
                "q_ref",
                Parameter,
                a.reference[1],
                None,
                "setpoint of the second predicted output",
                Role::Tuning {
                    key: "reference.q",
                    entry: None,
                },
            ));
            match scenario.ism.as_ref().map(|i| &i.law) {
                Some(IsmLaw::SuperTwisting { alpha, lambda, .. }) => {
                    v.push(Variable::real(
                        "alpha",
                        Parameter,
                        *alpha,
                        None,
                        "super-twisting integral gain",
                        Role::Tuning {
                            key: "ism.alpha",
                            entry: None,
                        },
                    ));
                    v.push(Variable::real(
                        "lambda",
                        Parameter,
                        *lambda,
                        None,
                        "super-twisting proportional gain",
                        Role::Tuning {
                            key: "ism.lambda",
                            entry: None,
                        },
                    ));
                }
                Some(IsmLaw::Sign { v_m, k }) => {
                    v.push(Variable::real(
                        "v_m",
                        Parameter,
                        *v_m,
                        None,
                        "sign law: disturbance bound",
                        Role::Tuning {
                            key: "ism.v_m",
                            entry: None,
                        },
                    ));
                    v.push(Variable::real(
                        "k",
                        Parameter,
                        *k,
                        None,
                        "sign law: reaching gain",
                        Role::Tuning {
                            key: "ism.k",
                            entry: None,
                        },
                    ));
                }
                None => {}
            }
            push_estimates(scenario, &mut v);
        }
    }
    v
}

/// The adapted keys' estimates and standard deviations (`[estimator] adapt`), after
/// every other variable so that the value references of a scenario without them stay.
fn push_estimates(scenario: &Scenario, v: &mut Vec<Variable>) {
    let keys = scenario.estimator.as_ref().map(|e| e.adapt.as_slice());
    for (i, key) in keys.unwrap_or_default().iter().enumerate() {
        // The input bias's unit is the input's ("N m" or "V"), as for every key.
        let unit = fmi_unit(key.unit);
        for std in [false, true] {
            let (name, what) = if std {
                (format!("{}_std", key.column()), "standard deviation of")
            } else {
                (key.column(), "estimate of")
            };
            v.push(Variable::real(
                name,
                Causality::Output,
                if std { key.initial_std } else { key.initial },
                unit,
                format!("{what} the adapted key `{}`", key.name),
                Role::Estimate { index: i, std },
            ));
        }
    }
}

/// The model description's spelling of a scenario key's unit (`N m` is `N.m`), or none
/// for a pure number or a unit the description does not declare.
fn fmi_unit(key_unit: &str) -> Option<&'static str> {
    const SPELLINGS: [(&str, &str); 10] = [
        ("kg", "kg"),
        ("kg m", "kg.m"),
        ("kg m^2", "kg.m2"),
        ("N m", "N.m"),
        ("N/m", "N/m"),
        ("N m s/rad", "N.m.s/rad"),
        ("N m^2", "N.m2"),
        ("V", "V"),
        ("m", "m"),
        ("rad", "rad"),
    ];
    SPELLINGS
        .iter()
        .find(|(k, _)| *k == key_unit)
        .map(|(_, f)| *f)
}
