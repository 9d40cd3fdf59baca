//! `flexlink.identify` and `flexlink.excite`: the grey-box fit and the experiment design
//! of `flexlink identify` / `flexlink excite`, on CSV text the Python side hands over
//! (a path's contents, or a DataFrame written as CSV).

use flexlink::identify::{
    self, Criterion, Door, ExcitationSpec, ExperimentLog, Holdout, Identification, IdentifyRequest,
    IdentifySpec, Prediction, Signal, channel_names, parse_column_map,
};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{identify_error, invalid};
use crate::interruptible::interruptible;
use crate::scenario::PyScenario;

/// The result of `flexlink.identify`.
#[pyclass(name = "Identification", module = "flexlink", frozen)]
pub struct PyIdentification {
    id: Identification,
    validation: Option<Prediction>,
    source: String,
}

fn per_key<'py>(py: Python<'py>, keys: &[String], v: &[f64]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in keys.iter().zip(v) {
        d.set_item(k, v)?;
    }
    Ok(d)
}

impl PyIdentification {
    /// The fit's prediction, or the validation's.
    fn prediction(&self, validation: bool) -> PyResult<&Prediction> {
        match (validation, &self.validation) {
            (false, _) => Ok(&self.id.prediction),
            (true, Some(v)) => Ok(v),
            (true, None) => Err(invalid(
                "validation=True: this fit had no validate log (identify(..., validate=LOG))",
            )),
        }
    }
}

#[pymethods]
impl PyIdentification {
    /// The input delay chosen when `controller.delay_samples` was among the keys
    /// (profiled over 0..=10 samples), else None.
    #[getter]
    fn delay_samples(&self) -> Option<usize> {
        self.id.delay.as_ref().map(|(d, _)| *d)
    }
    /// What was minimized: "output-error" or "prediction-error".
    #[getter]
    fn criterion(&self) -> &'static str {
        self.id.criterion.name()
    }
    /// The prediction-error criterion's horizon (samples), None for output error.
    #[getter]
    fn horizon(&self) -> Option<usize> {
        self.id.criterion.horizon()
    }
    /// The fitted keys, in order (the order of `correlation`).
    #[getter]
    fn keys(&self) -> Vec<String> {
        self.id.keys.clone()
    }
    /// Estimates by key.
    #[getter]
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        per_key(py, &self.id.keys, &self.id.estimates)
    }
    /// Standard errors by key; None when the parameters are not identifiable.
    #[getter]
    fn std_errors<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.id
            .std_errors
            .as_ref()
            .map(|se| per_key(py, &self.id.keys, se))
            .transpose()
    }
    /// 95 % intervals `(lo, hi)` by key; None when not identifiable.
    #[getter]
    fn ci95<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(ci) = self.id.ci95() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        for (k, c) in self.id.keys.iter().zip(ci) {
            d.set_item(k, (c[0], c[1]))?;
        }
        Ok(Some(d))
    }
    /// The estimates' correlation matrix (rows and columns in `keys` order); None when
    /// not identifiable.
    #[getter]
    fn correlation(&self) -> Option<Vec<Vec<f64>>> {
        self.id.correlation.clone()
    }
    /// NRMSE fit (%) per channel on the fitted data.
    #[getter]
    fn fit_percent<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.id.prediction;
        per_key(py, &p.names, &p.fit_percent)
    }
    /// NRMSE fit (%) per channel on the validation log; None without one.
    #[getter]
    fn validation_fit_percent<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.validation
            .as_ref()
            .map(|v| per_key(py, &v.names, &v.fit_percent))
            .transpose()
    }
    /// RMS residual per channel (channel unit).
    #[getter]
    fn residual_rms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.id.prediction;
        per_key(py, &p.names, &p.residual_rms)
    }
    /// The log and the model per sample over the fitted windows (or, with
    /// `validation=True`, the validation's): a pandas DataFrame with the columns of
    /// `fit.csv` — `t`, then per channel `<channel>` and `<channel>_model`. Needs pandas.
    #[pyo3(signature = (validation = false))]
    fn to_pandas<'py>(&self, py: Python<'py>, validation: bool) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "Identification.to_pandas needs pandas: pip install pandas",
            )
        })?;
        let p = self.prediction(validation)?;
        let columns = PyDict::new(py);
        columns.set_item("t", PyArray1::from_slice(py, &p.t))?;
        for (c, name) in p.names.iter().enumerate() {
            columns.set_item(name, PyArray1::from_slice(py, &p.measured[c]))?;
            columns.set_item(
                format!("{name}_model"),
                PyArray1::from_slice(py, &p.simulated[c]),
            )?;
        }
        pandas.call_method1("DataFrame", (columns,))
    }
    /// Where the residual's power lies, per channel: a list of bands (`lo_hz`, `hi_hz`
    /// (None: to the Nyquist frequency), `residual_percent`, `measured_percent`), as
    /// `identify.json`'s `residual_bands`; over the fit, or with `validation=True` the
    /// validation. None for windows under 4 samples.
    #[pyo3(signature = (validation = false))]
    fn residual_bands<'py>(
        &self,
        py: Python<'py>,
        validation: bool,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let p = self.prediction(validation)?;
        let out = PyDict::new(py);
        for (c, name) in p.names.iter().enumerate() {
            let Some(bands) = p.band_shares(c) else {
                return Ok(None);
            };
            let rows = pyo3::types::PyList::empty(py);
            for b in bands {
                let d = PyDict::new(py);
                d.set_item("lo_hz", b.lo_hz)?;
                d.set_item("hi_hz", b.hi_hz)?;
                d.set_item("residual_percent", b.residual_percent)?;
                d.set_item("measured_percent", b.measured_percent)?;
                rows.append(d)?;
            }
            out.set_item(name, rows)?;
        }
        Ok(Some(out))
    }
    /// Channel `channel`'s power spectral densities averaged over the windows (Welch, a
    /// Hann segment per window): a dict of numpy arrays `frequency_hz`, `residual`,
    /// `measured` (unit² / Hz), as `spectrum.csv` has them; over the fit, or with
    /// `validation=True` the validation. None for windows under 4 samples.
    #[pyo3(signature = (channel, validation = false))]
    fn spectrum<'py>(
        &self,
        py: Python<'py>,
        channel: &str,
        validation: bool,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let p = self.prediction(validation)?;
        let c = p.names.iter().position(|n| n == channel).ok_or_else(|| {
            invalid(format!(
                "channel `{channel}`: the fit's channels are {}",
                p.names.join(", ")
            ))
        })?;
        let (Some(r), Some(m)) = (p.residual_spectrum(c), p.measured_spectrum(c)) else {
            return Ok(None);
        };
        let out = PyDict::new(py);
        out.set_item("frequency_hz", PyArray1::from_slice(py, &r.frequency_hz))?;
        out.set_item("residual", PyArray1::from_slice(py, &r.density))?;
        out.set_item("measured", PyArray1::from_slice(py, &m.density))?;
        Ok(Some(out))
    }
    /// Whether the data determine every parameter.
    #[getter]
    fn identifiable(&self) -> bool {
        self.id.identifiable()
    }
    /// Why not, when they do not.
    #[getter]
    fn unidentifiable_reason(&self) -> Option<String> {
        self.id.unidentifiable.clone()
    }
    /// Whether Levenberg–Marquardt converged.
    #[getter]
    fn converged(&self) -> bool {
        self.id.converged
    }
    /// Accepted iterations.
    #[getter]
    fn iterations(&self) -> usize {
        self.id.iterations
    }
    /// `1/2 sum r^2` of the weighted residuals.
    #[getter]
    fn cost(&self) -> f64 {
        self.id.cost
    }
    /// Condition number of the column-normalized Jacobian.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.id.condition_number
    }
    /// The identified scenario (a `Scenario`), ready for `run`, `compare`, `rig`.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> PyResult<PyScenario> {
        PyScenario::from_table(py, self.id.table.clone())
    }
    /// The identified scenario as TOML text (as `identified.toml`).
    fn to_toml(&self) -> PyResult<String> {
        self.id.to_toml(&self.source).map_err(invalid)
    }
    fn __repr__(&self) -> String {
        let parts: Vec<String> = self
            .id
            .keys
            .iter()
            .zip(&self.id.estimates)
            .map(|(k, v)| format!("{k}={v:.4e}"))
            .collect();
        format!("Identification({})", parts.join(", "))
    }
}

fn log_of(text: &str, channels: &[&str], columns: &str, what: &str) -> PyResult<ExperimentLog> {
    let map = parse_column_map(columns).map_err(identify_error)?;
    ExperimentLog::from_csv(text, channels, &map)
        .map_err(|e| invalid(format!("{what}: {}", e.spelled(Door::Python))))
}

fn range(r: Option<(f64, f64)>, what: &str) -> PyResult<Option<(f64, f64)>> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(invalid(format!(
            "`{what}` must be (lo, hi) in seconds with lo < hi, got ({lo}, {hi})"
        ))),
        r => Ok(r),
    }
}

/// The fit behind `flexlink.identify` (the Python wrapper turns paths and DataFrames
/// into CSV text).
#[pyfunction]
#[pyo3(signature = (log_csv, scenario, fit, validate_csv = None, columns = "", fit_range = None, validate_range = None, windows = 1, initial_state = "auto", max_evaluations = identify::DEFAULT_MAX_EVALUATIONS, source = "a Python call", criterion = "output-error", horizon = None))]
#[allow(clippy::too_many_arguments)]
pub fn identify_csv(
    py: Python<'_>,
    log_csv: &str,
    scenario: &PyScenario,
    fit: Vec<String>,
    validate_csv: Option<&str>,
    columns: &str,
    fit_range: Option<(f64, f64)>,
    validate_range: Option<(f64, f64)>,
    windows: usize,
    initial_state: &str,
    max_evaluations: usize,
    source: &str,
    criterion: &str,
    horizon: Option<usize>,
) -> PyResult<PyIdentification> {
    let channels = channel_names(&scenario.inner).map_err(identify_error)?;
    let log = log_of(log_csv, &channels, columns, "log")?;
    let holdout = validate_csv
        .map(|t| -> PyResult<Holdout> {
            Ok(Holdout {
                log: log_of(t, &channels, columns, "validate")?,
                range_s: range(validate_range, "validate_range")?,
                windows: None,
            })
        })
        .transpose()?;
    let request = IdentifyRequest {
        table: scenario.table.clone(),
        log,
        spec: IdentifySpec {
            fit,
            range_s: range(fit_range, "range")?,
            windows,
            initial_state: initial_state.parse().map_err(invalid)?,
            max_evaluations,
            solver: Default::default(),
            criterion: Criterion::parse(criterion, horizon).map_err(identify_error)?,
        },
        holdout,
    };
    let (id, validation) =
        interruptible(py, false, move || request.run())?.map_err(identify_error)?;
    Ok(PyIdentification {
        id,
        validation,
        source: source.to_string(),
    })
}

/// The experiment behind `flexlink.excite`: a dict of columns `t`, `excitation`, `u`
/// and the scenario's channels.
#[pyfunction]
#[pyo3(signature = (scenario, signal = "prbs", duration_s = 20.0, amplitude = None, band_hz = None, closed_loop_kp = None, seed = 1))]
#[allow(clippy::too_many_arguments)]
pub fn excite<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    signal: &str,
    duration_s: f64,
    amplitude: Option<f64>,
    band_hz: Option<(f64, f64)>,
    closed_loop_kp: Option<f64>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = &scenario.inner;
    let signal: Signal = signal.parse().map_err(invalid)?;
    let mut spec = ExcitationSpec::defaults_for(s, signal);
    spec.duration_s = duration_s;
    if let Some(a) = amplitude {
        spec.amplitude = a;
    }
    if let Some(b) = band_hz {
        spec.band_hz = b;
    }
    spec.closed_loop_kp = closed_loop_kp;
    spec.seed = seed;
    let (t, e) = spec.profile(s).map_err(identify_error)?;
    let log =
        identify::simulate_experiment(s, &t, &e, spec.closed_loop_kp).map_err(identify_error)?;
    let d = PyDict::new(py);
    d.set_item("t", t)?;
    d.set_item("excitation", e)?;
    d.set_item("u", log.u)?;
    for (name, values) in log.names.iter().zip(log.channels) {
        d.set_item(name, values)?;
    }
    Ok(d)
}

/// The scenario `flexlink.identify` fits when none is given (`scenarios/quanser_rfl.toml`).
#[pyfunction]
pub fn default_identify_scenario() -> &'static str {
    identify::DEFAULT_SCENARIO_TOML
}
