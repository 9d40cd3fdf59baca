//! One file per command: each converts its flags, calls the core and the report, and
//! says what it wrote.

pub mod animate;
pub mod bench;
pub mod check;
pub mod compare;
pub mod fmu;
pub mod montecarlo;
pub mod paper;
pub mod run;
pub mod sdk;
pub mod simulate;
pub mod sweep;

use std::path::PathBuf;

use crate::terminal::{Failure, invalid};

/// `(name, text)` of the scenario files, or of the built-in `defaults` if none are given.
pub fn read_scenarios(
    files: &[PathBuf],
    defaults: &[(&str, &str)],
) -> Result<Vec<(String, String)>, Failure> {
    if files.is_empty() {
        return Ok(defaults
            .iter()
            .map(|(name, text)| (name.to_string(), text.to_string()))
            .collect());
    }
    files
        .iter()
        .map(|f| {
            flexlink::scenario::read_scenario_text(f)
                .map(|t| (f.display().to_string(), t))
                .map_err(invalid)
        })
        .collect()
}
