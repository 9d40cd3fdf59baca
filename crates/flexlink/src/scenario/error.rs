//! The errors of loading and running a scenario, and the helpers that name the field.

use thiserror::Error;

use crate::control::ControlError;
use crate::model::ModelError;
use crate::sim::SimError;

/// Why a scenario could not be loaded.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario `{path}`: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not TOML of the scenario's shape.
    #[error("malformed scenario: {0}")]
    Parse(String),
    /// A field's value is not acceptable.
    #[error("invalid scenario field `{field}`: {reason}")]
    Invalid {
        /// The dotted TOML key.
        field: String,
        /// Why.
        reason: String,
    },
}

pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Prefix a model or controller error's field with the scenario table it came from.
pub(super) fn model_error(table: &str, e: ModelError) -> ScenarioError {
    match e {
        ModelError::InvalidParameter { name, reason } => invalid(format!("{table}.{name}"), reason),
        other => invalid(table, other.to_string()),
    }
}

pub(super) fn control_error(table: &str, e: ControlError) -> ScenarioError {
    match e {
        ControlError::InvalidConfig { field, reason } => invalid(field.in_table(table), reason),
        other => invalid(table, other.to_string()),
    }
}

/// A parse error's message, each line cut short: a 2 MB line is no help in a message.
pub(crate) fn parse_error(e: impl std::fmt::Display) -> ScenarioError {
    const MAX_LINE: usize = 400;
    let lines: Vec<String> = e
        .to_string()
        .lines()
        .map(|l| match l.char_indices().nth(MAX_LINE) {
            None => in_user_terms(l),
            Some((cut, _)) => format!("{}…", in_user_terms(&l[..cut])),
        })
        .collect();
    ScenarioError::Parse(lines.join("\n"))
}

/// The parser's Rust vocabulary (`expected usize`, `expected struct PlantSpec`) in the
/// words of a scenario file.
fn in_user_terms(line: &str) -> String {
    let mut out = line.to_string();
    for (rust, user) in [
        (
            "invalid type: map, expected a sequence",
            "expected an array of tables (written [[table]]), got one table ([table])",
        ),
        ("expected usize", "expected a whole number"),
        ("expected u64", "expected a whole number"),
        ("expected u32", "expected a whole number"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a sequence", "expected an array"),
        ("invalid type: map", "invalid type: a table"),
        ("invalid type: sequence", "invalid type: an array"),
        ("floating point `", "number `"),
    ] {
        out = out.replace(rust, user);
    }
    // `expected struct PlantSpec` and its kin: a table.
    while let Some(at) = out.find("expected struct ") {
        let name_end = out[at + 16..]
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .map_or(out.len(), |k| at + 16 + k);
        out.replace_range(at..name_end, "expected a table");
    }
    out
}

pub(super) fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be finite, got {v:?}")))
    }
}

pub(super) fn non_negative(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if finite(field, v)? < 0.0 {
        return Err(invalid(field, format!("must not be negative, got {v:?}")));
    }
    Ok(v)
}

/// Why a scenario run failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// The controller stack could not be built.
    #[error("cannot build the controller: {0}")]
    Controller(#[from] ControlError),
    /// The simulation stopped early.
    #[error(transparent)]
    Sim(#[from] SimError),
}
