//! Tuning to a specification (`flexlink tune`): CMA-ES (the `cmaes` crate) searches
//! numeric scenario keys — the AMPC's weights, the sliding-mode gains, a baseline's
//! gains — for the smallest weighted objective over a set of conditions, subject to
//! constraints every condition must meet.
//!
//! The search runs in the unit cube: parameter `i` is `lo + u (hi - lo)`, or
//! `lo (hi / lo)^u` with `scale = "log"`, rounded for an integer key. A candidate is
//! judged under every condition (the compare conditions, scenario fragments, Monte Carlo
//! draws of the plant with the controller's model held nominal). Constraints are handled
//! by a static penalty: `f + PENALTY (1 + |f_0|) v`, `v` the summed relative violation
//! (`(metric - max) / max(|max|, 1e-9)` where positive), `f_0` the starting point's
//! objective; a candidate outside the cube is clamped and pays the distance; a failed run
//! (divergence) or a missing metric (a settling time never reached) makes the candidate
//! infeasible at `FAILED`. A generation's candidates run in parallel (rayon); the result
//! depends on the seed only, not on the number of workers.

use std::collections::BTreeMap;
use std::sync::Mutex;

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::identify::{FitKey, lookup};
use crate::metrics::Metrics;
use crate::scenario::{Scenario, ScenarioError, set_dotted};
use crate::studies::compare::{CONDITIONS, Entry, merge};
use crate::studies::sweep::RandomAxis;

/// Largest budget of candidate evaluations.
pub const MAX_BUDGET: usize = 100_000;
/// Most conditions (files, built in and Monte Carlo draws together).
pub const MAX_CONDITIONS: usize = 256;
/// Most tuned parameters.
pub const MAX_PARAMS: usize = 32;
/// Weight of the constraint violation in the penalized objective.
pub const PENALTY: f64 = 1e3;
/// The objective of a candidate whose run failed or whose metric is missing.
pub const FAILED: f64 = 1e12;

/// Why a tuning cannot start.
#[derive(Debug, Error)]
pub enum TuneError {
    /// The spec is malformed or inconsistent.
    #[error("{field}: {reason}")]
    Spec {
        /// The TUNE.toml field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The scenario (or a condition applied to it) is invalid.
    #[error("scenario under condition `{condition}`: {source}")]
    Scenario {
        /// The condition.
        condition: String,
        /// Why.
        source: ScenarioError,
    },
}

fn spec_error(field: impl Into<String>, reason: impl Into<String>) -> TuneError {
    TuneError::Spec {
        field: field.into(),
        reason: reason.into(),
    }
}

/// How a parameter's range is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Uniformly.
    #[default]
    Linear,
    /// Uniformly in its logarithm (a weight over decades).
    Log,
}

/// A `[[param]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    /// A dotted scenario key, with an index into an array (`ampc.q_weights[1]`).
    pub key: String,
    /// `[lo, hi]`.
    pub range: [f64; 2],
    /// `linear` or `log`.
    #[serde(default)]
    pub scale: Scale,
}

/// How an objective term aggregates over the conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Over {
    /// The mean over the conditions.
    #[default]
    Mean,
    /// The worst (largest) one.
    Max,
}

/// An `[[objective]]` term: `weight * metric`, aggregated `over` the conditions.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// A key of `metrics.json`.
    pub metric: String,
    /// Its weight.
    #[serde(default = "one")]
    pub weight: f64,
    /// `mean` or `max`.
    #[serde(default)]
    pub over: Over,
}

fn one() -> f64 {
    1.0
}

/// A `[[constraint]]`: every condition's metric within `[min, max]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// A key of `metrics.json`.
    pub metric: String,
    /// Upper bound.
    pub max: Option<f64>,
    /// Lower bound.
    pub min: Option<f64>,
}

/// `[conditions] montecarlo`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// Plant keys and their ranges (`"0.13+-20%"` or `"0.1..0.2"`).
    pub vary: BTreeMap<String, String>,
    /// Draws.
    pub samples: usize,
    /// Seed of the draws.
    #[serde(default = "seed_one")]
    pub seed: u64,
}

fn seed_one() -> u64 {
    1
}

/// `[conditions]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Conditions {
    /// Built-in compare conditions by file name (`nominal`, `sine-disturbance`, ...).
    #[serde(default)]
    pub builtin: Vec<String>,
    /// Scenario fragments, as `compare --condition` takes them (their text).
    #[serde(skip)]
    pub file_texts: Vec<(String, String)>,
    /// Their paths as written (read by the caller, relative to TUNE.toml).
    #[serde(default)]
    pub files: Vec<String>,
    /// Monte Carlo draws of the plant.
    pub montecarlo: Option<MonteCarlo>,
}

/// A TUNE.toml.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// A scenario path (read by the caller into `scenario_table`) or an inline table.
    pub scenario: toml::Value,
    /// The scenario's table, resolved.
    #[serde(skip)]
    pub scenario_table: toml::Table,
    /// The parameters.
    pub param: Vec<Param>,
    /// The objective terms.
    pub objective: Vec<Objective>,
    /// The constraints.
    #[serde(default)]
    pub constraint: Vec<Constraint>,
    /// Where candidates are judged; `nominal` alone by default.
    #[serde(default)]
    pub conditions: Conditions,
}

/// One judged candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// Parameter values by key (in `[[param]]` order).
    pub params: Vec<(String, f64)>,
    /// The penalized objective.
    pub objective: f64,
    /// Whether every condition ran and met every constraint.
    pub feasible: bool,
}

/// A candidate judged in detail: its metrics per condition.
#[derive(Debug, Clone)]
pub struct Judged {
    /// The summary.
    pub evaluation: Evaluation,
    /// Per condition (label), its metrics (`None` when the run failed).
    pub metrics: Vec<(String, Option<Metrics>)>,
}

/// The tuning's outcome.
#[derive(Debug, Clone)]
pub struct Tuned {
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

/// The problem, resolved: parameters, conditions' tables, objective.
pub struct Problem {
    spec: TuneSpec,
    /// The scenario as given, for the keys' resolved values.
    scenario: Scenario,
    keys: Vec<FitKey>,
    integer: Vec<bool>,
    conditions: Vec<(String, toml::Table)>,
}

impl Problem {
    /// Check `spec` and resolve its conditions.
    pub fn new(spec: TuneSpec) -> Result<Problem, TuneError> {
        if spec.param.is_empty() || spec.param.len() > MAX_PARAMS {
            return Err(spec_error(
                "param",
                format!(
                    "give 1 to {MAX_PARAMS} [[param]] tables, got {}",
                    spec.param.len()
                ),
            ));
        }
        if spec.objective.is_empty() {
            return Err(spec_error("objective", "give at least one [[objective]]"));
        }
        let metric_names = metric_names();
        for (i, o) in spec.objective.iter().enumerate() {
            if !metric_names.contains(&o.metric) {
                return Err(spec_error(
                    format!("objective[{i}].metric"),
                    format!(
                        "`{}` is not a metric of metrics.json ({})",
                        o.metric,
                        metric_names.join(", ")
                    ),
                ));
            }
            if !o.weight.is_finite() {
                return Err(spec_error(
                    format!("objective[{i}].weight"),
                    "must be finite",
                ));
            }
        }
        for (i, c) in spec.constraint.iter().enumerate() {
            if !metric_names.contains(&c.metric) {
                return Err(spec_error(
                    format!("constraint[{i}].metric"),
                    format!("`{}` is not a metric of metrics.json", c.metric),
                ));
            }
            if c.max.is_none() && c.min.is_none() {
                return Err(spec_error(
                    format!("constraint[{i}]"),
                    "give max, min or both",
                ));
            }
        }
        let scenario = Scenario::from_table(spec.scenario_table.clone()).map_err(|source| {
            TuneError::Scenario {
                condition: "none".into(),
                source,
            }
        })?;
        let mut keys = Vec::new();
        let mut integer = Vec::new();
        for (i, p) in spec.param.iter().enumerate() {
            let field = format!("param[{i}]");
            let key = FitKey::parse(&p.key)
                .map_err(|e| spec_error(format!("{field}.key"), e.to_string()))?;
            let [lo, hi] = p.range;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(spec_error(
                    format!("{field}.range"),
                    format!("expected [lo, hi] with lo < hi, got [{lo}, {hi}]"),
                ));
            }
            if p.scale == Scale::Log && lo <= 0.0 {
                return Err(spec_error(
                    format!("{field}.range"),
                    "a log scale needs lo > 0",
                ));
            }
            let is_int = matches!(
                lookup(&spec.scenario_table, &key.path),
                Some(toml::Value::Integer(_))
            ) || integer_key(&key.path);
            integer.push(is_int);
            keys.push(key);
        }
        let mut conditions = Vec::new();
        let builtin = if spec.conditions.builtin.is_empty()
            && spec.conditions.file_texts.is_empty()
            && spec.conditions.montecarlo.is_none()
        {
            vec!["nominal".to_string()]
        } else {
            spec.conditions.builtin.clone()
        };
        for name in &builtin {
            let file = format!("{}.toml", name.trim_end_matches(".toml"));
            let (_, text) = CONDITIONS.iter().find(|(f, _)| *f == file).ok_or_else(|| {
                spec_error(
                    "conditions.builtin",
                    format!(
                        "`{name}` is not a built-in condition ({})",
                        CONDITIONS
                            .iter()
                            .map(|(f, _)| f.trim_end_matches(".toml"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
            let entry = Entry::parse(&file, text)
                .map_err(|e| spec_error("conditions.builtin", e.to_string()))?;
            let mut t = spec.scenario_table.clone();
            merge(&mut t, entry.table());
            conditions.push((entry.label.clone(), t));
        }
        for (file, text) in &spec.conditions.file_texts {
            let entry = Entry::parse(file, text)
                .map_err(|e| spec_error("conditions.files", e.to_string()))?;
            let mut t = spec.scenario_table.clone();
            merge(&mut t, entry.table());
            conditions.push((entry.label.clone(), t));
        }
        if let Some(mc) = &spec.conditions.montecarlo {
            if mc.samples == 0 || mc.samples > MAX_CONDITIONS {
                return Err(spec_error(
                    "conditions.montecarlo.samples",
                    format!("must be 1 to {MAX_CONDITIONS}"),
                ));
            }
            let axes = mc
                .vary
                .iter()
                .map(|(k, r)| format!("{k}={r}").parse::<RandomAxis>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| spec_error("conditions.montecarlo.vary", e))?;
            // The uncertainty is the plant's: the controller keeps the nominal model.
            let mut base = spec.scenario_table.clone();
            base.insert(
                "model".into(),
                toml::Value::Table(scenario.frozen_model_table(&spec.scenario_table)),
            );
            for d in 0..mc.samples {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(mc.seed);
                rng.set_stream(d as u64);
                let mut t = base.clone();
                for a in &axes {
                    set_dotted(
                        &mut t,
                        &a.key,
                        toml::Value::Float(a.at(rng.random::<f64>())),
                    )
                    .map_err(|e| spec_error("conditions.montecarlo.vary", e))?;
                }
                conditions.push((format!("montecarlo #{d}"), t));
            }
        }
        if conditions.len() > MAX_CONDITIONS {
            return Err(spec_error(
                "conditions",
                format!("{} conditions, at most {MAX_CONDITIONS}", conditions.len()),
            ));
        }
        for (label, t) in &conditions {
            Scenario::from_table(t.clone()).map_err(|source| TuneError::Scenario {
                condition: label.clone(),
                source,
            })?;
        }
        Ok(Problem {
            spec,
            scenario,
            keys,
            integer,
            conditions,
        })
    }

    /// The conditions' labels.
    pub fn labels(&self) -> Vec<String> {
        self.conditions.iter().map(|(l, _)| l.clone()).collect()
    }

    /// Condition `i`'s scenario at parameter values `v` (`None` if it is invalid).
    pub fn scenario_at(&self, i: usize, v: &[f64]) -> Option<Scenario> {
        let (_, base) = self.conditions.get(i)?;
        Scenario::from_table(self.table_with(base, v).ok()?).ok()
    }

    /// Number of conditions.
    pub fn n_conditions(&self) -> usize {
        self.conditions.len()
    }

    /// The spec.
    pub fn spec(&self) -> &TuneSpec {
        &self.spec
    }

    /// Parameter values at unit-cube point `u` (clamped into the cube).
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.spec
            .param
            .iter()
            .zip(u)
            .zip(&self.integer)
            .map(|((p, u), int)| {
                let u = u.clamp(0.0, 1.0);
                let [lo, hi] = p.range;
                let v = match p.scale {
                    Scale::Linear => lo + u * (hi - lo),
                    Scale::Log => lo * (hi / lo).powf(u),
                };
                if *int {
                    v.round().clamp(lo.ceil(), hi.floor())
                } else {
                    v
                }
            })
            .collect()
    }

    /// The unit-cube point of the scenario's own values (clamped into the ranges).
    pub fn start(&self) -> Result<Vec<f64>, TuneError> {
        self.keys
            .iter()
            .zip(&self.spec.param)
            .enumerate()
            .map(|(i, (k, p))| {
                let v = k
                    .start_value(&self.spec.scenario_table, &self.scenario)
                    .map_err(|e| spec_error(format!("param[{i}].key"), e.to_string()))?;
                let [lo, hi] = p.range;
                let v = v.clamp(lo, hi);
                Ok(match p.scale {
                    Scale::Linear => (v - lo) / (hi - lo),
                    Scale::Log => (v / lo).ln() / (hi / lo).ln(),
                })
            })
            .collect()
    }

    /// The scenario table with parameter values `v`.
    pub fn table_with(&self, base: &toml::Table, v: &[f64]) -> Result<toml::Table, String> {
        let mut t = base.clone();
        for ((k, v), int) in self.keys.iter().zip(v).zip(&self.integer) {
            if *int && k.index.is_none() {
                set_dotted(&mut t, &k.path, toml::Value::Integer(*v as i64))?;
            } else {
                k.write(&mut t, *v, &self.scenario)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(t)
    }

    /// Judge unit-cube point `u`: run every condition.
    pub fn judge(&self, u: &[f64], f0: f64) -> Judged {
        let v = self.values(u);
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        let metrics: Vec<(String, Option<Metrics>)> = self
            .conditions
            .iter()
            .map(|(label, base)| {
                let m = self
                    .table_with(base, &v)
                    .ok()
                    .and_then(|t| Scenario::from_table(t).ok())
                    .and_then(|s| {
                        let traj = s.run(&mut |_| {}).ok()?;
                        Some(Metrics::of(&traj, s.reference.theta_rad))
                    });
                (label.clone(), m)
            })
            .collect();
        let values: Vec<Option<serde_json::Value>> = metrics
            .iter()
            .map(|(_, m)| m.as_ref().and_then(|m| serde_json::to_value(m).ok()))
            .collect();
        let metric = |v: &Option<serde_json::Value>, name: &str| {
            v.as_ref()
                .and_then(|j| j.get(name))
                .and_then(|x| x.as_f64())
        };
        let mut failed = values.iter().any(Option::is_none);
        let mut objective = 0.0;
        for o in &self.spec.objective {
            let per: Vec<f64> = values
                .iter()
                .map(|v| {
                    metric(v, &o.metric).unwrap_or_else(|| {
                        failed = true;
                        f64::NAN
                    })
                })
                .collect();
            let agg = match o.over {
                Over::Mean => per.iter().sum::<f64>() / per.len() as f64,
                Over::Max => per.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            };
            objective += o.weight * agg;
        }
        let mut violation = outside;
        for c in &self.spec.constraint {
            for v in &values {
                match metric(v, &c.metric) {
                    None => failed = true,
                    Some(x) => {
                        if let Some(max) = c.max {
                            violation += ((x - max) / max.abs().max(1e-9)).max(0.0);
                        }
                        if let Some(min) = c.min {
                            violation += ((min - x) / min.abs().max(1e-9)).max(0.0);
                        }
                    }
                }
            }
        }
        let (objective, feasible) = if failed || !objective.is_finite() {
            (FAILED, false)
        } else {
            (
                objective + PENALTY * (1.0 + f0.abs()) * violation,
                violation == 0.0,
            )
        };
        Judged {
            evaluation: Evaluation {
                params: self.keys.iter().map(|k| k.name.clone()).zip(v).collect(),
                objective,
                feasible,
            },
            metrics,
        }
    }
}

fn integer_key(path: &str) -> bool {
    matches!(path, "ampc.np" | "ampc.nc" | "controller.delay_samples")
}

/// The names of `metrics.json`'s numeric keys (read off the metrics of a two-sample
/// run, so that the list is the struct's own).
pub fn metric_names() -> Vec<String> {
    let traj = crate::sim::Trajectory {
        n_states: 4,
        t: vec![0.0, 1e-3],
        states: vec![0.0; 8],
        u_nom: vec![0.0; 2],
        u_ism: vec![0.0; 2],
        u: vec![0.0; 2],
        disturbance: vec![0.0; 2],
        s: vec![0.0; 2],
        tip_deflection: vec![0.0; 2],
        energy: vec![0.0; 2],
        slack: vec![0.0; 2],
        constraint_active: vec![false; 2],
        ..crate::sim::Trajectory::default()
    };
    match serde_json::to_value(Metrics::of(&traj, 1.0)) {
        Ok(serde_json::Value::Object(o)) => o
            .iter()
            .filter(|(_, v)| v.is_number() || v.is_null())
            .map(|(k, _)| k.clone())
            .collect(),
        _ => Vec::new(),
    }
}

/// Search with CMA-ES for `budget` evaluations from `seed`, `tick` after each.
pub fn tune(
    problem: &Problem,
    budget: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuned, TuneError> {
    if budget == 0 || budget > MAX_BUDGET {
        return Err(spec_error("--budget", format!("must be 1 to {MAX_BUDGET}")));
    }
    let u0 = problem.start()?;
    // The start's objective without the penalty sets the penalty's scale.
    let raw = problem.judge(&u0, 0.0);
    let f0 = if raw.evaluation.objective < FAILED {
        raw.evaluation.objective
    } else {
        1.0
    };
    let start = problem.judge(&u0, f0);
    let history = Mutex::new(Vec::new());
    let objective = |x: &cmaes::DVector<f64>| {
        let j = problem.judge(x.as_slice(), f0);
        tick();
        let f = j.evaluation.objective;
        if let Ok(mut h) = history.lock() {
            h.push(j.evaluation);
        }
        f
    };
    // CMA-ES's default population, 4 + floor(3 ln d), and the budget in whole
    // generations of it (at least one): the evaluations never exceed the budget unless
    // it is smaller than one generation.
    let lambda = 4 + (3.0 * (u0.len() as f64).ln()).floor() as usize;
    let budget = (budget / lambda).max(1) * lambda;
    let mut cma = cmaes::CMAESOptions::new(u0.clone(), 0.3)
        .population_size(lambda)
        .max_function_evals(budget)
        .seed(seed)
        .build(objective)
        .map_err(|e| spec_error("cma-es", format!("{e:?}")))?;
    let mut ordered: Vec<Evaluation> = Vec::new();
    loop {
        let done = cma.next_parallel();
        // A generation's evaluations in a fixed order, whatever the threads did.
        let mut generation: Vec<Evaluation> = history
            .lock()
            .map(|mut h| std::mem::take(&mut *h))
            .unwrap_or_default();
        generation.sort_by(|a, b| {
            a.params
                .iter()
                .map(|p| p.1)
                .partial_cmp(b.params.iter().map(|p| p.1))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        ordered.extend(generation);
        if done.is_some() || ordered.len() >= budget {
            break;
        }
    }
    let best_u = cma
        .overall_best_individual()
        .map(|i| i.point.as_slice().to_vec())
        .unwrap_or_else(|| u0.clone());
    let mut best = problem.judge(&best_u, f0);
    if start.evaluation.objective <= best.evaluation.objective {
        best = start.clone();
    }
    let v: Vec<f64> = best.evaluation.params.iter().map(|p| p.1).collect();
    let table = problem
        .table_with(&problem.spec.scenario_table, &v)
        .map_err(|e| spec_error("param", e))?;
    Ok(Tuned {
        best,
        start,
        history: ordered,
        table,
        labels: problem.labels(),
    })
}
