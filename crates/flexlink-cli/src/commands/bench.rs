//! `flexlink bench`: the speed figures of the README, measured on this machine.

use crate::bench::Part;
use crate::say;
use crate::terminal::{Failure, emit, failed};

/// Flags of `flexlink bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The parts to measure (all when none is named).
    #[arg(value_enum)]
    parts: Vec<Part>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Short measurements (a smoke test of every part in seconds; not for quoting).
    #[arg(long)]
    quick: bool,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let report = crate::bench::run(&args.parts, args.quick);
    if args.json {
        say!("{}", serde_json::to_string(&report).map_err(failed)?)
    } else {
        emit(&report.table())
    }
}
