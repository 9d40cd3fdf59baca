//! The signals of a trajectory as every door names them: one table (name, unit,
//! meaning) that `trajectory.csv`, the Python `RunResult`, the figures and the docs read,
//! so that a quantity has one name everywhere.

use super::Trajectory;
use crate::model::FlexibleLink;

/// One named signal of a run, with its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Its name in `trajectory.csv`, Python and the docs.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it is, in a few words.
    pub meaning: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// The logged command and plant signals: `(name, unit, meaning)`, in `trajectory.csv`'s
/// order after the first mode's states.
pub const COMMAND_SIGNALS: [(&str, &str, &str); 8] = [
    ("u_nom", "N m", "nominal command (MPC or baseline)"),
    (
        "u_ism",
        "N m",
        "sliding-mode correction (0 without the layer)",
    ),
    ("u", "N m", "command applied to the plant, after saturation"),
    (
        "disturbance",
        "N m",
        "matched disturbance torque added at the hub",
    ),
    (
        "s",
        "rad/s",
        "integral sliding variable (0 without the layer)",
    ),
    (
        "tip_deflection",
        "m",
        "tip deflection w(L) = sum phi_i(L) q_i",
    ),
    ("energy", "J", "mechanical energy T + V of the plant"),
    (
        "slack",
        "-",
        "largest slack of the soft output constraints (0 without)",
    ),
];

/// The state columns of `trajectory.csv`, in its order, as `(name, state index)`:
/// `theta, q, theta_dot, q_dot` (the first mode), then the other modes and their rates.
pub fn state_columns(plant: &FlexibleLink) -> Vec<(String, usize)> {
    let p = plant.n_modes() + 1;
    let names = plant.state_names();
    let mut columns: Vec<(String, usize)> = ["theta", "q", "theta_dot", "q_dot"]
        .into_iter()
        .zip([0, 1, p, p + 1])
        .map(|(n, i)| (n.to_string(), i))
        .collect();
    columns.extend((2..p).chain(p + 2..2 * p).map(|i| (names[i].clone(), i)));
    columns
}

/// Unit and meaning of the state at `index` of a plant with `n_modes` modes.
pub(crate) fn state_unit_and_meaning(index: usize, n_modes: usize) -> (&'static str, String) {
    let p = n_modes + 1;
    match index {
        0 => ("rad", "hub angle".to_string()),
        i if i < p => ("m", format!("modal coordinate of mode {i}")),
        i if i == p => ("rad/s", "hub rate".to_string()),
        i => ("m/s", format!("rate of mode {}", i - p)),
    }
}

/// Every column of a closed-loop `trajectory.csv`, in its order: `t`, the first mode's
/// states, [`COMMAND_SIGNALS`], the other modes' states, (with an estimator) the
/// estimates `theta_hat, q_hat, theta_dot_hat, q_dot_hat`, then `q2_hat`.. and
/// `q2_dot_hat`.. for a model of more modes; then the applied input by its unit
/// (`u_nm` or `u_v`, with `hub_torque_nm` for a motor), and one `y_<channel>` per
/// channel the controller read.
pub fn closed_loop_columns(traj: &Trajectory, plant: &FlexibleLink) -> Vec<Column> {
    let states = state_columns(plant);
    let (first, extra) = states.split_at(4);
    let state = |(name, i): &(String, usize)| {
        let (unit, meaning) = state_unit_and_meaning(*i, plant.n_modes());
        Column {
            name: name.clone(),
            unit,
            meaning,
            values: traj.component(*i).collect(),
        }
    };
    let mut out = vec![Column {
        name: "t".into(),
        unit: "s",
        meaning: "time".into(),
        values: traj.t.clone(),
    }];
    out.extend(first.iter().map(state));
    let logged = [
        &traj.u_nom,
        &traj.u_ism,
        &traj.u,
        &traj.disturbance,
        &traj.s,
        &traj.tip_deflection,
        &traj.energy,
        &traj.slack,
    ];
    let input_unit = plant.coefficients().actuator.unit;
    out.extend(
        COMMAND_SIGNALS
            .iter()
            .zip(logged)
            .map(|(&(name, unit, meaning), v)| Column {
                name: name.into(),
                // The commands are in the plant's input unit (N m, or V for a motor).
                unit: if name.starts_with("u") {
                    input_unit
                } else {
                    unit
                },
                meaning: meaning.into(),
                values: v.clone(),
            }),
    );
    out.extend(extra.iter().map(state));
    out.extend(estimate_columns(traj));
    out.extend(input_columns(traj, plant));
    for (i, name) in traj.measurement_names.iter().enumerate() {
        let (unit, meaning) = channel_unit_and_meaning(name);
        out.push(Column {
            name: format!("y_{name}"),
            unit,
            meaning: format!("{meaning}, as the controller received it"),
            values: traj.measurement_component(i),
        });
    }
    out.extend(parameter_columns(traj));
    out
}

/// `p_<key>` and `p_<key>_std` per adapted key (`[estimator] adapt`); none without.
fn parameter_columns(traj: &Trajectory) -> Vec<Column> {
    let mut out = Vec::with_capacity(2 * traj.parameter_names.len());
    for (k, name) in traj.parameter_names.iter().enumerate() {
        let (values, std) = traj.parameter_component(k);
        let unit = traj.parameter_units[k];
        out.push(Column {
            name: format!("p_{name}"),
            unit,
            meaning: format!("the EKF's estimate of {name}"),
            values,
        });
        out.push(Column {
            name: format!("p_{name}_std"),
            unit,
            meaning: format!("the standard deviation of that estimate of {name}"),
            values: std,
        });
    }
    out
}

/// The applied input named by its unit (`u_nm` or `u_v`), and for a motor the torque
/// it put on the hub.
fn input_columns(traj: &Trajectory, plant: &FlexibleLink) -> Vec<Column> {
    let actuator = plant.coefficients().actuator;
    let mut out = vec![Column {
        name: actuator.input_column().into(),
        unit: actuator.unit,
        meaning: format!("input applied to the plant ({})", actuator.unit),
        values: traj.u.clone(),
    }];
    if actuator.is_voltage() {
        out.push(Column {
            name: "hub_torque_nm".into(),
            unit: "N m",
            meaning: "torque the motor put on the hub, k_u u - b_emf theta_dot".into(),
            values: (0..traj.len())
                .map(|k| plant.actuator_torque(traj.state(k), traj.u[k]))
                .collect(),
        });
    }
    out
}

/// Unit and meaning of a measurement channel.
pub(crate) fn channel_unit_and_meaning(name: &str) -> (&'static str, &'static str) {
    match name {
        "encoder" => ("rad", "encoder hub angle"),
        "strain" => ("rad or V", "strain-gauge reading"),
        "tip" => ("m", "tip-sensor deflection"),
        _ => ("rad/s", "tachometer hub rate"),
    }
}

/// Every column of an open-loop `trajectory.csv`: `t`, the states (in
/// [`state_columns`]' order), the applied input (`tau` in N m, or `u_v` in V for a
/// motor), `tip_deflection`, `energy`.
pub fn open_loop_columns(traj: &Trajectory, plant: &FlexibleLink) -> Vec<Column> {
    let mut out = vec![Column {
        name: "t".into(),
        unit: "s",
        meaning: "time".into(),
        values: traj.t.clone(),
    }];
    for (name, i) in state_columns(plant) {
        let (unit, meaning) = state_unit_and_meaning(i, plant.n_modes());
        out.push(Column {
            name,
            unit,
            meaning,
            values: traj.component(i).collect(),
        });
    }
    // The input's column is named by its unit: `tau` for a torque, `u_v` for a motor's
    // volts (as in a closed loop's trajectory.csv).
    let (input_name, input_meaning) = match plant.coefficients().actuator.unit {
        "V" => ("u_v", "motor voltage applied"),
        _ => ("tau", "torque applied at the hub"),
    };
    let input_unit = plant.coefficients().actuator.unit;
    for (name, unit, meaning, v) in [
        (input_name, input_unit, input_meaning, &traj.u),
        (
            "tip_deflection",
            "m",
            COMMAND_SIGNALS[5].2,
            &traj.tip_deflection,
        ),
        ("energy", "J", COMMAND_SIGNALS[6].2, &traj.energy),
    ] {
        out.push(Column {
            name: name.into(),
            unit,
            meaning: meaning.into(),
            values: v.clone(),
        });
    }
    out
}

/// The estimate's columns in the model's layout: the first mode's four columns first (as
/// the state columns), then the other modes' coordinates and rates; none without an
/// estimator.
fn estimate_columns(traj: &Trajectory) -> Vec<Column> {
    if traj.n_estimate == 0 {
        return Vec::new();
    }
    let pm = traj.n_estimate / 2;
    let mut estimated = vec![
        ("theta_hat".to_string(), 0),
        ("q_hat".to_string(), 1),
        ("theta_dot_hat".to_string(), pm),
        ("q_dot_hat".to_string(), pm + 1),
    ];
    estimated.extend((2..pm).map(|i| (format!("q{i}_hat"), i)));
    estimated.extend((2..pm).map(|i| (format!("q{i}_dot_hat"), pm + i)));
    estimated
        .into_iter()
        .map(|(name, i)| {
            let (unit, meaning) = state_unit_and_meaning(i, pm - 1);
            Column {
                name,
                unit,
                meaning: format!("estimate of the {meaning}"),
                values: traj.estimate_component(i),
            }
        })
        .collect()
}
