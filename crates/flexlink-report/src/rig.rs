//! A rig session's files (`flexlink rig`): the signals it logged (`trajectory.csv`,
//! `log.csv`), how the loop kept time and how it stopped (`timing.json`,
//! `safety.json`), and what the controller saw — the metrics of its state estimate (the
//! rig's true state is not known to it), the channels it read, the commands — as
//! `metrics.json`, figures and `report.html`.

use flexlink::control::Command;
use flexlink::rig::{Granted, LoopTiming, RigLog, ServeReport, StopReason};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

use crate::html::{figures, key_values, page, section};
use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError};

/// The estimate as a trajectory of the controller's model (or the measured state when
/// the rig sends the full state); `None` when there is neither (an experiment played
/// with `--play` on a rig's channels).
fn seen(scenario: &Scenario, log: &RigLog) -> Option<Trajectory> {
    let model = &scenario.model;
    let n = model.n_states();
    let m = log.names.len();
    let states: Vec<f64> = if log.n_estimate == n {
        log.estimates.clone()
    } else if m == n && scenario.measurement_names().is_empty() {
        log.y.clone()
    } else {
        return None;
    };
    let mut traj = Trajectory {
        n_states: n,
        ..Trajectory::default()
    };
    for (k, t) in log.t.iter().enumerate() {
        let x = &states[k * n..(k + 1) * n];
        let c = log.commands.get(k).copied().unwrap_or_default();
        let applied = Command {
            u_nom: log.applied[k] - c.u_ism,
            ..c
        };
        traj.push(*t, x, &applied, 0.0, model);
    }
    Some(traj)
}

/// Every file of a served session: `granted` is what the operating system granted the
/// loop (real-time priority, core).
pub fn session(
    out: &ReportDir,
    scenario: &Scenario,
    log: &RigLog,
    report: &ServeReport,
    granted: &Granted,
) -> Result<(), ReportError> {
    let columns = log.columns(&scenario.model);
    out.write("trajectory.csv", &crate::columns_csv(&columns)?)?;
    if !log.names.is_empty() {
        let log_columns = log.identify_columns(scenario.model.coefficients().actuator.unit);
        out.write("log.csv", &crate::columns_csv(&log_columns)?)?;
    }
    let timing = LoopTiming::of_server(log, report, scenario.settings.step_s, granted).to_json();
    out.write_json("timing.json", &timing)?;
    let safety = safety_json(log, report);
    out.write_json("safety.json", &safety)?;
    write(out, scenario, log, &timing, &safety)
}

/// `safety.json`: why the loop stopped, and for a limit which, when and by how much.
fn safety_json(log: &RigLog, report: &ServeReport) -> serde_json::Value {
    let (key, t_s, sample, value, limit) = match &report.stop {
        StopReason::Safety { trip, t_s, sample } => (
            Some(trip.reason.key()),
            Some(*t_s),
            Some(*sample),
            Some(trip.value),
            Some(trip.limit),
        ),
        _ => (
            None,
            log.t.last().copied(),
            log.t.len().checked_sub(1),
            None,
            None,
        ),
    };
    serde_json::json!({
        "reason": report.stop.describe(),
        "limit_key": key,
        "t_s": t_s,
        "sample": sample,
        "value": value,
        "limit": limit,
    })
}

/// `metrics.json`, the figures and `report.html` of a session; `timing` and `safety`
/// are what `timing.json` and `safety.json` hold.
fn write(
    out: &ReportDir,
    scenario: &Scenario,
    log: &RigLog,
    timing: &serde_json::Value,
    safety: &serde_json::Value,
) -> Result<(), ReportError> {
    let metrics = metrics_json(scenario, log)?;
    out.write_json("metrics.json", &metrics)?;
    if !log.t.is_empty() {
        save_figures(out, scenario, log)?;
    }
    let body = [
        section("stop", "How it stopped (safety.json)", &key_values(safety)),
        section("timing", "Timing (timing.json)", &key_values(timing)),
        section(
            "metrics",
            "Metrics of the estimate (metrics.json)",
            &key_values(&metrics),
        ),
        section("figures", "Figures", &figures(out)?),
    ]
    .concat();
    out.write(
        "report.html",
        page(out, &format!("flexlink rig: {}", scenario.name), &body).as_bytes(),
    )
}

/// `metrics.json` of a session: the metrics of the controller's estimate, or why none.
fn metrics_json(scenario: &Scenario, log: &RigLog) -> Result<serde_json::Value, ReportError> {
    Ok(match seen(scenario, log) {
        Some(traj) if !traj.is_empty() => {
            let m = scenario.metrics_of(&traj);
            let mut v = serde_json::to_value(m).map_err(|e| ReportError::Encode {
                path: "metrics.json".into(),
                reason: e.to_string(),
            })?;
            if let Some(o) = v.as_object_mut() {
                o.insert(
                    "computed_on".into(),
                    "the controller's state estimate".into(),
                );
            }
            v
        }
        _ => serde_json::json!({
            "computed_on": "nothing: the session had no state estimate",
            "samples": log.t.len(),
        }),
    })
}

/// The figures of a session: each channel, the applied command, the controller's step.
fn save_figures(out: &ReportDir, scenario: &Scenario, log: &RigLog) -> Result<(), ReportError> {
    let m = log.names.len();
    for (i, name) in log.names.iter().enumerate() {
        let y: Vec<f64> = (0..log.t.len()).map(|k| log.y[k * m + i]).collect();
        plot::save(
            out,
            &format!("rig_y_{name}"),
            &Figure {
                title: format!("What the rig measured: {name}"),
                y_label: name.clone(),
                y_log10: false,
                x_label: None,
                series: vec![line(name, &log.t, &y, 0, false)],
            },
        )?;
    }
    plot::save(
        out,
        "rig_u",
        &Figure {
            title: "The command the rig applied".to_string(),
            y_label: format!("u ({})", scenario.input_unit()),
            y_log10: false,
            x_label: None,
            series: vec![line("u", &log.t, &log.applied, 0, false)],
        },
    )?;
    plot::save(
        out,
        "rig_compute_us",
        &Figure {
            title: "The controller's step in the loop".to_string(),
            y_label: "compute (µs)".to_string(),
            y_log10: false,
            x_label: None,
            series: vec![line("compute", &log.t, &log.compute_us, 0, false)],
        },
    )?;
    Ok(())
}
