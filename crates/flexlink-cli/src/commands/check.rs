//! `flexlink check`: validate a scenario and print what it resolves to.

use std::path::PathBuf;

use flexlink::scenario::{Scenario, Setting};
use flexlink_report::printable;

use crate::say;
use crate::terminal::{Failure, emit, invalid};

/// Flags of `flexlink check`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// `KEY=VALUE`: set a dotted scenario key before validation, as `flexlink run --set`
    /// does (repeat for several; later ones win), to check the scenario you are about to
    /// run. Example: --set ampc.np=500
    #[arg(long = "set", value_name = "KEY=VALUE")]
    settings: Vec<Setting>,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (scenario, _) =
        Scenario::from_path_with(&args.scenario, &args.settings).map_err(invalid)?;
    say!("scenario `{}` is valid", printable(&scenario.name))?;
    for w in scenario.warnings() {
        eprintln!("warning: {}", printable(&w));
    }
    emit(&flexlink_report::describe::resolved(&scenario))
}
