//! Reports: CSV trajectories, JSON metrics, Markdown tables and figures.
//!
//! A run's files are written through one [`OutputDir`], which makes them appear
//! together or not at all (see [`output_dir`]).

pub mod compare;
pub mod describe;
pub mod gif;
pub mod html;
pub mod motion;
pub mod output_dir;
pub mod plot;
pub mod run;

pub use output_dir::OutputDir;

use thiserror::Error;

use crate::model::FlexibleLink;
use crate::sim::Trajectory;

#[derive(Debug, Error)]
pub enum ReportError {
    #[error("cannot write `{path}`: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot draw figure `{path}`: {reason}")]
    Plot { path: String, reason: String },
    #[error("cannot encode `{path}`: {reason}")]
    Encode { path: String, reason: String },
    #[error("another flexlink run is writing `{path}`; wait for it or choose another --out")]
    Busy { path: String },
}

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

/// The state columns of `trajectory.csv`, in its order, as `(name, state index)`:
/// `theta, q, theta_dot, q_dot` (the first mode), then the other modes and their rates.
pub fn state_columns(plant: &FlexibleLink) -> Vec<(String, usize)> {
    let p = plant.n_modes() + 1;
    let names = plant.state_names();
    let mut columns: Vec<(String, usize)> = ["theta", "q", "theta_dot", "q_dot"]
        .into_iter()
        .zip([0, 1, p, p + 1])
        .map(|(n, i)| (n.to_string(), i))
        .collect();
    columns.extend((2..p).chain(p + 2..2 * p).map(|i| (names[i].clone(), i)));
    columns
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

/// `text` safe to print on a terminal: control characters (escape sequences, bells,
/// carriage returns) are shown escaped instead of acting, and a very long text is cut.
pub fn printable(text: &str) -> String {
    const MAX_CHARS: usize = 2000;
    let mut out = String::with_capacity(text.len().min(4 * MAX_CHARS));
    for (i, c) in text.chars().enumerate() {
        if i == MAX_CHARS {
            out.push_str(&format!("… ({} bytes in all)", text.len()));
            break;
        }
        if c.is_control() && c != '\n' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}
