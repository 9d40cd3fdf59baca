//! `flexlink.Scenario`: a validated scenario and the TOML it came from (for `set`).

use std::path::PathBuf;

use flexlink::scenario::{Scenario, ScenarioError, read_scenario_text, set_dotted};
use pyo3::exceptions::{PyFileNotFoundError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{invalid, run_failed};
use crate::interruptible::interruptible;
use crate::result::PyRunResult;

/// A scenario: the same TOML schema, validation and errors as the command line.
#[pyclass(name = "Scenario", module = "flexlink", frozen)]
pub struct PyScenario {
    pub table: toml::Table,
    pub inner: Scenario,
}

impl PyScenario {
    /// Validate `table`, the GIL released and Ctrl-C raising `KeyboardInterrupt`
    /// (validation ends by construction; a refusal may validate once per number of the
    /// scenario to name its key).
    pub(crate) fn from_table(py: Python<'_>, table: toml::Table) -> PyResult<Self> {
        let inner =
            interruptible(py, false, || Scenario::from_table(table.clone()))?.map_err(invalid)?;
        Ok(PyScenario { table, inner })
    }

    /// The scenario as TOML text (what `to_toml` returns and studies ship to workers).
    pub fn text(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }
}

/// Deepest nesting of lists and dicts a value may have (a scenario's deepest key is three
/// tables down; a self-containing list would otherwise recurse without end).
const MAX_VALUE_DEPTH: usize = 32;

/// A Python value as a TOML value (bool, int, float, str, and lists or dicts of them;
/// numpy integers, floats and booleans as their Python counterparts).
pub fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    toml_value_at(key, v, 0)
}

fn toml_value_at(key: &str, v: &Bound<'_, PyAny>, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_VALUE_DEPTH {
        return Err(PyValueError::new_err(format!(
            "`{key}`: nested deeper than {MAX_VALUE_DEPTH} levels (a list that contains itself?)"
        )));
    }
    let type_name = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    let bad = || {
        PyValueError::new_err(format!(
            "`{key}`: a value of type {type_name} is not a scenario value (use a bool, a whole number, a \
             number, a string, or a list or dict of them)"
        ))
    };
    let is_numpy = v
        .get_type()
        .module()
        .is_ok_and(|m| m.to_string().starts_with("numpy"));
    if v.is_instance_of::<pyo3::types::PyComplex>()
        || (is_numpy && crate::arrays::reject_complex(key, v).is_err())
    {
        return Err(PyValueError::new_err(format!(
            "`{key}`: a complex number is not a scenario value"
        )));
    }
    if v.is_instance_of::<PyBool>() || (is_numpy && type_name.starts_with("bool")) {
        Ok(toml::Value::Boolean(v.is_truthy()?))
    } else if v.is_instance_of::<PyInt>() || (is_numpy && type_name.contains("int")) {
        let i = v.call_method0("__index__").unwrap_or_else(|_| v.clone());
        Ok(toml::Value::Integer(i.extract().map_err(|_| {
            PyValueError::new_err(format!("`{key}`: the whole number is out of range"))
        })?))
    } else if v.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(v.extract()?))
    } else if v.is_instance_of::<PyString>() {
        Ok(toml::Value::String(v.extract()?))
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        Ok(toml::Value::Array(
            items
                .iter()
                .map(|item| toml_value_at(key, item, depth + 1))
                .collect::<PyResult<_>>()?,
        ))
    } else if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k.extract().map_err(|_| bad())?;
            t.insert(k, toml_value_at(key, &item, depth + 1)?);
        }
        Ok(toml::Value::Table(t))
    } else if let Ok(x) = v.extract::<f64>() {
        // numpy floats and other real numbers.
        Ok(toml::Value::Float(x))
    } else {
        Err(bad())
    }
}

#[pymethods]
impl PyScenario {
    /// A scenario from a TOML file (a path, `str` or `os.PathLike`) or from TOML text.
    /// Raises `ValueError` naming the field, as `flexlink check` does.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path_or_toml_text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (_, text) = toml_source(path_or_toml_text, "from_toml")?;
        let table = Scenario::parse_table(&text).map_err(invalid)?;
        Self::from_table(py, table)
    }

    /// A new scenario with the dotted `key` (as in `--set`, e.g. `"ampc.np"`) set to
    /// `value`, validated.
    fn set(&self, py: Python<'_>, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let shown = clipped(key);
        let value = toml_value(&shown, value)?;
        let mut table = self.table.clone();
        set_dotted(&mut table, key, value)
            .map_err(|reason| PyValueError::new_err(format!("`{shown}`: {reason}")))?;
        Self::from_table(py, table)
    }

    /// The value of the dotted `key` as written in the scenario (`"ampc.np"`, an entry
    /// of an array as `"ampc.q_weights[1]"`). Raises `KeyError` when the scenario does
    /// not set it (its default then applies: `flexlink check` prints every resolved
    /// value).
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let missing = || {
            PyKeyError::new_err(format!(
                "`{key}` is not set in this scenario (its default applies; \
                 `flexlink check` prints the resolved values)"
            ))
        };
        let (path, index) = match key.strip_suffix(']').and_then(|k| k.rsplit_once('[')) {
            Some((path, i)) => {
                let i: usize = i.trim().parse().map_err(|_| {
                    PyValueError::new_err(format!("`{key}`: the index must be a whole number"))
                })?;
                (path, Some(i))
            }
            None => (key, None),
        };
        let mut here: Option<&toml::Value> = None;
        let mut table = Some(&self.table);
        for part in path.split('.') {
            let value = table.and_then(|t| t.get(part)).ok_or_else(missing)?;
            table = value.as_table();
            here = Some(value);
        }
        let mut value = here.ok_or_else(missing)?;
        if let Some(i) = index {
            value = value
                .as_array()
                .ok_or_else(|| PyValueError::new_err(format!("`{path}` is not an array")))?
                .get(i)
                .ok_or_else(missing)?;
        }
        to_python(py, value)
    }

    /// Run the closed loop (and the nominal twin with `compare_nominal`); releases the
    /// GIL while it runs, and Ctrl-C stops it within 0.1 s (`KeyboardInterrupt`).
    /// Raises `flexlink.RunError` if the run fails.
    #[pyo3(signature = (compare_nominal = false))]
    fn run(&self, py: Python<'_>, compare_nominal: bool) -> PyResult<PyRunResult> {
        let scenario = &self.inner;
        let outcome = interruptible(py, false, || {
            flexlink::studies::run::run_scenario(scenario, compare_nominal, &mut |_| {})
        })?;
        match outcome {
            Ok(o) => PyRunResult::new(&self.inner, o),
            Err(e) => Err(run_failed(py, &e)),
        }
    }

    /// The scenario's TOML text.
    fn to_toml(&self) -> String {
        self.text()
    }

    /// The scenario's `name`.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Integration step = control sample time (s).
    #[getter]
    fn step_s(&self) -> f64 {
        self.inner.settings.step_s
    }

    /// Simulated time (s).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.settings.duration_s
    }

    /// Number of steps of a run.
    #[getter]
    fn n_steps(&self) -> usize {
        self.inner.settings.n_steps()
    }

    /// The plant's initial state.
    #[getter]
    fn initial_state(&self) -> Vec<f64> {
        self.inner.initial_state.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, {} s in steps of {} s)",
            self.inner.name, self.inner.settings.duration_s, self.inner.settings.step_s
        )
    }
}

/// A key as messages show it: a 100 kB key is no help in an error.
fn clipped(key: &str) -> String {
    const MAX: usize = 80;
    match key.char_indices().nth(MAX) {
        None => key.to_string(),
        Some((cut, _)) => format!("{}… ({} characters)", &key[..cut], key.chars().count()),
    }
}

/// A TOML value as the Python value it reads as (tables as dicts, arrays as lists).
fn to_python<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_python(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, item) in t {
                dict.set_item(k, to_python(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A `str` argument is a path when it names an existing file or has no TOML in it.
/// `(name, text)` of a path (read, size-checked) or of TOML text given as a `str`; the
/// name is the file's, or `"<text>"`. `what` names the caller for the error.
pub fn toml_source(value: &Bound<'_, PyAny>, what: &str) -> PyResult<(String, String)> {
    if let Ok(path) = value.extract::<PathBuf>()
        && (!value.is_instance_of::<PyString>() || looks_like_path(&path))
    {
        let text = read_scenario_text(&path).map_err(|e| match &e {
            ScenarioError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
                PyFileNotFoundError::new_err(e.to_string())
            }
            _ => invalid(e),
        })?;
        return Ok((path.display().to_string(), text));
    }
    let text = match value.cast::<PyString>() {
        // A str that is not valid Unicode (a lone surrogate): say where.
        Ok(s) => s.extract::<String>().map_err(|e| {
            PyValueError::new_err(format!("{what}: the TOML text is not valid Unicode: {e}"))
        })?,
        Err(_) => {
            return Err(PyValueError::new_err(format!(
                "{what} takes a path or TOML text (str)"
            )));
        }
    };
    Ok(("<text>".to_string(), text))
}

fn looks_like_path(path: &std::path::Path) -> bool {
    let s = path.to_string_lossy();
    path.is_file() || !(s.contains('=') || s.contains('\n') || s.contains('['))
}
