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
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::identify::{FitKey, lookup};
use crate::metrics::Metrics;
use crate::scenario::{
    MAX_SCENARIO_BYTES, Scenario, ScenarioError, read_scenario_text, read_text_file, set_dotted,
};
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
    /// A batch of runs handed to a runner (a cluster) did not come back.
    #[error("evaluating candidates: {0}")]
    Evaluation(String),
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
    /// The conditions it applies to, by built-in name, file name or label (every
    /// condition when empty).
    #[serde(default)]
    pub conditions: Vec<String>,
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
    /// The spec has no `[conditions]` table (then the nominal condition alone).
    #[serde(skip)]
    pub absent: bool,
}

impl Conditions {
    fn absent() -> Conditions {
        Conditions {
            absent: true,
            ..Conditions::default()
        }
    }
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
    /// Where candidates are judged; `nominal` alone without the table.
    #[serde(default = "Conditions::absent")]
    pub conditions: Conditions,
}

impl TuneSpec {
    /// Read a TUNE.toml and resolve it: the scenario (a path relative to the spec's
    /// folder, else to the working folder, or an inline table) and the condition files.
    pub fn read(path: &Path) -> Result<TuneSpec, TuneError> {
        let shown = path.display().to_string();
        let text = read_text_file(path, MAX_SCENARIO_BYTES)
            .map_err(|e| spec_error(&shown, format!("cannot read the tune spec: {e}")))?;
        Self::parse(&text, path.parent(), &shown)
    }

    /// A TUNE.toml's `text`, resolved: its paths relative to `folder` where a file is
    /// there, else to the working folder; `shown` names the text in errors.
    pub fn parse(text: &str, folder: Option<&Path>, shown: &str) -> Result<TuneSpec, TuneError> {
        let mut spec: TuneSpec =
            toml::from_str(text).map_err(|e| spec_error(shown, e.to_string().trim()))?;
        let beside = |p: &str| match folder.map(|f| f.join(p)) {
            Some(near) if near.exists() => near,
            _ => PathBuf::from(p),
        };
        let scenario_error = |source| TuneError::Scenario {
            condition: "none".into(),
            source,
        };
        let read = |p: &str| {
            let text = read_scenario_text(&beside(p)).map_err(scenario_error)?;
            Scenario::parse_table(&text).map_err(scenario_error)
        };
        let shape = || {
            spec_error(
                "scenario",
                "a path to a scenario file, a list of them (merged in order, as compare \
                 merges a controller over its base), or an inline [scenario] table",
            )
        };
        spec.scenario_table = match &spec.scenario {
            toml::Value::String(p) => read(p)?,
            toml::Value::Array(paths) if !paths.is_empty() && paths.len() <= MAX_CONDITIONS => {
                let mut t = toml::Table::new();
                for p in paths {
                    merge(&mut t, &read(p.as_str().ok_or_else(shape)?)?);
                }
                t
            }
            toml::Value::Table(t) => t.clone(),
            _ => return Err(shape()),
        };
        // The tuned scenario says so in its name, as an identified one does.
        let name = spec
            .scenario_table
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("scenario");
        let tuned = format!("{name} (tuned)");
        spec.scenario_table
            .insert("name".into(), toml::Value::String(tuned));
        for f in spec.conditions.files.clone() {
            let file = beside(&f);
            let text = read_scenario_text(&file).map_err(|source| TuneError::Scenario {
                condition: f.clone(),
                source,
            })?;
            let name = file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or(f);
            spec.conditions.file_texts.push((name, text));
        }
        Ok(spec)
    }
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
    /// Why not, when it is not: the first failed run, missing metric or violated
    /// constraint, with its condition.
    pub reason: Option<String>,
}

/// A candidate judged in detail: its metrics per condition.
#[derive(Debug, Clone)]
pub struct Judged {
    /// The summary.
    pub evaluation: Evaluation,
    /// Per condition (label), its metrics (`None` when the run failed).
    pub metrics: Vec<(String, Option<Metrics>)>,
}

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

/// The problem, resolved: parameters, conditions' tables, objective.
pub struct Problem {
    spec: TuneSpec,
    /// The scenario as given, for the keys' resolved values.
    scenario: Scenario,
    keys: Vec<FitKey>,
    integer: Vec<bool>,
    conditions: Vec<(String, toml::Table)>,
    /// Per constraint, per condition: whether it applies there.
    applies: Vec<Vec<bool>>,
}

impl Problem {
    /// The objective's unit: its metric's (`metrics::unit_of`, in the scenario's input
    /// unit), or each term's when a weighted sum mixes units. A penalty for a crossed
    /// constraint is added in the same unit (`docs/tune.md`).
    pub fn objective_unit(&self) -> String {
        let input = self.scenario.input_unit();
        let mut units: Vec<String> = self
            .spec
            .objective
            .iter()
            .map(|o| crate::metrics::unit_of(&o.metric, input).unwrap_or_else(|| "-".into()))
            .collect();
        units.dedup();
        match units.as_slice() {
            [one] => one.clone(),
            _ => format!("a weighted sum of {}", units.join(", ")),
        }
    }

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
        // Each condition's names a constraint may use: built-in or file name, label.
        let mut names: Vec<Vec<String>> = Vec::new();
        let none_given = spec.conditions.builtin.is_empty()
            && spec.conditions.file_texts.is_empty()
            && spec.conditions.montecarlo.is_none();
        if none_given && !spec.conditions.absent {
            return Err(spec_error(
                "conditions",
                "no condition to judge candidates under: give builtin, files or montecarlo \
                 (or leave [conditions] out for the nominal one)",
            ));
        }
        let builtin = if none_given {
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
            names.push(vec![name.clone(), file.clone(), entry.label.clone()]);
            conditions.push((entry.label.clone(), t));
        }
        for (file, text) in &spec.conditions.file_texts {
            let entry = Entry::parse(file, text)
                .map_err(|e| spec_error("conditions.files", e.to_string()))?;
            let mut t = spec.scenario_table.clone();
            merge(&mut t, entry.table());
            let stem = file.trim_end_matches(".toml").to_string();
            names.push(vec![stem, file.clone(), entry.label.clone()]);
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
                names.push(vec!["montecarlo".into(), format!("montecarlo #{d}")]);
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
        let mut applies = Vec::new();
        for (i, c) in spec.constraint.iter().enumerate() {
            for want in &c.conditions {
                if !names.iter().any(|n| n.contains(want)) {
                    return Err(spec_error(
                        format!("constraint[{i}].conditions"),
                        format!(
                            "`{want}` is none of the conditions ({})",
                            names
                                .iter()
                                .filter_map(|n| n.first().cloned())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
            applies.push(
                names
                    .iter()
                    .map(|n| c.conditions.is_empty() || c.conditions.iter().any(|w| n.contains(w)))
                    .collect(),
            );
        }
        Ok(Problem {
            spec,
            scenario,
            keys,
            integer,
            conditions,
            applies,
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

    /// The conditions' scenario tables at unit-cube point `u` (or why the parameters
    /// cannot be written into one).
    pub fn tables(&self, u: &[f64]) -> Vec<Result<toml::Table, String>> {
        let v = self.values(u);
        self.conditions
            .iter()
            .map(|(_, base)| self.table_with(base, &v))
            .collect()
    }

    /// Judge unit-cube point `u` from its conditions' metrics (`None`: the run failed).
    pub fn assess(&self, u: &[f64], runs: Vec<Run>, f0: f64) -> Judged {
        let v = self.values(u);
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        let labels = self.labels();
        let mut reason: Option<String> = None;
        let mut note = |why: String| {
            if reason.is_none() {
                reason = Some(why);
            }
        };
        for (label, r) in labels.iter().zip(&runs) {
            if let Err(e) = r {
                note(format!("{label}: the run failed: {e}"));
            }
        }
        let values: Vec<Option<serde_json::Value>> = runs
            .iter()
            .map(|m| m.as_ref().ok().and_then(|m| serde_json::to_value(m).ok()))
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
                .zip(&labels)
                .map(|(v, label)| {
                    metric(v, &o.metric).unwrap_or_else(|| {
                        if v.is_some() {
                            note(format!("{label}: no {} (never reached)", o.metric));
                        }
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
        for (c, applies) in self.spec.constraint.iter().zip(&self.applies) {
            for ((v, _), label) in values
                .iter()
                .zip(applies)
                .zip(&labels)
                .filter(|((_, a), _)| **a)
            {
                match metric(v, &c.metric) {
                    None => {
                        if v.is_some() {
                            note(format!("{label}: no {} (never reached)", c.metric));
                        }
                        failed = true
                    }
                    Some(x) => {
                        if let Some(max) = c.max.filter(|m| x > *m) {
                            violation += (x - max) / max.abs().max(1e-9);
                            note(format!("{label}: {} = {x:.6} > {max}", c.metric));
                        }
                        if let Some(min) = c.min.filter(|m| x < *m) {
                            violation += (min - x) / min.abs().max(1e-9);
                            note(format!("{label}: {} = {x:.6} < {min}", c.metric));
                        }
                    }
                }
            }
        }
        if outside > 0.0 {
            note("outside the parameters' ranges (clamped)".into());
        }
        if !failed && !objective.is_finite() {
            note(format!("the objective is {objective}"));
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
                reason: if feasible { None } else { reason },
            },
            metrics: labels
                .into_iter()
                .zip(runs.into_iter().map(Result::ok))
                .collect(),
        }
    }

    /// Judge unit-cube point `u`: run every condition, here, one after the other.
    pub fn judge(&self, u: &[f64], f0: f64) -> Judged {
        let metrics = self
            .tables(u)
            .iter()
            .map(|t| t.as_ref().map_err(Clone::clone).and_then(run_condition))
            .collect();
        self.assess(u, metrics, f0)
    }

    /// The runs of the points `us`' conditions, with one call of `runner` for all.
    fn runs_all(&self, us: &[Vec<f64>], runner: &Runner<'_>) -> Result<Vec<Vec<Run>>, TuneError> {
        let tables: Vec<Vec<Result<toml::Table, String>>> =
            us.iter().map(|u| self.tables(u)).collect();
        let runnable: Vec<toml::Table> = tables.iter().flatten().flatten().cloned().collect();
        let results = runner(&runnable).map_err(TuneError::Evaluation)?;
        if results.len() != runnable.len() {
            return Err(TuneError::Evaluation(format!(
                "the runner returned {} results for {} runs",
                results.len(),
                runnable.len()
            )));
        }
        let mut results = results.into_iter();
        Ok(tables
            .into_iter()
            .map(|ts| {
                ts.into_iter()
                    .map(|t| t.and_then(|_| results.next().unwrap_or(Err("lost".into()))))
                    .collect()
            })
            .collect())
    }

    /// Judge the points `us` with one call of `runner` for all their conditions.
    fn judge_all(
        &self,
        us: &[Vec<f64>],
        f0: f64,
        runner: &Runner<'_>,
    ) -> Result<Vec<Judged>, TuneError> {
        Ok(us
            .iter()
            .zip(self.runs_all(us, runner)?)
            .map(|(u, runs)| self.assess(u, runs, f0))
            .collect())
    }
}

/// Run one condition's scenario table: its metrics, or why it is invalid or failed.
pub fn run_condition(table: &toml::Table) -> Run {
    let s = Scenario::from_table(table.clone()).map_err(|e| e.to_string())?;
    let traj = s.run(&mut |_| {}).map_err(|e| e.to_string())?;
    Ok(Metrics::of(&traj, s.reference.theta_rad))
}

/// One condition's run: its metrics, or why it produced none.
pub type Run = Result<Metrics, String>;

/// Runs a batch of condition tables somewhere (a cluster) and returns, in order, each
/// one's [`Run`], or why the batch could not run.
pub type Runner<'a> = dyn Fn(&[toml::Table]) -> Result<Vec<Run>, String> + Sync + 'a;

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

fn check_budget(budget: usize) -> Result<(), TuneError> {
    if budget == 0 || budget > MAX_BUDGET {
        return Err(spec_error("budget", format!("must be 1 to {MAX_BUDGET}")));
    }
    Ok(())
}

/// CMA-ES's default population for `d` parameters, `4 + floor(3 ln d)`.
fn population(d: usize) -> usize {
    4 + (3.0 * (d as f64).ln()).floor() as usize
}

/// The CMA-ES of a search: step 0.3 of the unit cube from `u0`.
fn search<F: cmaes::ObjectiveFunction>(
    u0: &[f64],
    budget: usize,
    seed: u64,
    f: F,
) -> Result<cmaes::CMAES<F>, TuneError> {
    cmaes::CMAESOptions::new(u0.to_vec(), 0.3)
        .population_size(population(u0.len()))
        .max_function_evals(budget)
        .seed(seed)
        .build(f)
        .map_err(|e| spec_error("cma-es", format!("{e:?}")))
}

/// The search's bookkeeping: the start, the penalty's scale, the history in a fixed
/// order and the best candidate so far.
struct Ledger {
    u0: Vec<f64>,
    f0: f64,
    start: Judged,
    best: Judged,
    /// The best's point in the unit cube.
    best_u: Vec<f64>,
    history: Vec<Evaluation>,
    /// The budget in whole generations of CMA-ES's default population (at least one):
    /// the evaluations never exceed the budget unless it is smaller than one generation.
    budget: usize,
}

impl Ledger {
    /// Judge the start from its conditions' metrics: once without the penalty (the raw
    /// objective sets the penalty's scale), once with it.
    fn new(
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
    fn absorb(&mut self, mut generation: Vec<(Vec<f64>, Judged)>) {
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
    fn nearby_points(&self) -> Vec<Vec<f64>> {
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

    fn finish(self, problem: &Problem, nearby: Vec<Judged>) -> Result<Tuned, TuneError> {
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

/// Search with CMA-ES for `budget` evaluations from `seed`, `tick` after each; a
/// generation's candidates run in parallel on the current rayon pool.
pub fn tune(
    problem: &Problem,
    budget: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuned, TuneError> {
    check_budget(budget)?;
    let u0 = problem.start()?;
    let start = problem
        .tables(&u0)
        .into_iter()
        .map(|t| t.and_then(|t| run_condition(&t)))
        .collect();
    let mut ledger = Ledger::new(problem, u0, start, budget)?;
    let f0 = ledger.f0;
    let generation = Mutex::new(Vec::new());
    let objective = |x: &cmaes::DVector<f64>| {
        let u = x.as_slice().to_vec();
        let j = problem.judge(&u, f0);
        tick();
        let f = j.evaluation.objective;
        if let Ok(mut g) = generation.lock() {
            g.push((u, j));
        }
        f
    };
    let mut cma = search(&ledger.u0, ledger.budget, seed, objective)?;
    // A generation judges at least one point, so `budget` generations are the most a
    // search can take even if the ledger stopped growing.
    for _ in 0..ledger.budget {
        let done = cma.next_parallel();
        let judged = generation
            .lock()
            .map(|mut g| std::mem::take(&mut *g))
            .unwrap_or_default();
        ledger.absorb(judged);
        if done.is_some() || ledger.history.len() >= ledger.budget {
            break;
        }
    }
    use rayon::prelude::*;
    let nearby = ledger
        .nearby_points()
        .par_iter()
        .map(|u| problem.judge(u, f0))
        .collect();
    ledger.finish(problem, nearby)
}

/// [`tune`], with every generation's runs handed to `runner` in one batch (a cluster's
/// map): the same search, history and best as [`tune`] for the same seed.
///
/// The `cmaes` crate asks for one point at a time, so a generation's points are found
/// ahead by a probe — a second CMA-ES from the same seed replayed through the objective
/// values already known — and the true search then reads them from a cache. The
/// replay costs the driver `O(generations^2)` CMA-ES updates (microseconds each).
pub fn tune_batched(
    problem: &Problem,
    budget: usize,
    seed: u64,
    runner: &Runner<'_>,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuned, TuneError> {
    use std::cell::RefCell;
    use std::collections::HashMap;
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
    check_budget(budget)?;
    let u0 = problem.start()?;
    let start = problem
        .runs_all(std::slice::from_ref(&u0), runner)?
        .pop()
        .unwrap_or_default();
    let mut ledger = Ledger::new(problem, u0, start, budget)?;
    let cache: RefCell<HashMap<Vec<u64>, f64>> = RefCell::new(HashMap::new());
    let mut cma = search(
        &ledger.u0,
        ledger.budget,
        seed,
        |x: &cmaes::DVector<f64>| {
            cache
                .borrow()
                .get(&bits(x.as_slice()))
                .copied()
                .unwrap_or(f64::NAN)
        },
    )?;
    // At most `budget` generations, as in `tune`.
    for generation in 0..ledger.budget {
        let points: RefCell<Vec<Vec<f64>>> = RefCell::new(Vec::new());
        {
            let mut probe = search(
                &ledger.u0,
                ledger.budget,
                seed,
                |x: &cmaes::DVector<f64>| match cache.borrow().get(&bits(x.as_slice())) {
                    Some(f) => *f,
                    None => {
                        points.borrow_mut().push(x.as_slice().to_vec());
                        0.0
                    }
                },
            )?;
            for _ in 0..=generation {
                let _ = probe.next();
            }
        }
        let points = points.into_inner();
        let judged = problem.judge_all(&points, ledger.f0, runner)?;
        for (u, j) in points.iter().zip(&judged) {
            cache.borrow_mut().insert(bits(u), j.evaluation.objective);
            tick();
        }
        let done = cma.next();
        ledger.absorb(points.into_iter().zip(judged).collect());
        if done.is_some() || ledger.history.len() >= ledger.budget {
            break;
        }
    }
    let nearby = problem.judge_all(&ledger.nearby_points(), ledger.f0, runner)?;
    ledger.finish(problem, nearby)
}
