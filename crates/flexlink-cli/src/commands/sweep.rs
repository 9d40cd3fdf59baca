//! `flexlink sweep`: run scenarios over a grid of set keys and tabulate the metrics.

use std::path::PathBuf;

use flexlink::output::OutputDir;
use flexlink::studies::sweep::{self, SweepAxis};
use flexlink_report::study::{self, Study};

use super::read_scenarios;
use crate::say;
use crate::terminal::{Failure, emit, invalid, progress_bar};

/// Flags of `flexlink sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario files; none = the paper's three shipped cases.
    scenarios: Vec<PathBuf>,
    /// `KEY=V1,V2,...` with a dotted scenario key and TOML scalar values; repeat
    /// for a grid. Example: --set plant.damping_ratio=0,0.02,0.045,0.07
    #[arg(long = "set", required = true, value_name = "KEY=V1,V2,...")]
    axes: Vec<SweepAxis>,
    /// Output directory for sweep.csv and sweep.md.
    #[arg(long, default_value = "flexlink-sweep")]
    out: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let scenarios = read_scenarios(&args.scenarios, &flexlink::scenario::PAPER_SCENARIOS)?;
    let total = sweep::sweep_runs(scenarios.len(), &args.axes).map_err(invalid)?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let bar = progress_bar(total as u64, "sweep");
    let points = sweep::run(&scenarios, &args.axes, &|| bar.inc(1)).map_err(invalid)?;
    bar.finish_and_clear();
    let inputs: Vec<String> = args
        .axes
        .iter()
        .map(|a| {
            let values: Vec<String> = a.values.iter().map(|v| v.to_string()).collect();
            format!("`{}` set to {}", a.key, values.join(", "))
        })
        .chain(std::iter::once(format!(
            "{total} runs (every scenario at every point of the grid)"
        )))
        .collect();
    let md = study::write(
        &crate::report_dir(&dir),
        Study::Sweep,
        &points,
        &scenarios,
        &inputs,
    )
    .map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", args.out.display())
}
