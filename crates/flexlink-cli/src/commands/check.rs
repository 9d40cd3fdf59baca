//! `flexlink check`: validate a scenario and print what it resolves to.

use std::path::PathBuf;

use flexlink::scenario::Scenario;
use flexlink_report::printable;

use crate::say;
use crate::terminal::{Failure, emit, invalid};

/// Flags of `flexlink check`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    say!("scenario `{}` is valid", printable(&scenario.name))?;
    for w in scenario.warnings() {
        eprintln!("warning: {}", printable(&w));
    }
    emit(&flexlink_report::describe::resolved(&scenario))
}
