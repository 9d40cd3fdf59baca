//! `flexlink compare`: every controller under every condition, on equal terms.

use std::path::PathBuf;

use flexlink::output::OutputDir;
use flexlink::studies::compare::{self, Entry};

use crate::say;
use crate::terminal::{Failure, emit, invalid, progress_bar};

/// Flags of `flexlink compare`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// Add a controller: a scenario file with `[controller]` (and `[ampc]`, `[ism]`
    /// as needed), merged over the common base; its `name` labels the rows.
    #[arg(long = "controller", value_name = "FILE")]
    controllers: Vec<PathBuf>,
    /// Add a condition: a scenario file (plant, model, disturbances, estimator,
    /// actuator) merged over the base before the controller.
    #[arg(long = "condition", value_name = "FILE")]
    conditions: Vec<PathBuf>,
    /// Use only the given files on each axis that has some (no built-in entries).
    #[arg(long)]
    only: bool,
    /// Output directory.
    #[arg(long, default_value = "flexlink-compare")]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// One axis of the matrix: `files` read and parsed, then `compare::axis`.
fn entries(files: &[PathBuf], defaults: Vec<Entry>, only: bool) -> Result<Vec<Entry>, Failure> {
    let given = files
        .iter()
        .map(|f| {
            let text = flexlink::scenario::read_scenario_text(f).map_err(invalid)?;
            Entry::parse(&f.display().to_string(), &text).map_err(invalid)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(compare::axis(defaults, given, only))
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (builtin_controllers, builtin_conditions) = compare::defaults();
    let controllers = entries(&args.controllers, builtin_controllers, args.only)?;
    let conditions = entries(&args.conditions, builtin_conditions, args.only)?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let bar = progress_bar((controllers.len() * conditions.len()) as u64, "compare");
    let comparison =
        compare::run(compare::BASE, &controllers, &conditions, &|| bar.inc(1)).map_err(invalid)?;
    bar.finish_and_clear();
    let md =
        flexlink_report::compare::write(&args.figures.report(&dir), &comparison, !args.no_plots)
            .map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", args.out.display())
}
