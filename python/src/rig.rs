//! `flexlink.rig`: the rig server and the emulator of `flexlink rig` / `flexlink emulate`,
//! from Python (GIL released, Ctrl-C stops them at their next sample).

use std::net::SocketAddr;
use std::time::Duration;

use flexlink::rig::{
    EmulateConfig, PacedConfig, PacedTiming, RigLog, ServeConfig, Server, emulate, emulate_paced,
};
use flexlink::sim::Trajectory;
use flexlink::studies::run::{RunOutcome, RunReport};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::rig_error;
use crate::interruptible::interruptible;
use crate::result::PyRunResult;
use crate::scenario::PyScenario;

fn address(arg: &str, text: &str) -> PyResult<SocketAddr> {
    text.parse()
        .map_err(|e| PyValueError::new_err(format!("`{arg}` = {text:?} is not HOST:PORT: {e}")))
}

/// Serve `scenario`'s controller to a rig on `listen` (loopback by default) until the
/// rig ends, `duration_s` is reached, the watchdog or a `[safety]` limit stops it, or
/// Ctrl-C. Returns a dict: `stop` (why, in words), `safety_stop` (bool), `samples`,
/// `rejected`, `foreign`, `lost`, `repeated`, `local` (the address bound), and per answered sample
/// `t`, `u`, `compute_us` (lists).
#[pyfunction]
#[pyo3(signature = (scenario, listen = "127.0.0.1:9870", peer = None, duration_s = None, watchdog_ms = None, wait_s = flexlink::rig::DEFAULT_FIRST_PACKET_S))]
pub fn serve<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    listen: &str,
    peer: Option<&str>,
    duration_s: Option<f64>,
    watchdog_ms: Option<u64>,
    wait_s: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let listen = address("listen", listen)?;
    let peer = peer.map(|p| address("peer", p)).transpose()?;
    let s = scenario.inner.clone();
    let cfg = ServeConfig {
        listen,
        peer,
        duration_s,
        watchdog: watchdog_ms.map(Duration::from_millis),
        first_packet: (wait_s > 0).then(|| Duration::from_secs(wait_s)),
    };
    cfg.validate().map_err(rig_error)?;
    let server = Server::bind(listen).map_err(rig_error)?;
    let (log, report) = interruptible(py, false, move || {
        let mut log = RigLog::default();
        server.serve(&s, &cfg, &mut log).map(|r| (log, r))
    })?
    .map_err(rig_error)?;
    let d = PyDict::new(py);
    d.set_item("stop", report.stop.describe())?;
    d.set_item("safety_stop", report.stop.is_safety())?;
    d.set_item("samples", log.t.len())?;
    d.set_item("rejected", report.rejected.total())?;
    d.set_item("foreign", report.foreign)?;
    d.set_item("lost", report.lost)?;
    d.set_item("repeated", report.repeated)?;
    d.set_item("local", report.local.to_string())?;
    d.set_item("t", log.t)?;
    d.set_item("u", log.applied)?;
    d.set_item("compute_us", log.compute_us)?;
    Ok(d)
}

/// Play `scenario`'s plant as a rig against the controller at `controller`
/// (`flexlink rig`, or `serve` in another process or thread). With `lockstep` (the
/// default) the result equals `Scenario.run()` bit for bit; otherwise the rig runs on
/// the wall clock with `loss` and `latency_us`. Returns a `RunResult`.
#[pyfunction]
#[pyo3(signature = (scenario, controller, lockstep = true, duration_s = None, loss = 0.0, latency_us = 0, seed = 1))]
#[allow(clippy::too_many_arguments)]
pub fn emulate_rig(
    py: Python<'_>,
    scenario: &PyScenario,
    controller: &str,
    lockstep: bool,
    duration_s: Option<f64>,
    loss: f64,
    latency_us: u64,
    seed: u64,
) -> PyResult<PyRunResult> {
    let controller = address("controller", controller)?;
    if lockstep && (loss > 0.0 || latency_us > 0) {
        return Err(PyValueError::new_err(
            "`loss` and `latency_us` need lockstep=False",
        ));
    }
    let s = scenario.inner.clone();
    let cfg = EmulateConfig {
        controller,
        duration_s,
        answer_timeout: Duration::from_secs(5),
        bind: None,
    };
    cfg.validate().map_err(rig_error)?;
    let paced = PacedConfig {
        loss,
        latency_us,
        faults: Vec::new(),
        seed,
    };
    paced.validate().map_err(rig_error)?;
    let traj = interruptible(py, false, move || {
        let mut traj = Trajectory::default();
        let outcome = if lockstep {
            emulate(&s, &cfg, &mut traj)
        } else {
            emulate_paced(&s, &cfg, &paced, &mut traj, &mut PacedTiming::default())
        };
        outcome.map(|()| traj)
    })?
    .map_err(rig_error)?;
    let scenario = &scenario.inner;
    let report = RunReport::new(scenario, &traj, None);
    PyRunResult::new(
        scenario,
        RunOutcome {
            trajectory: traj,
            nominal: None,
            report,
        },
    )
}
