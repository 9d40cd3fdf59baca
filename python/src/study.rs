//! Studies: the draws of a Monte Carlo study as the rows of `montecarlo.csv`, so that
//! shards run anywhere (a Dask worker) concatenate into the local table; the baseline
//! comparison as the rows of `compare.csv`.

use flexlink::studies::compare::Entry;
use flexlink::studies::sweep::{MAX_AXIS_VALUES, RandomAxis, SweepAxis, monte_carlo_shard};
use pyo3::prelude::*;

use crate::errors::invalid;
use crate::interruptible::interruptible;
use crate::scenario::{toml_source, toml_value};

/// `compare.csv` of `flexlink compare`: the built-in controllers and conditions (unless
/// `only` and some are given) followed by the given ones (paths or TOML text); releases
/// the GIL while the matrix runs.
#[pyfunction]
#[pyo3(signature = (controllers, conditions, only))]
pub fn compare_csv(
    py: Python<'_>,
    controllers: Vec<Bound<'_, PyAny>>,
    conditions: Vec<Bound<'_, PyAny>>,
    only: bool,
) -> PyResult<String> {
    let entries = |given: &[Bound<'_, PyAny>], builtin: Vec<Entry>| -> PyResult<Vec<Entry>> {
        let given = given
            .iter()
            .map(|value| {
                let (name, text) = toml_source(value, "compare")?;
                Entry::parse(&name, &text).map_err(invalid)
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(flexlink::studies::compare::axis(builtin, given, only))
    };
    let (builtin_controllers, builtin_conditions) = flexlink::studies::compare::defaults();
    let controllers = entries(&controllers, builtin_controllers)?;
    let conditions = entries(&conditions, builtin_conditions)?;
    let comparison = interruptible(py, true, || {
        flexlink::studies::compare::run(
            flexlink::studies::compare::BASE,
            &controllers,
            &conditions,
            &|| {},
        )
    })?
    .map_err(invalid)?;
    let bytes = flexlink::studies::compare::csv(&comparison).map_err(invalid)?;
    String::from_utf8(bytes).map_err(invalid)
}

/// `(start, stop, montecarlo.csv)` of draws `start..stop` of a study of `samples` draws
/// with `seed`, each axis `KEY=RANGE` drawn uniformly; releases the GIL while it runs.
/// The range comes back with the rows so that a caller gathering shards from a cluster
/// can check that none was lost or reordered.
#[pyfunction]
#[allow(clippy::too_many_arguments)] // one argument per piece of the study
pub fn montecarlo_csv(
    py: Python<'_>,
    name: String,
    toml_text: String,
    vary: Vec<String>,
    samples: usize,
    seed: u64,
    start: usize,
    stop: usize,
) -> PyResult<(usize, usize, String)> {
    // `KEY=LO..HI` or `KEY=CENTER+-PCT%`: the same parser and checks as `--vary`.
    let axes: Vec<RandomAxis> = vary
        .iter()
        .map(|a| a.parse::<RandomAxis>())
        .collect::<Result<_, _>>()
        .map_err(invalid)?;
    let scenarios = [(name, toml_text)];
    let points = interruptible(py, true, || {
        monte_carlo_shard(&scenarios, &axes, samples, seed, start..stop, &|| {})
    })?
    .map_err(invalid)?;
    let bytes = flexlink::studies::sweep::csv(&points).map_err(invalid)?;
    let text = String::from_utf8(bytes).map_err(invalid)?;
    Ok((start, stop, text))
}

/// `sweep.csv` of `flexlink sweep`: every scenario `(name, text)` at every point of the
/// grid of `axes`, each `(key, values)` with values as Python scalars, or `(key, text)`
/// with the CLI's `V1,V2,...`; releases the GIL while the runs go.
#[pyfunction]
pub fn sweep_csv(
    py: Python<'_>,
    scenarios: Vec<(String, String)>,
    axes: Vec<(String, Bound<'_, PyAny>)>,
) -> PyResult<String> {
    let axes = axes
        .iter()
        .map(|(key, values)| {
            if let Ok(text) = values.extract::<String>() {
                return format!("{key}={text}")
                    .parse::<SweepAxis>()
                    .map_err(invalid);
            }
            let items: Vec<Bound<'_, PyAny>> = values.extract().map_err(|_| {
                invalid(format!(
                    "`set[{key:?}]` must be a list of values or a string `V1,V2,...`"
                ))
            })?;
            if items.len() > MAX_AXIS_VALUES {
                return Err(invalid(format!(
                    "`set[{key:?}]`: {} values, more than the limit {MAX_AXIS_VALUES}",
                    items.len()
                )));
            }
            let values = items
                .iter()
                .map(|v| toml_value(key, v))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(SweepAxis {
                key: key.clone(),
                values,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let points = interruptible(py, true, || {
        flexlink::studies::sweep::run(&scenarios, &axes, &|| {})
    })?
    .map_err(invalid)?;
    let bytes = flexlink::studies::sweep::csv(&points).map_err(invalid)?;
    String::from_utf8(bytes).map_err(invalid)
}
