//! A TUNE.toml: the parameters and their ranges, the objective, the constraints and
//! where candidates are judged, read and resolved (the scenario and condition files).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::conditions::{Conditions, MAX_CONDITIONS};
use super::error::{TuneError, spec_error};
use crate::scenario::{MAX_SCENARIO_BYTES, Scenario, read_scenario_text, read_text_file};
use crate::studies::compare::merge;

/// Largest budget of candidate evaluations.
pub const MAX_BUDGET: usize = 100_000;
/// Most tuned parameters.
pub const MAX_PARAMS: usize = 32;

/// How a parameter's range is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Uniformly.
    #[default]
    Linear,
    /// Uniformly in its logarithm (a weight over decades).
    Log,
}

/// A `[[param]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    /// A dotted scenario key, with an index into an array (`ampc.q_weights[1]`).
    pub key: String,
    /// `[lo, hi]`.
    pub range: [f64; 2],
    /// `linear` or `log`.
    #[serde(default)]
    pub scale: Scale,
}

/// How an objective term aggregates over the conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Over {
    /// The mean over the conditions.
    #[default]
    Mean,
    /// The worst (largest) one.
    Max,
}

/// An `[[objective]]` term: `weight * metric`, aggregated `over` the conditions.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// A key of `metrics.json`.
    pub metric: String,
    /// Its weight.
    #[serde(default = "one")]
    pub weight: f64,
    /// `mean` or `max`.
    #[serde(default)]
    pub over: Over,
}

fn one() -> f64 {
    1.0
}

/// A `[[constraint]]`: every condition's metric within `[min, max]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// A key of `metrics.json`.
    pub metric: String,
    /// Upper bound.
    pub max: Option<f64>,
    /// Lower bound.
    pub min: Option<f64>,
    /// The conditions it applies to, by built-in name, file name or label (every
    /// condition when empty).
    #[serde(default)]
    pub conditions: Vec<String>,
}

/// A TUNE.toml.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// A scenario path (read by the caller into `scenario_table`) or an inline table.
    pub scenario: toml::Value,
    /// The scenario's table, resolved.
    #[serde(skip)]
    pub scenario_table: toml::Table,
    /// The parameters.
    pub param: Vec<Param>,
    /// The objective terms.
    pub objective: Vec<Objective>,
    /// The constraints.
    #[serde(default)]
    pub constraint: Vec<Constraint>,
    /// Where candidates are judged; `nominal` alone without the table.
    #[serde(default = "Conditions::absent")]
    pub conditions: Conditions,
}

impl TuneSpec {
    /// Read a TUNE.toml and resolve it: the scenario (a path relative to the spec's
    /// folder, else to the working folder, or an inline table) and the condition files.
    pub fn read(path: &Path) -> Result<TuneSpec, TuneError> {
        let shown = path.display().to_string();
        let text = read_text_file(path, MAX_SCENARIO_BYTES)
            .map_err(|e| spec_error(&shown, format!("cannot read the tune spec: {e}")))?;
        Self::parse(&text, path.parent(), &shown)
    }

    /// A TUNE.toml's `text`, resolved: its paths relative to `folder` where a file is
    /// there, else to the working folder; `shown` names the text in errors.
    pub fn parse(text: &str, folder: Option<&Path>, shown: &str) -> Result<TuneSpec, TuneError> {
        let mut spec: TuneSpec =
            toml::from_str(text).map_err(|e| spec_error(shown, e.to_string().trim()))?;
        let beside = |p: &str| match folder.map(|f| f.join(p)) {
            Some(near) if near.exists() => near,
            _ => PathBuf::from(p),
        };
        let scenario_error = |source| TuneError::Scenario {
            condition: "none".into(),
            source,
        };
        let read = |p: &str| {
            let text = read_scenario_text(&beside(p)).map_err(scenario_error)?;
            Scenario::parse_table(&text).map_err(scenario_error)
        };
        let shape = || {
            spec_error(
                "scenario",
                "a path to a scenario file, a list of them (merged in order, as compare \
                 merges a controller over its base), or an inline [scenario] table",
            )
        };
        spec.scenario_table = match &spec.scenario {
            toml::Value::String(p) => read(p)?,
            toml::Value::Array(paths) if !paths.is_empty() && paths.len() <= MAX_CONDITIONS => {
                let mut t = toml::Table::new();
                for p in paths {
                    merge(&mut t, &read(p.as_str().ok_or_else(shape)?)?);
                }
                t
            }
            toml::Value::Table(t) => t.clone(),
            _ => return Err(shape()),
        };
        // The tuned scenario says so in its name, as an identified one does.
        let name = spec
            .scenario_table
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("scenario");
        let tuned = format!("{name} (tuned)");
        spec.scenario_table
            .insert("name".into(), toml::Value::String(tuned));
        for f in spec.conditions.files.clone() {
            let file = beside(&f);
            let text = read_scenario_text(&file).map_err(|source| TuneError::Scenario {
                condition: f.clone(),
                source,
            })?;
            let name = file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or(f);
            spec.conditions.file_texts.push((name, text));
        }
        Ok(spec)
    }
}
