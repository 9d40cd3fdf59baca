//! Studies: the draws of a Monte Carlo study as the rows of `montecarlo.csv`, so that
//! shards run anywhere (a Dask worker) concatenate into the local table.

use flexlink::sweep::{RandomAxis, monte_carlo_shard};
use pyo3::prelude::*;

use crate::errors::invalid;

/// `montecarlo.csv` of draws `start..stop` of a study of `samples` draws with `seed`,
/// each axis `(key, lo, hi)` drawn uniformly; releases the GIL while it runs.
#[pyfunction]
#[allow(clippy::too_many_arguments)] // one argument per piece of the study
pub fn montecarlo_csv(
    py: Python<'_>,
    name: String,
    toml_text: String,
    vary: Vec<(String, f64, f64)>,
    samples: usize,
    seed: u64,
    start: usize,
    stop: usize,
) -> PyResult<String> {
    let axes: Vec<RandomAxis> = vary
        .into_iter()
        .map(|(key, lo, hi)| {
            // The same checks as `--vary KEY=LO..HI`.
            format!("{key}={lo:?}..{hi:?}").parse::<RandomAxis>()
        })
        .collect::<Result<_, _>>()
        .map_err(invalid)?;
    let scenarios = [(name, toml_text)];
    let points = py
        .detach(|| monte_carlo_shard(&scenarios, &axes, samples, seed, start..stop, &|| {}))
        .map_err(invalid)?;
    let bytes = flexlink::sweep::csv(&points).map_err(invalid)?;
    String::from_utf8(bytes).map_err(invalid)
}
