//! A candidate judged: its conditions' metrics aggregated into the objective, its
//! constraints' violation into a static penalty, its feasibility and why not.

use serde::Serialize;

use super::spec::Over;
use super::{Problem, TuneError};
use crate::metrics::{Metric, Metrics};
use crate::scenario::Scenario;

/// Weight of the constraint violation in the penalized objective.
pub const PENALTY: f64 = 1e3;
/// The objective of a candidate whose run failed or whose metric is missing.
pub const FAILED: f64 = 1e12;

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

impl Problem {
    /// Judge unit-cube point `u` from its conditions' metrics (`None`: the run failed).
    pub fn assess(&self, u: &[f64], runs: Vec<Run>, f0: f64) -> Judged {
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        let labels = self.labels();
        let mut tally = Tally::default();
        for (label, r) in labels.iter().zip(&runs) {
            if let Err(e) = r {
                tally.note(format!("{label}: the run failed: {e}"));
            }
        }
        let metrics: Vec<Option<Metrics>> = runs.iter().map(|r| r.as_ref().ok().copied()).collect();
        tally.failed = metrics.iter().any(Option::is_none);
        let objective = self.objective(&metrics, &labels, &mut tally);
        tally.violation = outside;
        self.constraints(&metrics, &labels, &mut tally);
        if outside > 0.0 {
            tally.note("outside the parameters' ranges (clamped)".into());
        }
        if !tally.failed && !objective.is_finite() {
            tally.note(format!("the objective is {objective}"));
        }
        let (objective, feasible) = if tally.failed || !objective.is_finite() {
            (FAILED, false)
        } else {
            (
                objective + PENALTY * (1.0 + f0.abs()) * tally.violation,
                tally.violation == 0.0,
            )
        };
        Judged {
            evaluation: Evaluation {
                params: self
                    .keys
                    .iter()
                    .map(|k| k.name.clone())
                    .zip(self.values(u))
                    .collect(),
                objective,
                feasible,
                reason: if feasible { None } else { tally.reason },
            },
            metrics: labels.into_iter().zip(metrics).collect(),
        }
    }

    /// The weighted objective terms, each aggregated over the conditions.
    fn objective(&self, metrics: &[Option<Metrics>], labels: &[String], tally: &mut Tally) -> f64 {
        let mut objective = 0.0;
        for o in &self.spec.objective {
            let per: Vec<f64> = metrics
                .iter()
                .zip(labels)
                .map(|(m, label)| tally.read(m, &o.metric, label).unwrap_or(f64::NAN))
                .collect();
            let agg = match o.over {
                Over::Mean => per.iter().sum::<f64>() / per.len() as f64,
                Over::Max => per.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            };
            objective += o.weight * agg;
        }
        objective
    }

    /// Every constraint at every condition it applies to, its relative violation summed.
    fn constraints(&self, metrics: &[Option<Metrics>], labels: &[String], tally: &mut Tally) {
        for (c, applies) in self.spec.constraint.iter().zip(&self.applies) {
            for ((m, _), label) in metrics
                .iter()
                .zip(applies)
                .zip(labels)
                .filter(|((_, a), _)| **a)
            {
                let Some(x) = tally.read(m, &c.metric, label) else {
                    continue;
                };
                if let Some(max) = c.max.filter(|m| x > *m) {
                    tally.violation += (x - max) / max.abs().max(1e-9);
                    tally.note(format!("{label}: {} = {x:.6} > {max}", c.metric));
                }
                if let Some(min) = c.min.filter(|m| x < *m) {
                    tally.violation += (min - x) / min.abs().max(1e-9);
                    tally.note(format!("{label}: {} = {x:.6} < {min}", c.metric));
                }
            }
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
    pub(super) fn runs_all(
        &self,
        us: &[Vec<f64>],
        runner: &Runner<'_>,
    ) -> Result<Vec<Vec<Run>>, TuneError> {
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
    pub(super) fn judge_all(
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
    Ok(s.metrics_of(&traj))
}

/// One condition's run: its metrics, or why it produced none.
pub type Run = Result<Metrics, String>;

/// Runs a batch of condition tables somewhere (a cluster) and returns, in order, each
/// one's [`Run`], or why the batch could not run.
pub type Runner<'a> = dyn Fn(&[toml::Table]) -> Result<Vec<Run>, String> + Sync + 'a;

/// What judging a point found so far: whether a run or a metric failed, the summed
/// violation, and the first reason it is not feasible.
#[derive(Default)]
struct Tally {
    failed: bool,
    violation: f64,
    reason: Option<String>,
}

impl Tally {
    fn note(&mut self, why: String) {
        if self.reason.is_none() {
            self.reason = Some(why);
        }
    }

    /// Metric `key` of one condition's run; a missing one (never reached) fails the point,
    /// as does one that is not finite (`metrics.json` writes it as null).
    fn read(&mut self, m: &Option<Metrics>, key: &str, label: &str) -> Option<f64> {
        let value = m
            .as_ref()
            .and_then(|m| Metric::named(key)?.of(m))
            .filter(|v| v.is_finite());
        if value.is_none() {
            if m.is_some() {
                self.note(format!("{label}: no {key} (never reached)"));
            }
            self.failed = true;
        }
        value
    }
}
