//! `flexlink check`: validate a scenario and print what it resolves to.

use std::path::{Path, PathBuf};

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
    /// A first log from the arm (CSV: `t`, `u` and the scenario's channels, as
    /// `identify` reads it): check its sample rate against `step_s`, the encoder's
    /// direction and the strain gauge's sign against the model. Exit 2 when it
    /// disagrees.
    #[arg(long, value_name = "LOG.csv")]
    log: Option<PathBuf>,
    /// The log's own column names for flexlink's: `encoder=theta,strain=alpha,u=volts`.
    #[arg(long, default_value = "", requires = "log")]
    columns: String,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (scenario, _) =
        Scenario::from_path_with(&args.scenario, &args.settings).map_err(invalid)?;
    say!("scenario `{}` is valid", printable(&scenario.name))?;
    for w in scenario.warnings() {
        eprintln!("warning: {}", printable(&w));
    }
    emit(&flexlink_report::describe::resolved(&scenario))?;
    match &args.log {
        Some(path) => check_log(&scenario, path, &args.columns),
        None => Ok(()),
    }
}

/// `--log`: what the first log says about the rate and the signs.
fn check_log(scenario: &Scenario, path: &Path, columns: &str) -> Result<(), Failure> {
    let channels =
        flexlink::identify::channel_names(scenario).map_err(crate::terminal::identify_failure)?;
    let log = super::read_log(path, &channels, columns)?;
    let check = flexlink::identify::check_log(scenario, &log)
        .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    emit(&flexlink_report::describe::log_check(&check))?;
    let problems = check.problems();
    if problems.is_empty() {
        return Ok(());
    }
    Err(invalid(format!(
        "{} disagrees with the scenario:\n  - {}",
        path.display(),
        problems.join("\n  - ")
    )))
}
