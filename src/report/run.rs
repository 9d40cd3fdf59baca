//! The report of a single `flexlink run`: `metrics.json` and the run's figures.

use serde::Serialize;

use super::plot::{self, Figure, line};
use super::{OutputDir, ReportError};
use crate::control::gains::GainCheck;
use crate::metrics::{
    Metrics, active_fraction, constrained_output, constraint_violation, max_abs_deviation,
};
use crate::scenario::{RunError, Scenario};
use crate::sim::Trajectory;

/// `metrics.json` of `flexlink run`.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub scenario: String,
    #[serde(flatten)]
    pub metrics: Metrics,
    /// `max |theta - theta_nominal|` against the nominal twin (rad), with `--compare-nominal`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_theta_deviation: Option<f64>,
    /// `max |q - q_nominal|` against the nominal twin, with `--compare-nominal`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_q_deviation: Option<f64>,
    /// Per `[[ampc.constraint]]`, in declaration order: the largest violation of its
    /// bounds by the plant's output over the run (0 if it held).
    pub max_constraint_violation: Vec<f64>,
    /// Share of samples at which a constraint of the MPC move (torque, rate or output)
    /// was binding.
    pub active_fraction: f64,
    /// Gain guidance for the sliding-mode layer, if there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gain_check: Option<GainCheck>,
}

impl RunReport {
    /// `nominal` is the nominal twin's run, if it was made; the gain check uses `F g`
    /// along it (or along the run itself).
    pub fn new(scenario: &Scenario, traj: &Trajectory, nominal: Option<&Trajectory>) -> Self {
        let metrics = Metrics::of(traj, scenario.ampc.reference[0]);
        let deviation =
            |f: fn(&Trajectory) -> Vec<f64>| nominal.map(|n| max_abs_deviation(&f(traj), &f(n)));
        RunReport {
            scenario: scenario.name.clone(),
            metrics,
            max_abs_theta_deviation: deviation(Trajectory::theta),
            max_abs_q_deviation: deviation(Trajectory::q),
            max_constraint_violation: scenario
                .ampc
                .output_constraints
                .iter()
                .map(|c| constraint_violation(traj, &scenario.plant, c))
                .collect(),
            active_fraction: active_fraction(traj),
            gain_check: scenario.ism.as_ref().map(|ism| {
                GainCheck::assess(
                    &ism.law,
                    scenario.perturbation_bounds(nominal.unwrap_or(traj)),
                )
            }),
        }
    }
}

/// A finished `run`: the trajectory, the nominal twin's if asked for, and the report.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The closed loop.
    pub trajectory: Trajectory,
    /// The nominal twin's closed loop (`--compare-nominal`).
    pub nominal: Option<Trajectory>,
    /// `metrics.json`.
    pub report: RunReport,
}

/// Run `scenario` (and its nominal twin with `compare_nominal`); `progress` gets the
/// steps done in each run. The one way the CLI and the bindings run a scenario.
pub fn run_scenario(
    scenario: &Scenario,
    compare_nominal: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<RunOutcome, RunError> {
    let trajectory = scenario.run(progress)?;
    let nominal = match compare_nominal {
        true => Some(scenario.nominal().run(progress)?),
        false => None,
    };
    let report = RunReport::new(scenario, &trajectory, nominal.as_ref());
    Ok(RunOutcome {
        trajectory,
        nominal,
        report,
    })
}

/// Figures of a single run: theta, q, torques and (with a sliding-mode layer) `s`.
pub fn run_figures(
    out: &OutputDir,
    scenario: &Scenario,
    traj: &Trajectory,
    nominal: Option<&Trajectory>,
) -> Result<(), ReportError> {
    let t = &traj.t;
    let theta = traj.theta();
    let reference = vec![scenario.ampc.reference[0]; traj.len()];
    let (theta_nom, q_nom) = nominal.map_or((Vec::new(), Vec::new()), |n| (n.theta(), n.q()));
    let mut theta_series = vec![line("θ", t, &theta, 0, false)];
    // Every mode of the plant, then the nominal twin's and the estimate's first mode.
    let subscripts = ["₁", "₂", "₃", "₄", "₅"];
    let modes: Vec<Vec<f64>> = (0..scenario.plant.n_modes())
        .map(|i| traj.component(1 + i).collect())
        .collect();
    let mut q_series: Vec<_> = modes
        .iter()
        .enumerate()
        .map(|(i, q)| line(&format!("q{}", subscripts[i % 5]), t, q, i, false))
        .collect();
    if nominal.is_some() {
        theta_series.push(line("θ, nominal run", t, &theta_nom, 1, true));
        q_series.push(line("q₁, nominal run", t, &q_nom, 1, true));
    }
    let q_hat = traj.estimate_component(1);
    if !q_hat.is_empty() {
        q_series.push(line("q̂₁, EKF estimate", t, &q_hat, 2, false));
    }
    theta_series.push(line("θ_ref", t, &reference, 4, true));
    plot::save(
        out,
        "theta",
        &Figure {
            title: format!("{}: angular position", scenario.name),
            y_label: "θ (rad)".to_string(),
            y_log10: false,
            series: theta_series,
        },
    )?;
    plot::save(
        out,
        "q",
        &Figure {
            title: format!("{}: modal coordinates", scenario.name),
            y_label: "q (modal coordinates)".to_string(),
            y_log10: false,
            series: q_series,
        },
    )?;
    plot::save(
        out,
        "tip_deflection",
        &Figure {
            title: format!("{}: tip deflection w(L) = Σ φᵢ(L) qᵢ", scenario.name),
            y_label: "w(L) (m)".to_string(),
            y_log10: false,
            series: vec![line("w(L)", t, &traj.tip_deflection, 0, false)],
        },
    )?;
    let mut torque = vec![line("τ_nom = u_nom", t, &traj.u_nom, 0, false)];
    if scenario.ism.is_some() {
        torque.push(line("u_ism", t, &traj.u_ism, 1, false));
        torque.push(line("u = u_nom + u_ism", t, &traj.u, 2, false));
    }
    if !scenario.disturbances.is_empty() {
        torque.push(line("disturbance v", t, &traj.disturbance, 3, true));
    }
    let limits = &scenario.ampc.constraints;
    let limit_lines: Vec<(String, Vec<f64>)> =
        [("u_min", limits.u_min_nm), ("u_max", limits.u_max_nm)]
            .into_iter()
            .filter_map(|(name, v)| v.map(|v| (format!("{name} = {v} N m"), vec![v; traj.len()])))
            .collect();
    for (label, v) in &limit_lines {
        torque.push(line(label, t, v, 4, true));
    }
    plot::save(
        out,
        "torque",
        &Figure {
            title: format!("{}: torques", scenario.name),
            y_label: "τ (N m)".to_string(),
            y_log10: false,
            series: torque,
        },
    )?;
    constraint_figures(out, scenario, traj)?;
    if scenario.ism.is_some() {
        plot::save(
            out,
            "sliding_variable",
            &Figure {
                title: format!("{}: integral sliding variable", scenario.name),
                y_label: "s (integral sliding variable)".to_string(),
                y_log10: false,
                series: vec![line("s", t, &traj.s, 0, false)],
            },
        )?;
    }
    Ok(())
}

/// Per `[[ampc.constraint]]` `i`: `constraint_<i>_<output>`, the plant's output with the
/// bounds drawn.
fn constraint_figures(
    out: &OutputDir,
    scenario: &Scenario,
    traj: &Trajectory,
) -> Result<(), ReportError> {
    for (i, c) in scenario.ampc.output_constraints.iter().enumerate() {
        let Some(z) = constrained_output(traj, &scenario.plant, c) else {
            continue;
        };
        let bounds: Vec<(String, Vec<f64>)> = [("min", c.min), ("max", c.max)]
            .into_iter()
            .filter_map(|(name, v)| v.map(|v| (format!("{name} = {v}"), vec![v; traj.len()])))
            .collect();
        let mut series = vec![line(&c.output.to_string(), &traj.t, &z, 0, false)];
        for (label, v) in &bounds {
            series.push(line(label, &traj.t, v, 1, true));
        }
        let kind = if c.soft { "soft" } else { "hard" };
        plot::save(
            out,
            &format!("constraint_{i}_{}", c.output),
            &Figure {
                title: format!(
                    "{}: ampc.constraint[{i}], {} ({kind})",
                    scenario.name,
                    c.describe()
                ),
                y_label: format!("{} ({})", c.output, c.output.unit()),
                y_log10: false,
                series,
            },
        )?;
    }
    Ok(())
}
