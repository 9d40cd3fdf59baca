//! A single run of a scenario with what `metrics.json` reports of it.

use serde::Serialize;

use crate::control::GainCheck;
use crate::metrics::{
    AdaptationMetrics, Metrics, MoveMetrics, active_fraction, adaptation_metrics,
    constraint_violation, later_moves, max_abs_deviation,
};
use crate::scenario::{RunError, Scenario};
use crate::sim::Trajectory;

/// `metrics.json` of `flexlink run`.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The scenario's name.
    pub scenario: String,
    /// The run's metrics.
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
    /// Each adapted key's estimate (`[estimator] adapt`), against the truth when known.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub adaptation: Vec<AdaptationMetrics>,
    /// Each later move of `[reference] steps` (the metrics above are the first move's).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub moves: Vec<MoveMetrics>,
}

impl RunReport {
    /// `nominal` is the nominal twin's run, if it was made; the gain check uses `F g`
    /// along it (or along the run itself).
    pub fn new(scenario: &Scenario, traj: &Trajectory, nominal: Option<&Trajectory>) -> Self {
        let metrics = scenario.metrics_of(traj);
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
            adaptation: adaptation_metrics(traj, |key| scenario.true_value_over(key, &traj.t)),
            moves: later_moves(traj, &scenario.reference_steps),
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
    run_scenario_keeping_failures(scenario, compare_nominal, progress).map_err(|f| f.error)
}

/// Largest tip deflection, relative to the link's length, inside which the model's
/// small-deflection assumption holds: the assumed modes are linear beam theory (small
/// slopes, no foreshortening); at `|w(L)| / L = 0.1` the tip's chord angle and its
/// tangent already differ by 0.3 %, and the neglected geometric terms grow with its
/// square.
pub const SMALL_DEFLECTION_RATIO: f64 = 0.1;

/// A run that failed: why, and the closed loop up to the failure.
#[derive(Debug)]
pub struct RunFailure {
    /// Why it stopped.
    pub error: RunError,
    /// Every sample up to the failure (empty if it failed before the first).
    pub partial: Box<Trajectory>,
}

/// [`run_scenario`], keeping the samples of a run that fails (for a failed run's
/// report: `flexlink run` writes them).
pub fn run_scenario_keeping_failures(
    scenario: &Scenario,
    compare_nominal: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<RunOutcome, RunFailure> {
    let mut trajectory = Trajectory::default();
    if let Err(error) = scenario.run_into(progress, &mut trajectory) {
        return Err(RunFailure {
            error,
            partial: Box::new(trajectory),
        });
    }
    let nominal = match compare_nominal {
        true => Some(
            scenario
                .nominal()
                .run(progress)
                .map_err(|error| RunFailure {
                    error,
                    partial: Box::default(),
                })?,
        ),
        false => None,
    };
    let report = RunReport::new(scenario, &trajectory, nominal.as_ref());
    Ok(RunOutcome {
        trajectory,
        nominal,
        report,
    })
}

/// What a run shows that the scenario's model does not cover, in words: the scenario's
/// own warnings, and a tip deflection beyond [`SMALL_DEFLECTION_RATIO`] of the length.
pub fn warnings(scenario: &Scenario, traj: &Trajectory) -> Vec<String> {
    let mut out = scenario.warnings();
    let length = scenario.plant.coefficients().payload.lever_m;
    let limit = SMALL_DEFLECTION_RATIO * length;
    let first_past = traj.tip_deflection.iter().position(|w| w.abs() > limit);
    if let Some(k) = first_past {
        let peak = traj.tip_deflection[k..]
            .iter()
            .fold(0.0f64, |m, w| m.max(w.abs()));
        out.push(format!(
            "the tip deflection reaches {peak:.3} m, {:.0} % of the link's {length} m length \
             (first past {:.0} % at t = {:.3} s): beyond the small deflections the \
             assumed-modes model is valid for, its results are not the arm's",
            100.0 * peak / length,
            100.0 * SMALL_DEFLECTION_RATIO,
            traj.t[k]
        ));
    }
    out
}
