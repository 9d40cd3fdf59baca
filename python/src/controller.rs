//! `flexlink.Controller`: the scenario's whole controller stack, stepped by the user's
//! own loop or rig.

use std::sync::Mutex;

use flexlink::control::{Command, Controller};
use flexlink::scenario::Scenario;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{finite, vector};
use crate::errors::invalid;
use crate::scenario::PyScenario;

struct Stack {
    controller: Box<dyn Controller + Send>,
    last: Command,
    /// Why the last step failed: the stack's state is then undefined (half a step
    /// taken), so every step is refused until `reset()`.
    failed: Option<String>,
}

/// The controller stack of a scenario: AMPC [+ sliding mode] [+ EKF], as `run` uses it.
#[pyclass(name = "Controller", module = "flexlink", frozen)]
pub struct PyController {
    scenario: Scenario,
    n_states: usize,
    stack: Mutex<Stack>,
}

fn build(scenario: &Scenario) -> PyResult<Stack> {
    Ok(Stack {
        controller: scenario.controller().map_err(invalid)?,
        last: Command::default(),
        failed: None,
    })
}

impl PyController {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Stack>> {
        self.stack
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the controller failed in another thread"))
    }
}

#[pymethods]
impl PyController {
    /// The stack `scenario` describes, in its initial state.
    #[staticmethod]
    fn from_scenario(scenario: &PyScenario) -> PyResult<Self> {
        let s = scenario.inner.clone();
        Ok(PyController {
            n_states: s.plant.n_states(),
            stack: Mutex::new(build(&s)?),
            scenario: s,
        })
    }

    /// The torque (N m) to apply over the sample that starts at `t` (s), for the
    /// plant's state `x` measured at `t` (with an EKF: the true state, which the
    /// scenario's sensors measure). Call once per sample, `t = k step_s`. A step that
    /// fails raises `flexlink.RunError`, and every later step raises it too until
    /// `reset()` (a failed step leaves the stack's state undefined).
    fn step(&self, t: f64, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let t = finite("t", t)?;
        let x = vector("x", x, self.n_states, "the plant's state")?;
        let mut stack = self.lock()?;
        if let Some(why) = &stack.failed {
            return Err(crate::errors::RunError::new_err(format!(
                "the controller failed earlier ({why}) and refuses to step until reset()"
            )));
        }
        match stack.controller.control(t, &x) {
            Ok(command) if command.torque().is_finite() => {
                stack.last = command;
                Ok(command.torque())
            }
            outcome => {
                let why = match outcome {
                    Err(e) => format!("at t = {t} s: {e}"),
                    Ok(c) => format!("at t = {t} s: the command is not finite ({})", c.torque()),
                };
                stack.failed = Some(why.clone());
                Err(crate::errors::RunError::new_err(why))
            }
        }
    }

    /// The parts of the last command: `u_nom`, `u_ism`, `s`, `slack`,
    /// `constraint_active`.
    #[getter]
    fn last_command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.lock()?.last;
        let d = PyDict::new(py);
        d.set_item("u_nom", c.u_nom)?;
        d.set_item("u_ism", c.u_ism)?;
        d.set_item("s", c.s)?;
        d.set_item("slack", c.slack)?;
        d.set_item("constraint_active", c.constraint_active)?;
        Ok(d)
    }

    /// Back to the initial state (no previous torque, integrators and filter reset).
    fn reset(&self) -> PyResult<()> {
        let fresh = build(&self.scenario)?;
        *self.lock()? = fresh;
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("Controller(scenario={:?})", self.scenario.name)
    }
}
