//! The search's bookkeeping and its outcome: the start, the history in a fixed order, the
//! best so far, and the best re-judged beside itself.

use super::error::{TuneError, spec_error};
use super::judge::{Evaluation, FAILED, Judged, Run};
use super::problem::Problem;

/// How many points beside the best a search judges after it ends.
pub const NEARBY_POINTS: usize = 4;

/// How far (in the unit cube, per coordinate and per point) those points lie from the
/// best: parameters a part in a billion or so away, which a smooth metric cannot tell
/// apart; friction, quantization and sliding modes can.
pub const NEARBY_STEP: f64 = 1e-9;

/// The best re-judged at [`NEARBY_POINTS`] points a few [`NEARBY_STEP`]s away: whether its
/// feasibility and objective belong to the parameters, or to one lucky run (a metric
/// that scatters between runs whose parameters differ in their last digits).
#[derive(Debug, Clone, PartialEq)]
pub struct Nearby {
    /// Points judged.
    pub points: usize,
    /// Of them, feasible.
    pub feasible: usize,
    /// Their smallest penalized objective.
    pub objective_min: f64,
    /// Their largest.
    pub objective_max: f64,
    /// Why the infeasible ones are.
    pub reasons: Vec<String>,
}

/// The tuning's outcome.
#[derive(Debug, Clone)]
pub struct Tuned {
    /// The best re-judged at points beside it.
    pub nearby: Nearby,
    /// The best candidate found.
    pub best: Judged,
    /// The starting point (the scenario's own values, clamped into the ranges).
    pub start: Judged,
    /// Every evaluation, generation by generation (sorted within one).
    pub history: Vec<Evaluation>,
    /// The scenario with the best parameters.
    pub table: toml::Table,
    /// The conditions' scenarios at the best and the start, for figures.
    pub labels: Vec<String>,
}

/// The search's bookkeeping: the start, the penalty's scale, the history in a fixed
/// order and the best candidate so far.
pub(super) struct Ledger {
    pub(super) u0: Vec<f64>,
    pub(super) f0: f64,
    pub(super) start: Judged,
    pub(super) best: Judged,
    /// The best's point in the unit cube.
    pub(super) best_u: Vec<f64>,
    pub(super) history: Vec<Evaluation>,
    /// The budget in whole generations of CMA-ES's default population (at least one):
    /// the evaluations never exceed the budget unless it is smaller than one generation.
    pub(super) budget: usize,
}

impl Ledger {
    /// Judge the start from its conditions' metrics: once without the penalty (the raw
    /// objective sets the penalty's scale), once with it.
    pub(super) fn new(
        problem: &Problem,
        u0: Vec<f64>,
        runs: Vec<Run>,
        budget: usize,
    ) -> Result<Ledger, TuneError> {
        let raw = problem.assess(&u0, runs.clone(), 0.0);
        let f0 = if raw.evaluation.objective < FAILED {
            raw.evaluation.objective
        } else {
            1.0
        };
        let start = problem.assess(&u0, runs, f0);
        let lambda = population(u0.len());
        Ok(Ledger {
            best_u: u0.clone(),
            u0,
            f0,
            best: start.clone(),
            start,
            history: Vec::new(),
            budget: (budget / lambda).max(1) * lambda,
        })
    }

    /// Take a generation's judged points, in the order of their points (whatever order
    /// threads or a cluster finished them in); the best is the first lowest objective,
    /// the start winning ties.
    pub(super) fn absorb(&mut self, mut generation: Vec<(Vec<f64>, Judged)>) {
        generation.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        for (u, j) in generation {
            if j.evaluation.objective < self.best.evaluation.objective {
                self.best = j.clone();
                self.best_u = u;
            }
            self.history.push(j.evaluation);
        }
    }

    /// The points [`NEARBY_POINTS`] beside the best, each coordinate moved by `k`
    /// [`NEARBY_STEP`] in the unit cube (inward at its upper edge).
    pub(super) fn nearby_points(&self) -> Vec<Vec<f64>> {
        (1..=NEARBY_POINTS)
            .map(|k| {
                self.best_u
                    .iter()
                    .map(|u| {
                        let d = k as f64 * NEARBY_STEP;
                        if u + d <= 1.0 { u + d } else { u - d }
                    })
                    .collect()
            })
            .collect()
    }

    pub(super) fn finish(self, problem: &Problem, nearby: Vec<Judged>) -> Result<Tuned, TuneError> {
        let v: Vec<f64> = self.best.evaluation.params.iter().map(|p| p.1).collect();
        let table = problem
            .table_with(&problem.spec.scenario_table, &v)
            .map_err(|e| spec_error("param", e))?;
        let objectives = nearby.iter().map(|j| j.evaluation.objective);
        Ok(Tuned {
            nearby: Nearby {
                points: nearby.len(),
                feasible: nearby.iter().filter(|j| j.evaluation.feasible).count(),
                objective_min: objectives.clone().fold(f64::INFINITY, f64::min),
                objective_max: objectives.fold(f64::NEG_INFINITY, f64::max),
                reasons: nearby
                    .iter()
                    .filter_map(|j| j.evaluation.reason.clone())
                    .collect(),
            },
            best: self.best,
            start: self.start,
            history: self.history,
            table,
            labels: problem.labels(),
        })
    }
}

/// CMA-ES's default population for `d` parameters, `4 + floor(3 ln d)`.
pub(super) fn population(d: usize) -> usize {
    4 + (3.0 * (d as f64).ln()).floor() as usize
}
