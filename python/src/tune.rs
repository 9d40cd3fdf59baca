//! `flexlink.tune`: the search of `flexlink tune`, run here on all cores or, with a
//! runner (the Python side's Dask client), one batch of runs per generation elsewhere;
//! `tune_run` is what a cluster's worker runs for one condition of one candidate.

use std::sync::Mutex;

use flexlink::metrics::Metrics;
use flexlink::tune::{Judged, Problem, Run, TuneSpec, run_condition, tune, tune_batched};
use pyo3::prelude::*;

use crate::errors::{invalid, tune_error};
use crate::interruptible::interruptible;
use crate::scenario::toml_source;

/// One evaluation: `(params, objective, feasible, reason)`.
type PyEvaluation = (Vec<(String, f64)>, f64, bool, Option<String>);

/// A judged candidate as `(params [(key, value)], objective, feasible, metrics
/// [(condition, metrics.json text or None)])`.
type PyJudged = (Vec<(String, f64)>, f64, bool, Vec<(String, Option<String>)>);

fn judged(j: &Judged) -> PyJudged {
    let e = &j.evaluation;
    let metrics = j
        .metrics
        .iter()
        .map(|(label, m)| {
            (
                label.clone(),
                m.as_ref().and_then(|m| serde_json::to_string(m).ok()),
            )
        })
        .collect();
    (e.params.clone(), e.objective, e.feasible, metrics)
}

/// Run one condition's scenario (TOML text): `(metrics as TOML text (exact floats),
/// None)`, or `(None, why)` when the scenario is invalid or the run fails.
#[pyfunction]
pub fn tune_run(py: Python<'_>, scenario_text: &str) -> (Option<String>, Option<String>) {
    let run = toml::from_str::<toml::Table>(scenario_text)
        .map_err(|e| e.to_string())
        .and_then(|t| py.detach(|| run_condition(&t)))
        .and_then(|m| toml::to_string(&m).map_err(|e| e.to_string()));
    match run {
        Ok(m) => (Some(m), None),
        Err(e) => (None, Some(e)),
    }
}

/// `flexlink tune` on a spec (a path or TOML text): `(tuned scenario TOML, best, start,
/// history, nearby)`, nearby = `(points, feasible, objective_min, objective_max,
/// reasons)`. With `run_batch`, every generation's runs go to it as a list of scenario
/// texts, and it returns their `tune_run` results in order.
#[pyfunction]
#[pyo3(signature = (spec, budget, seed, run_batch=None))]
pub fn tune_spec(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    budget: usize,
    seed: u64,
    run_batch: Option<Py<PyAny>>,
) -> PyResult<(String, PyJudged, PyJudged, Vec<PyEvaluation>, PyNearby)> {
    let (name, text) = toml_source(spec, "tune")?;
    let folder = std::path::Path::new(&name)
        .parent()
        .filter(|_| name != "<text>");
    let spec = TuneSpec::parse(&text, folder, &name).map_err(invalid)?;
    let problem = Problem::new(spec).map_err(tune_error)?;
    let tuned = match run_batch {
        None => interruptible(py, true, || tune(&problem, budget, seed, &|| {}))?,
        Some(run_batch) => {
            // The callback's own exception (KeyboardInterrupt, a cluster's error) is
            // raised as it is.
            let raised: Mutex<Option<PyErr>> = Mutex::new(None);
            let runner = |tables: &[toml::Table]| -> Result<Vec<Run>, String> {
                let texts = tables
                    .iter()
                    .map(toml::to_string)
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| e.to_string())?;
                let out: Vec<(Option<String>, Option<String>)> = Python::attach(|py| {
                    run_batch
                        .call1(py, (texts,))
                        .and_then(|o| o.extract(py))
                        .map_err(|e| {
                            let shown = e.to_string();
                            if let Ok(mut r) = raised.lock() {
                                *r = Some(e);
                            }
                            shown
                        })
                })?;
                out.into_iter()
                    .map(|run| match run {
                        (Some(t), None) => toml::from_str::<Metrics>(&t)
                            .map(Ok)
                            .map_err(|e| format!("a run's metrics came back unreadable: {e}")),
                        (None, Some(why)) => Ok(Err(why)),
                        _ => Err("a run came back with neither metrics nor a reason".into()),
                    })
                    .collect()
            };
            let result = py.detach(|| tune_batched(&problem, budget, seed, &runner, &|| {}));
            if let Some(e) = raised.lock().ok().and_then(|mut r| r.take()) {
                return Err(e);
            }
            result
        }
    }
    .map_err(tune_error)?;
    let table = toml::to_string(&tuned.table).map_err(invalid)?;
    let history = tuned
        .history
        .iter()
        .map(|e| (e.params.clone(), e.objective, e.feasible, e.reason.clone()))
        .collect();
    let n = &tuned.nearby;
    let nearby = (
        n.points,
        n.feasible,
        n.objective_min,
        n.objective_max,
        n.reasons.clone(),
    );
    Ok((
        table,
        judged(&tuned.best),
        judged(&tuned.start),
        history,
        nearby,
    ))
}

/// The best re-judged beside it: points, feasible, objective min and max, reasons.
type PyNearby = (usize, usize, f64, f64, Vec<String>);
