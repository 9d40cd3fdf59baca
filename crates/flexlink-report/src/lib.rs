//! Reports: CSV trajectories, JSON metrics, Markdown tables and figures.
//!
//! A run's files are written through one [`OutputDir`] (of the core crate), which makes
//! them appear together or not at all.

#![warn(missing_docs)]

pub mod compare;
pub mod describe;
pub mod gif;
pub mod html;
pub mod motion;
pub mod open_loop;
pub mod paper;
pub mod plot;
pub mod run;
pub mod study;

pub use flexlink::output::{OutputDir, ReportError, printable};

use flexlink::model::FlexibleLink;
use flexlink::sim::{Trajectory, state_columns};

fn to_csv(header: &[String], rows: impl Iterator<Item = Vec<f64>>) -> Result<Vec<u8>, ReportError> {
    let encode = |e: csv::Error| ReportError::Encode {
        path: "csv".to_string(),
        reason: e.to_string(),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(encode)?;
    // Shortest text that reads back to the same f64 (`{:?}`), into one reused buffer:
    // exact, and no String per field.
    let mut field = String::new();
    for row in rows {
        for v in &row {
            use std::fmt::Write;
            field.clear();
            let _ = write!(field, "{v:?}");
            w.write_field(&field).map_err(encode)?;
        }
        w.write_record(None::<&[u8]>).map_err(encode)?;
    }
    w.into_inner().map_err(|e| ReportError::Encode {
        path: "csv".to_string(),
        reason: e.to_string(),
    })
}

/// The closed-loop CSV: `t,theta,q,theta_dot,q_dot,u_nom,u_ism,u,disturbance,s`, then
/// `tip_deflection,energy,slack` and, for more than one mode, the other modes' columns.
pub fn closed_loop_csv(traj: &Trajectory, plant: &FlexibleLink) -> Result<Vec<u8>, ReportError> {
    let states = state_columns(plant);
    let (first, extra) = states.split_at(4);
    let mut header = vec!["t".to_string()];
    header.extend(first.iter().map(|(n, _)| n.clone()));
    header.extend(
        [
            "u_nom",
            "u_ism",
            "u",
            "disturbance",
            "s",
            "tip_deflection",
            "energy",
            "slack",
        ]
        .map(String::from),
    );
    header.extend(extra.iter().map(|(n, _)| n.clone()));
    // The estimate of theta, q_1 and their rates, in the model's layout.
    let pm = traj.n_estimate / 2;
    let estimated: Vec<usize> = if traj.n_estimate > 0 {
        vec![0, 1, pm, pm + 1]
    } else {
        Vec::new()
    };
    if !estimated.is_empty() {
        header.extend(["theta_hat", "q_hat", "theta_dot_hat", "q_dot_hat"].map(String::from));
    }
    let rows = (0..traj.len()).map(|k| {
        let x = traj.state(k);
        let mut row = vec![traj.t[k]];
        row.extend(first.iter().map(|&(_, i)| x[i]));
        row.extend([
            traj.u_nom[k],
            traj.u_ism[k],
            traj.u[k],
            traj.disturbance[k],
            traj.s[k],
            traj.tip_deflection[k],
            traj.energy[k],
            traj.slack[k],
        ]);
        row.extend(extra.iter().map(|&(_, i)| x[i]));
        let e = &traj.estimates[k * traj.n_estimate..(k + 1) * traj.n_estimate];
        row.extend(estimated.iter().map(|&i| e[i]));
        row
    });
    to_csv(&header, rows)
}

/// The open-loop CSV: `t`, the state columns (in `trajectory.csv`'s order), `tau`,
/// `tip_deflection`, `energy`.
pub fn open_loop_csv(traj: &Trajectory, plant: &FlexibleLink) -> Result<Vec<u8>, ReportError> {
    let states = state_columns(plant);
    let mut header = vec!["t".to_string()];
    header.extend(states.iter().map(|(n, _)| n.clone()));
    header.extend(["tau", "tip_deflection", "energy"].map(String::from));
    let rows = (0..traj.len()).map(|k| {
        let x = traj.state(k);
        let mut row = vec![traj.t[k]];
        row.extend(states.iter().map(|&(_, i)| x[i]));
        row.extend([traj.u[k], traj.tip_deflection[k], traj.energy[k]]);
        row
    });
    to_csv(&header, rows)
}

/// Format an optional number for a Markdown table ("never" for a settling time that
/// never came).
pub fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "never".to_string(), |x| format!("{x:.digits$}"))
}

/// Format an optional quantity with its unit, or "never".
pub fn fmt_opt_unit(v: Option<f64>, digits: usize, unit: &str) -> String {
    v.map_or_else(|| "never".to_string(), |x| format!("{x:.digits$} {unit}"))
}
