//! Reports: CSV trajectories, JSON metrics, Markdown tables and figures.
//!
//! A run's files are written through one [`ReportDir`]: the core's output folder (its
//! files appear together or not at all) with the figures' style and the command line
//! the pages quote.

#![warn(missing_docs)]

pub mod compare;
pub mod describe;
pub mod excite;
pub mod gif;
pub mod html;
pub mod identify;
pub mod motion;
pub mod open_loop;
pub mod paper;
pub mod plot;
mod report_dir;
pub mod rig;
pub mod run;
pub mod study;
pub mod tune;

pub use flexlink::output::{ReportError, printable};
pub use report_dir::ReportDir;

use flexlink::model::FlexibleLink;
use flexlink::sim::{Column, Trajectory, closed_loop_columns, open_loop_columns};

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

/// The closed-loop CSV: the columns of [`closed_loop_columns`] (`t,theta,q,theta_dot,
/// q_dot,u_nom,u_ism,u,disturbance,s,tip_deflection,energy,slack`, the other modes, the
/// estimates).
pub fn closed_loop_csv(traj: &Trajectory, plant: &FlexibleLink) -> Result<Vec<u8>, ReportError> {
    columns_csv(&closed_loop_columns(traj, plant))
}

/// The open-loop CSV: the columns of [`open_loop_columns`] (`t`, the states, `tau`,
/// `tip_deflection`, `energy`).
pub fn open_loop_csv(traj: &Trajectory, plant: &FlexibleLink) -> Result<Vec<u8>, ReportError> {
    columns_csv(&open_loop_columns(traj, plant))
}

/// Named columns of equal length as CSV, one row per sample.
pub fn columns_csv(columns: &[Column]) -> Result<Vec<u8>, ReportError> {
    let header: Vec<String> = columns.iter().map(|c| c.name.clone()).collect();
    let rows = columns.first().map_or(0, |c| c.values.len());
    to_csv(
        &header,
        (0..rows).map(|k| columns.iter().map(|c| c.values[k]).collect()),
    )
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
