//! `flexlink.RunResult`: a finished run as numpy arrays and the `metrics.json` dict.

use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;
use flexlink::sim::{Column, closed_loop_columns, state_columns};
use flexlink::studies::run::RunOutcome;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyAttributeError, PyImportError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid;

/// A finished run. Arrays are float64, one entry per sample `t_k = k step_s`.
#[pyclass(name = "RunResult", module = "flexlink", frozen)]
pub struct PyRunResult {
    trajectory: Trajectory,
    nominal: Option<Trajectory>,
    /// `metrics.json`, as the CLI writes it.
    metrics_json: String,
    /// `(name, state index)` in the order of `trajectory.csv`.
    columns: Vec<(String, usize)>,
    /// Every column of `trajectory.csv`, with its unit and meaning.
    table: Vec<Column>,
    /// The same of the nominal twin's run, if it was made.
    nominal_table: Option<Vec<Column>>,
}

impl PyRunResult {
    pub fn new(scenario: &Scenario, outcome: RunOutcome) -> PyResult<Self> {
        Ok(PyRunResult {
            metrics_json: serde_json::to_string(&outcome.report).map_err(invalid)?,
            table: closed_loop_columns(&outcome.trajectory, &scenario.plant),
            nominal_table: outcome
                .nominal
                .as_ref()
                .map(|n| closed_loop_columns(n, &scenario.nominal().plant)),
            trajectory: outcome.trajectory,
            nominal: outcome.nominal,
            columns: state_columns(&scenario.plant),
        })
    }

    fn state_column(&self, i: usize) -> Vec<f64> {
        self.trajectory.component(i).collect()
    }
}

fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

#[pymethods]
impl PyRunResult {
    /// Time (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.t)
    }

    /// Hub angle (rad).
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.state_column(0))
    }

    /// The first modal coordinate.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.state_column(1))
    }

    /// Applied torque `u_nom + u_ism` (N m).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.u)
    }

    /// Nominal (AMPC) torque (N m).
    #[getter]
    fn u_nom<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.u_nom)
    }

    /// Sliding-mode torque (N m); zeros without a sliding-mode layer.
    #[getter]
    fn u_ism<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.u_ism)
    }

    /// Integral sliding variable; zeros without a sliding-mode layer.
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.s)
    }

    /// Disturbance torque added to the plant's input (N m).
    #[getter]
    fn disturbance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.disturbance)
    }

    /// Tip deflection `w(L)` of the plant (m).
    #[getter]
    fn tip_deflection<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.tip_deflection)
    }

    /// Mechanical energy of the plant (J).
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.energy)
    }

    /// Largest slack of the soft output constraints; zeros without.
    #[getter]
    fn slack<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.trajectory.slack)
    }

    /// The plant's state, samples x states, columns as in `trajectory.csv`
    /// (see `state_names`).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = (0..self.trajectory.len())
            .map(|k| {
                let x = self.trajectory.state(k);
                self.columns.iter().map(|&(_, i)| x[i]).collect()
            })
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(invalid)
    }

    /// Names of the columns of `states`.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.columns.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The metrics: the same keys and values as `metrics.json`.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.metrics_json.as_str(),))
    }

    /// The nominal twin's run (with `compare_nominal=True`), else None.
    #[getter]
    fn nominal(&self) -> Option<PyRunResult> {
        self.nominal.as_ref().map(|n| PyRunResult {
            trajectory: n.clone(),
            nominal: None,
            metrics_json: "{}".to_string(),
            columns: self.columns.clone(),
            table: self.nominal_table.clone().unwrap_or_default(),
            nominal_table: None,
        })
    }

    /// A pandas DataFrame with the columns of `trajectory.csv` (`columns`), in its
    /// order. Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            PyImportError::new_err("RunResult.to_pandas needs pandas: pip install pandas")
        })?;
        let columns = PyDict::new(py);
        for c in &self.table {
            columns.set_item(&c.name, array(py, &c.values))?;
        }
        pandas.call_method1("DataFrame", (columns,))
    }

    /// The names of `trajectory.csv`'s columns, in order: every one is also an attribute
    /// (`res.theta_dot`, `res.q2`, `res.theta_hat`, ...).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.table.iter().map(|c| c.name.clone()).collect()
    }

    /// `{name: (unit, meaning)}` of every column.
    #[getter]
    fn units(&self) -> std::collections::BTreeMap<String, (String, String)> {
        self.table
            .iter()
            .map(|c| (c.name.clone(), (c.unit.to_string(), c.meaning.clone())))
            .collect()
    }

    /// Any column of `trajectory.csv` by name, as a float64 array.
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.table
            .iter()
            .find(|c| c.name == name)
            .map(|c| array(py, &c.values))
            .ok_or_else(|| {
                PyAttributeError::new_err(format!(
                    "RunResult has no column `{name}`; its columns: {}",
                    self.columns().join(", ")
                ))
            })
    }

    fn __len__(&self) -> usize {
        self.trajectory.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult({} samples, {} states)",
            self.trajectory.len(),
            self.columns.len()
        )
    }
}
