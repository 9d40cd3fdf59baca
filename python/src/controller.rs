//! `flexlink.Controller`: the scenario's whole controller stack, stepped by the user's
//! own loop or rig.

use std::sync::Mutex;

use flexlink::control::{Command, Controller, Measured, SampleClock};
use flexlink::scenario::{Scenario, Stack as ControllerStack};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{real, vector};
use crate::errors::invalid;
use crate::scenario::PyScenario;

struct Stack {
    /// Driven by the plant's true state (`step`): simulated sensors in front.
    controller: ControllerStack,
    /// Driven by the rig's measurement (`step_measured`).
    measured: Measured<ControllerStack>,
    /// Which of the two this instance has been stepped through, once it has.
    driven_by: Option<&'static str>,
    /// The last sample's time: a `t` not after it is refused (`ValueError`).
    clock: SampleClock,
    last: Command,
    /// Why the last step failed: the stack's state is then undefined (half a step
    /// taken), so every step is refused until `reset()`.
    failed: Option<String>,
}

/// The controller stack of a scenario: [estimator +] AMPC [+ sliding mode], as `run`
/// uses it.
#[pyclass(name = "Controller", module = "flexlink", frozen)]
pub struct PyController {
    scenario: Scenario,
    n_states: usize,
    n_measurements: usize,
    stack: Mutex<Stack>,
}

fn build(scenario: &Scenario) -> PyResult<Stack> {
    Ok(Stack {
        controller: scenario.controller().map_err(invalid)?,
        measured: scenario.measured_controller().map_err(invalid)?,
        driven_by: None,
        clock: SampleClock::default(),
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

    /// `{key: pick(parameters, i)}` of the stack this instance is driven through.
    fn parameter_dict<'py>(
        &self,
        py: Python<'py>,
        pick: impl Fn(&flexlink::control::Parameters<'_>, usize) -> f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let stack = self.lock()?;
        let d = PyDict::new(py);
        let p = match stack.driven_by {
            Some("step") => stack.controller.parameters(),
            _ => stack.measured.parameters(),
        };
        if let Some(p) = p {
            for (i, name) in p.names.iter().enumerate() {
                d.set_item(name, pick(&p, i))?;
            }
        }
        Ok(d)
    }

    /// One step through `how` ("step" or "step_measured"), with the poisoning and the
    /// one-door-per-instance rule both share.
    fn step_with(
        &self,
        t: f64,
        how: &'static str,
        step: impl FnOnce(&mut Stack) -> Result<Command, flexlink::control::ControlError>,
    ) -> PyResult<f64> {
        let mut stack = self.lock()?;
        if let Some(why) = &stack.failed {
            return Err(crate::errors::RunError::new_err(format!(
                "the controller failed earlier ({why}) and refuses to step until reset()"
            )));
        }
        match stack.driven_by {
            Some(other) if other != how => {
                return Err(PyRuntimeError::new_err(format!(
                    "this Controller has been stepped with {other}(); {how}() would read a \
                     second, separate stack: call reset() first, or use one door"
                )));
            }
            _ => stack.driven_by = Some(how),
        }
        // Refused, not failed: the stack is untouched and the next sample may come.
        stack
            .clock
            .advance(t)
            .map_err(|e| PyValueError::new_err(format!("`t`: {e}")))?;
        match step(&mut stack) {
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
}

#[pymethods]
impl PyController {
    /// The stack `scenario` describes, in its initial state.
    #[staticmethod]
    fn from_scenario(scenario: &PyScenario) -> PyResult<Self> {
        let s = scenario.inner.clone();
        let stack = build(&s)?;
        Ok(PyController {
            n_states: s.plant.n_states(),
            n_measurements: stack.measured.measurement_len(),
            stack: Mutex::new(stack),
            scenario: s,
        })
    }

    /// The input (N m, or V for a motor) to apply over the sample that starts at `t` (s), for the
    /// plant's state `x` measured at `t` (with an EKF: the true state, which the
    /// scenario's sensors measure). Call once per sample, `t = k step_s`: a `t` not after
    /// the last sample's raises `ValueError` (naming both; the stack is untouched). A step that
    /// fails raises `flexlink.RunError`, and every later step raises it too until
    /// `reset()` (a failed step leaves the stack's state undefined).
    fn step(&self, t: &Bound<'_, PyAny>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let t = real("t", t)?;
        let x = vector("x", x, self.n_states, "the plant's state")?;
        self.step_with(t, "step", |s| s.controller.control(t, &x))
    }

    /// The input (in `input_unit`: N m, or V for a motor) to apply over the sample that
    /// starts at `t` (s), for the rig's measurement `y` read at `t`: one value per
    /// channel of `measurement_names`, in that order (the plant's full state when the
    /// scenario has no `[sensors]`). This is the door of a real rig: the estimator runs
    /// here. Call once per sample. Errors as `step`.
    fn step_measured(&self, t: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>) -> PyResult<f64> {
        let t = real("t", t)?;
        let what = if self.scenario.sensors_declared {
            "the measurement: one value per channel of measurement_names"
        } else {
            "the measurement: the plant's full state, the scenario has no [sensors]"
        };
        let y = vector("y", y, self.n_measurements, what)?;
        self.step_with(t, "step_measured", |s| s.measured.step_measured(t, &y))
    }

    /// The channels `step_measured` reads, in order (`"encoder"`, `"strain"`, ...);
    /// without `[sensors]`, the plant's state names.
    #[getter]
    fn measurement_names(&self) -> Vec<String> {
        match self.scenario.measurement_names() {
            names if !names.is_empty() => names.into_iter().map(String::from).collect(),
            _ => self.scenario.plant.state_names(),
        }
    }

    /// The EKF's estimates of the adapted keys (`[estimator] adapt`) after the last
    /// step, `{key: estimate}` (empty without); their standard deviations in
    /// `parameter_std`.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.parameter_dict(py, |p, i| p.values[i])
    }

    /// The standard deviations of `parameters`, `{key: std}`.
    #[getter]
    fn parameter_std<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.parameter_dict(py, |p, i| p.std[i])
    }

    /// Return the adapted keys' standard deviations to their start before the next
    /// step (`[estimator.adapt_std]`; the estimates stay): call it when the arm is known
    /// to have changed (a payload picked up). `False` when no key is adapted.
    fn reset_adaptation(&self) -> PyResult<bool> {
        let mut stack = self.lock()?;
        Ok(match stack.driven_by {
            Some("step") => stack.controller.reset_adaptation(),
            _ => stack.measured.reset_adaptation(),
        })
    }

    /// The unit of the command: `"N m"` (a torque) or `"V"` (a motor's voltage).
    #[getter]
    fn input_unit(&self) -> &'static str {
        self.scenario.input_unit()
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
