//! The variables of each unit, derived from its scenario: the one table that both the
//! model description and the runtime read, so that value references cannot drift apart.

use flexlink::control::IsmLaw;
use flexlink::scenario::{ControllerKind, Scenario};
use flexlink::sim::state_columns;

/// Which unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// The flexible link: torque in, state out.
    Plant,
    /// The controller stack: measured state in, torque out.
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
    /// Plant: a coefficient, written into the model at initialization.
    Coefficient(Coefficient),
    /// Plant: the initial value of state entry `i`.
    InitialState(usize),
    /// Plant: the internal integration step (s).
    StepSize,
    /// Plant: the hub torque input.
    Torque,
    /// Plant output / controller input: state entry `i` (the model's state order).
    State(usize),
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
}

/// Plant coefficients exposed as parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coefficient {
    /// `J` (kg m^2).
    RigidInertia,
    /// `alpha_m` (N m s/rad).
    ViscousFriction,
    /// Mode `i`'s coupling (kg m).
    Coupling(usize),
    /// Mode `i`'s modal mass (kg).
    ModalMass(usize),
    /// Mode `i`'s stiffness (N/m).
    Stiffness(usize),
    /// Mode `i`'s damping ratio.
    DampingRatio(usize),
    /// Tip payload mass (kg).
    TipMass,
    /// Tip payload rotary inertia (kg m^2).
    TipInertia,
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
            v.push(Variable::real(
                "tau",
                Input,
                0.0,
                Some("N.m"),
                "hub torque, held over each step",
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
            v.push(Variable::real(
                "rigid_inertia",
                Parameter,
                c.rigid_inertia,
                Some("kg.m2"),
                "rigid-body inertia J",
                Role::Coefficient(Coefficient::RigidInertia),
            ));
            v.push(Variable::real(
                "viscous_friction",
                Parameter,
                c.viscous_friction,
                Some("N.m.s/rad"),
                "motor viscous friction alpha_m",
                Role::Coefficient(Coefficient::ViscousFriction),
            ));
            for (i, m) in c.modes.iter().enumerate() {
                let s = mode_suffix(i);
                v.push(Variable::real(
                    format!("coupling{s}"),
                    Parameter,
                    m.coupling,
                    Some("kg.m"),
                    format!("rigid/flexible coupling of mode {}", i + 1),
                    Role::Coefficient(Coefficient::Coupling(i)),
                ));
                v.push(Variable::real(
                    format!("modal_mass{s}"),
                    Parameter,
                    m.modal_mass,
                    Some("kg"),
                    format!("modal mass of mode {}", i + 1),
                    Role::Coefficient(Coefficient::ModalMass(i)),
                ));
                v.push(Variable::real(
                    format!("stiffness{s}"),
                    Parameter,
                    m.stiffness,
                    Some("N/m"),
                    format!("modal stiffness of mode {}", i + 1),
                    Role::Coefficient(Coefficient::Stiffness(i)),
                ));
                v.push(Variable::real(
                    format!("damping_ratio{s}"),
                    Parameter,
                    m.damping_ratio,
                    None,
                    format!("modal damping ratio of mode {}", i + 1),
                    Role::Coefficient(Coefficient::DampingRatio(i)),
                ));
            }
            v.push(Variable::real(
                "tip_mass_kg",
                Parameter,
                c.payload.mass_kg,
                Some("kg"),
                "tip payload mass",
                Role::Coefficient(Coefficient::TipMass),
            ));
            v.push(Variable::real(
                "tip_inertia_kg_m2",
                Parameter,
                c.payload.inertia_kg_m2,
                Some("kg.m2"),
                "tip payload rotary inertia",
                Role::Coefficient(Coefficient::TipInertia),
            ));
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
            for (name, part, desc) in [
                (
                    "u",
                    CommandPart::Torque,
                    "torque to apply over the step, u_nom + u_ism",
                ),
                (
                    "u_nom",
                    CommandPart::Nominal,
                    "nominal torque (the AMPC or the baseline)",
                ),
                ("u_ism", CommandPart::SlidingMode, "sliding-mode torque"),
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
                    Some("N.m")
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
        }
    }
    v
}
