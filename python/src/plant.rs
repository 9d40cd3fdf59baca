//! `flexlink.Plant`: the nonlinear flexible link, `x_dot = f(x) + g(x) u`.

use flexlink::model::FlexibleLink;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::arrays::{finite, vector};
use crate::errors::invalid;
use crate::scenario::PyScenario;

/// `(A, B)` as numpy matrices.
type Jacobians<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// The flexible link: state `[theta, q_1..q_N, theta_dot, q_1_dot..q_N_dot]`.
#[pyclass(name = "Plant", module = "flexlink", frozen)]
pub struct PyPlant {
    link: FlexibleLink,
}

impl PyPlant {
    fn state(&self, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let names = self.link.state_names().join(", ");
        vector("x", x, self.link.n_states(), &format!("the state {names}"))
    }
}

#[pymethods]
impl PyPlant {
    /// The scenario's true plant, or with `model=True` the controller's model.
    #[staticmethod]
    #[pyo3(signature = (scenario, model = false))]
    fn from_scenario(scenario: &PyScenario, model: bool) -> Self {
        let s = &scenario.inner;
        PyPlant {
            link: if model {
                s.model.clone()
            } else {
                s.plant.clone()
            },
        }
    }

    /// The paper's one-mode link (its appendix), with the modal damping ratio the paper
    /// does not give.
    #[staticmethod]
    #[pyo3(signature = (damping_ratio = flexlink::model::PAPER_DAMPING_RATIO))]
    fn paper(damping_ratio: f64) -> PyResult<Self> {
        Ok(PyPlant {
            link: FlexibleLink::paper(damping_ratio).map_err(invalid)?,
        })
    }

    /// State dimension `2 (N + 1)`.
    #[getter]
    fn n_states(&self) -> usize {
        self.link.n_states()
    }

    /// Number of flexible modes `N`.
    #[getter]
    fn n_modes(&self) -> usize {
        self.link.n_modes()
    }

    /// Names of the state's entries, in order.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.link.state_names()
    }

    /// `x_dot = f(x) + g(x) u` for the state `x` and the hub torque `u` (N m).
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = self.state(x)?;
        let u = finite("u", u)?;
        let mut xdot = vec![0.0; x.len()];
        self.link.dynamics(&x, u, &mut xdot).map_err(invalid)?;
        all_finite("dynamics", &xdot)?;
        Ok(PyArray1::from_vec(py, xdot))
    }

    /// The exact Jacobians at `(x, u)`: `A = d(f + g u)/dx` (n x n) and `B = g(x)` as an
    /// n x 1 column (the shape python-control's `ss(A, B, C, D)` takes).
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: f64,
    ) -> PyResult<Jacobians<'py>> {
        let x = self.state(x)?;
        let u = finite("u", u)?;
        let n = x.len();
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n]);
        self.link.jacobian(&x, u, &mut a, &mut b).map_err(invalid)?;
        all_finite("linearize", &a)?;
        all_finite("linearize", &b)?;
        let rows: Vec<Vec<f64>> = a.chunks(n).map(<[f64]>::to_vec).collect();
        let column: Vec<Vec<f64>> = b.iter().map(|v| vec![*v]).collect();
        Ok((
            PyArray2::from_vec2(py, &rows).map_err(invalid)?,
            PyArray2::from_vec2(py, &column).map_err(invalid)?,
        ))
    }

    /// Mechanical energy (kinetic + elastic) at `x` (J).
    fn energy(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let e = self.link.energy(&self.state(x)?);
        all_finite("energy", &[e])?;
        Ok(e)
    }

    /// Tip deflection `w(L) = sum phi_i(L) q_i` at `x` (m).
    fn tip_deflection(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let w = self.link.tip_deflection(&self.state(x)?);
        all_finite("tip_deflection", &[w])?;
        Ok(w)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plant({} modes, {} states)",
            self.link.n_modes(),
            self.link.n_states()
        )
    }
}

/// A result that overflowed (finite inputs far outside the model's range, `1e300`) is a
/// `ValueError`, never an array of inf or NaN handed back as if it were an answer.
fn all_finite(what: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "{what}: entry {i} of the result is {} (the inputs are beyond the range the \
             model computes in floating point)",
            values[i]
        ))),
    }
}
