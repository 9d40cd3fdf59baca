//! `flexlink.RunResult`: a finished run as numpy arrays and the `metrics.json` dict.

use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;
use flexlink::sim::state_columns;
use flexlink::studies::run::RunOutcome;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyImportError;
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
}

impl PyRunResult {
    pub fn new(scenario: &Scenario, outcome: RunOutcome) -> PyResult<Self> {
        Ok(PyRunResult {
            metrics_json: serde_json::to_string(&outcome.report).map_err(invalid)?,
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
        })
    }

    /// A pandas DataFrame with the columns of `trajectory.csv`'s closed loop: `t`, the
    /// states, `u_nom`, `u_ism`, `u`, `disturbance`, `s`, `tip_deflection`, `energy`,
    /// `slack`. Needs pandas.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            PyImportError::new_err("RunResult.to_pandas needs pandas: pip install pandas")
        })?;
        let columns = PyDict::new(py);
        columns.set_item("t", self.t(py))?;
        for &(ref name, i) in &self.columns {
            columns.set_item(name, PyArray1::from_vec(py, self.state_column(i)))?;
        }
        let tr = &self.trajectory;
        for (name, v) in [
            ("u_nom", &tr.u_nom),
            ("u_ism", &tr.u_ism),
            ("u", &tr.u),
            ("disturbance", &tr.disturbance),
            ("s", &tr.s),
            ("tip_deflection", &tr.tip_deflection),
            ("energy", &tr.energy),
            ("slack", &tr.slack),
        ] {
            columns.set_item(name, array(py, v))?;
        }
        pandas.call_method1("DataFrame", (columns,))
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
