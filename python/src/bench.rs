//! Timing of the controller step inside Rust, for the binding's overhead bench
//! (`python/bench/step_overhead.py`): the same stack and states as `Controller.step`.

use std::time::Instant;

use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

use crate::errors::invalid;
use crate::scenario::PyScenario;

/// Wall time (ns) of each `control(t_k, x_k)` of a fresh controller stack of `scenario`
/// along the rows `x_k` of `states` (plant state order), measured in Rust.
#[pyfunction]
pub fn time_steps_ns(
    scenario: &PyScenario,
    states: PyReadonlyArray2<'_, f64>,
) -> PyResult<Vec<f64>> {
    let s = &scenario.inner;
    let mut controller = s.controller().map_err(invalid)?;
    let view = states.as_array();
    let mut x = vec![0.0; view.ncols()];
    let mut times = Vec::with_capacity(view.nrows());
    for (k, row) in view.rows().into_iter().enumerate() {
        x.iter_mut().zip(row).for_each(|(a, b)| *a = *b);
        let t0 = Instant::now();
        let command = controller.control(k as f64 * s.settings.step_s, std::hint::black_box(&x));
        times.push(t0.elapsed().as_nanos() as f64);
        std::hint::black_box(command.map_err(invalid)?);
    }
    Ok(times)
}
