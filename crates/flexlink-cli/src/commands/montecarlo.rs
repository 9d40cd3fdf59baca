//! `flexlink montecarlo`: random plant (or controller) parameters, the distribution of
//! every metric.

use std::path::PathBuf;

use flexlink::output::OutputDir;
use flexlink::studies::sweep::{self, MAX_STUDY_RUNS, RandomAxis};
use flexlink_report::study::{self, Study};

use super::read_scenarios;
use crate::say;
use crate::terminal::{Failure, emit, invalid, progress_bar};

/// Flags of `flexlink montecarlo`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario files; none = the paper's case 3 (Np = 2000).
    scenarios: Vec<PathBuf>,
    /// `KEY=LO..HI` or `KEY=CENTER+-PCT%`; repeat for several keys. Example:
    /// --vary plant.rigid_inertia=0.13+-20%
    #[arg(long = "vary", required = true, value_name = "KEY=RANGE")]
    axes: Vec<RandomAxis>,
    /// Number of random samples per scenario.
    #[arg(long, default_value_t = 100)]
    samples: usize,
    /// Seed of the random draws (ChaCha8): the same seed gives the same study.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory for montecarlo.csv and montecarlo.md.
    #[arg(long, default_value = "flexlink-montecarlo")]
    out: PathBuf,
}

/// A range end as a reader wants it: 0.10400000000000001 is 0.104.
fn short(v: f64) -> String {
    let s = format!("{v:.10}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let samples = args.samples;
    if samples == 0 || samples > MAX_STUDY_RUNS {
        return Err(invalid(format!(
            "--samples must be in 1..={MAX_STUDY_RUNS}, got {samples}"
        )));
    }
    let scenarios = read_scenarios(&args.scenarios, &flexlink::scenario::PAPER_SCENARIOS[2..])?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let bar = progress_bar((scenarios.len() * samples) as u64, "monte carlo");
    let points = sweep::monte_carlo(&scenarios, &args.axes, samples, args.seed, &|| bar.inc(1))
        .map_err(invalid)?;
    bar.finish_and_clear();
    let mut inputs: Vec<String> = args
        .axes
        .iter()
        .map(|a| {
            format!(
                "`{}` drawn uniformly in [{}, {}] on the plant (the controller's model stays nominal)",
                a.key,
                short(a.lo),
                short(a.hi)
            )
        })
        .collect();
    inputs.push(format!(
        "{samples} draws per scenario, seed {} (ChaCha8; draw i from stream i)",
        args.seed
    ));
    let md = study::write(
        &crate::report_dir(&dir),
        Study::MonteCarlo,
        &points,
        &scenarios,
        &inputs,
    )
    .map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", args.out.display())
}
