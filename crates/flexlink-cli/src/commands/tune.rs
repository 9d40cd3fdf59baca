//! `flexlink tune`: find the scenario's parameters (controller weights, gains) that meet
//! a specification across a set of conditions, with CMA-ES; writes tuned.toml,
//! tune.json, figures and report.html.

use std::path::PathBuf;
use std::time::Instant;

use flexlink::output::OutputDir;
use flexlink::tune::{Problem, TuneSpec, tune};

use crate::say;
use crate::terminal::{Failure, failed, invalid, progress_bar};

/// Flags of `flexlink tune`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// The specification (TOML): `scenario`, `[[param]]`, `[[objective]]`,
    /// `[[constraint]]`, `[conditions]` (see docs/tune.md).
    spec: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "flexlink-tune")]
    out: PathBuf,
    /// Candidate evaluations (each runs every condition), 1 to 100 000.
    #[arg(long, default_value_t = 200,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new()
              .range(1..=flexlink::tune::MAX_BUDGET as u64))]
    budget: usize,
    /// Seed of CMA-ES.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads evaluating a generation's candidates (every core by default); the
    /// result does not depend on it.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    workers: Option<usize>,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let spec = TuneSpec::read(&args.spec).map_err(invalid)?;
    let problem = Problem::new(spec).map_err(invalid)?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.workers.unwrap_or(0))
        .build()
        .map_err(failed)?;
    let bar = progress_bar(args.budget as u64, "candidates");
    let started = Instant::now();
    let tuned = pool
        .install(|| tune(&problem, args.budget, args.seed, &|| bar.inc(1)))
        .map_err(invalid)?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    flexlink_report::tune::write(
        &args.figures.report(&dir),
        &problem,
        &tuned,
        seconds,
        !args.no_plots,
    )
    .map_err(invalid)?;
    let path = dir.commit().map_err(invalid)?;
    // Each objective with its unit, and why it is infeasible when it is.
    let judged = |e: &flexlink::tune::Evaluation| match (&e.reason, e.feasible) {
        (_, true) => "feasible".to_string(),
        (Some(why), false) => format!("INFEASIBLE: {why}"),
        (None, false) => "INFEASIBLE".to_string(),
    };
    let unit = problem.objective_unit();
    let mut text = format!(
        "{} evaluations in {seconds:.1} s; best objective {:.6} {unit} ({}), start {:.6} {unit} ({}):\n",
        tuned.history.len(),
        tuned.best.evaluation.objective,
        judged(&tuned.best.evaluation),
        tuned.start.evaluation.objective,
        judged(&tuned.start.evaluation),
    );
    for ((k, v), (_, v0)) in tuned
        .best
        .evaluation
        .params
        .iter()
        .zip(&tuned.start.evaluation.params)
    {
        text.push_str(&format!("  {k:<28} {v:>14.6e}   (start {v0:.6e})\n"));
    }
    text.push_str(&flexlink_report::tune::nearby_sentence(&tuned));
    text.push_str(&format!("\nwrote {}", path.display()));
    say!("{text}")?;
    Ok(())
}
