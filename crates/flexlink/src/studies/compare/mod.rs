//! The benchmark matrix: controllers × conditions on equal terms. Every cell is a
//! scenario, the common base with a condition merged over it and a controller merged
//! over that; all cells are validated before any runs, then run in parallel. The
//! result is the same whatever the thread count (rows in matrix order).

mod rows;

pub use rows::{csv, csv_of, json_rows};

use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use crate::metrics::Metrics;
use crate::scenario::{Scenario, ScenarioError};

/// Most cells one comparison may have (each keeps two signals for its figures).
pub const MAX_CELLS: usize = 2_000;

/// The common setup every cell starts from.
pub const BASE: &str = include_str!("../../../../../scenarios/compare/base.toml");

/// The built-in controllers: `(file name, TOML)`.
pub const CONTROLLERS: [(&str, &str); 7] = [
    (
        "ampc-stismc.toml",
        include_str!("../../../../../scenarios/compare/controllers/ampc-stismc.toml"),
    ),
    (
        "ampc-tuned.toml",
        include_str!("../../../../../scenarios/compare/controllers/ampc-tuned.toml"),
    ),
    (
        "ampc-quiet.toml",
        include_str!("../../../../../scenarios/compare/controllers/ampc-quiet.toml"),
    ),
    (
        "ampc.toml",
        include_str!("../../../../../scenarios/compare/controllers/ampc.toml"),
    ),
    (
        "lqr.toml",
        include_str!("../../../../../scenarios/compare/controllers/lqr.toml"),
    ),
    (
        "pd-strain.toml",
        include_str!("../../../../../scenarios/compare/controllers/pd-strain.toml"),
    ),
    (
        "shaped-pd.toml",
        include_str!("../../../../../scenarios/compare/controllers/shaped-pd.toml"),
    ),
];

/// The built-in conditions: `(file name, TOML)`.
pub const CONDITIONS: [(&str, &str); 6] = [
    (
        "nominal.toml",
        include_str!("../../../../../scenarios/compare/conditions/nominal.toml"),
    ),
    (
        "sine-disturbance.toml",
        include_str!("../../../../../scenarios/compare/conditions/sine-disturbance.toml"),
    ),
    (
        "inertia-mismatch.toml",
        include_str!("../../../../../scenarios/compare/conditions/inertia-mismatch.toml"),
    ),
    (
        "tip-payload.toml",
        include_str!("../../../../../scenarios/compare/conditions/tip-payload.toml"),
    ),
    (
        "torque-limit.toml",
        include_str!("../../../../../scenarios/compare/conditions/torque-limit.toml"),
    ),
    (
        "noisy-sensors-ekf.toml",
        include_str!("../../../../../scenarios/compare/conditions/noisy-sensors-ekf.toml"),
    ),
];

/// Why a comparison cannot start (exit code 2 in the CLI).
#[derive(Debug, Error)]
pub enum CompareError {
    /// A controller or condition file does not parse.
    #[error("`{file}`: {source}")]
    File {
        /// The file's name.
        file: String,
        /// What is wrong with it.
        source: ScenarioError,
    },
    /// A cell of the matrix is not a valid scenario.
    #[error("controller `{controller}` under condition `{condition}`: {source}")]
    Cell {
        /// The controller's file.
        controller: String,
        /// The condition's file.
        condition: String,
        /// The validation error.
        source: ScenarioError,
    },
    /// Too many cells, or none.
    #[error("{reason}")]
    Size {
        /// What is wrong with the size.
        reason: String,
    },
}

/// A controller or a condition: its label (the file's `name`, else the file name) and
/// its table.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The file it came from.
    pub file: String,
    /// What rows and figures call it.
    pub label: String,
    table: toml::Table,
}

impl Entry {
    /// Its table (without `name`): merged over a scenario.
    pub fn table(&self) -> &toml::Table {
        &self.table
    }

    /// Parse `(file, text)`.
    pub fn parse(file: &str, text: &str) -> Result<Entry, CompareError> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| CompareError::File {
            file: file.to_string(),
            source: crate::scenario::parse_error(e),
        })?;
        let label = match table.remove("name") {
            Some(toml::Value::String(s)) => s,
            Some(_) => {
                return Err(CompareError::File {
                    file: file.to_string(),
                    source: ScenarioError::Invalid {
                        field: "name".into(),
                        reason: "must be a string".into(),
                    },
                });
            }
            None => file.trim_end_matches(".toml").to_string(),
        };
        Ok(Entry {
            file: file.to_string(),
            label,
            table,
        })
    }
}

/// Merge `over` into `base`: tables key by key (recursively), anything else replaced.
pub fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (key, value) in over {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// The scenario of one cell: base, then the condition, then the controller.
pub fn cell_scenario(
    base: &toml::Table,
    controller: &Entry,
    condition: &Entry,
) -> Result<Scenario, CompareError> {
    let mut table = base.clone();
    merge(&mut table, &condition.table);
    merge(&mut table, &controller.table);
    table.insert(
        "name".into(),
        format!("{} · {}", controller.label, condition.label).into(),
    );
    Scenario::from_table(table).map_err(|source| CompareError::Cell {
        controller: controller.file.clone(),
        condition: condition.file.clone(),
        source,
    })
}

/// One cell's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// `controller.kind` of the cell's controller.
    pub controller: String,
    /// The controller's label.
    pub label: String,
    /// The condition's label.
    pub condition: String,
    /// The metrics, or why the run has none (it diverged or failed), on one line.
    pub metrics: Result<Metrics, String>,
    /// Time (s), hub angle (rad), tip deflection (m) and applied torque (N m) of the
    /// run, for the figures (empty if it failed).
    #[serde(skip)]
    pub t: Vec<f64>,
    #[serde(skip)]
    /// Hub angle (rad).
    pub theta: Vec<f64>,
    #[serde(skip)]
    /// Tip deflection (m).
    pub tip: Vec<f64>,
    #[serde(skip)]
    /// Applied torque (N m).
    pub u: Vec<f64>,
    #[serde(skip)]
    /// The hub-angle setpoint in force (rad).
    pub theta_ref: Vec<f64>,
}

/// The matrix, controllers outer, conditions inner.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Every cell, in order (controller 0 under every condition, then controller 1…).
    pub cells: Vec<Cell>,
    /// The controllers' labels, in order.
    pub controllers: Vec<String>,
    /// The conditions' labels, in order.
    pub conditions: Vec<String>,
    /// Per controller, how its gains were chosen (under the first condition).
    pub tuning: Vec<(String, Vec<String>)>,
    /// The hub-angle setpoint of the base (rad).
    pub theta_ref: f64,
}

/// Run every controller under every condition; `tick` counts finished cells.
pub fn run(
    base: &str,
    controllers: &[Entry],
    conditions: &[Entry],
    tick: &(dyn Fn() + Sync),
) -> Result<Comparison, CompareError> {
    let cells = controllers.len().saturating_mul(conditions.len());
    if cells == 0 || cells > MAX_CELLS {
        return Err(CompareError::Size {
            reason: format!(
                "{} controllers × {} conditions: the matrix must have 1..={MAX_CELLS} cells",
                controllers.len(),
                conditions.len()
            ),
        });
    }
    let base = Entry::parse("base", base)?.table;
    let scenarios: Vec<Scenario> = (0..cells)
        .into_par_iter()
        .map(|i| {
            cell_scenario(
                &base,
                &controllers[i / conditions.len()],
                &conditions[i % conditions.len()],
            )
        })
        .collect::<Result<_, _>>()?;
    let cells: Vec<Cell> = scenarios
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let cell = run_cell(
                s,
                &controllers[i / conditions.len()],
                &conditions[i % conditions.len()],
            );
            tick();
            cell
        })
        .collect();
    let tuning = controllers
        .iter()
        .enumerate()
        .map(|(c, entry)| {
            let s = &scenarios[c * conditions.len()];
            (entry.label.clone(), s.controller_choice.tuning.clone())
        })
        .collect();
    Ok(Comparison {
        cells,
        controllers: controllers.iter().map(|c| c.label.clone()).collect(),
        conditions: conditions.iter().map(|c| c.label.clone()).collect(),
        tuning,
        theta_ref: scenarios[0].reference.theta_rad,
    })
}

fn run_cell(scenario: &Scenario, controller: &Entry, condition: &Entry) -> Cell {
    let outcome = scenario.run(&mut |_| {});
    let (metrics, t, theta, tip, u) = match outcome {
        Ok(traj) => {
            let metrics = scenario.metrics_of(&traj);
            let theta = traj.theta();
            (Ok(metrics), traj.t, theta, traj.tip_deflection, traj.u)
        }
        Err(e) => (
            Err(e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        ),
    };
    Cell {
        controller: scenario.controller_choice.name().to_string(),
        label: controller.label.clone(),
        condition: condition.label.clone(),
        metrics,
        theta_ref: t.iter().map(|t| scenario.theta_reference_at(*t)).collect(),
        t,
        theta,
        tip,
        u,
    }
}

/// The built-in controllers and conditions, parsed.
pub fn defaults() -> (Vec<Entry>, Vec<Entry>) {
    let parse = |list: &[(&str, &str)]| -> Vec<Entry> {
        list.iter()
            .map(|(f, t)| Entry::parse(f, t).expect("the built-in matrix parses"))
            .collect()
    };
    (parse(&CONTROLLERS), parse(&CONDITIONS))
}

/// One axis of the matrix: the built-in entries (unless `only` and some are `given`),
/// then the given ones, in order. What `--only` means for the CLI and Python alike.
pub fn axis(builtin: Vec<Entry>, given: Vec<Entry>, only: bool) -> Vec<Entry> {
    let mut entries = if only && !given.is_empty() {
        Vec::new()
    } else {
        builtin
    };
    entries.extend(given);
    entries
}
