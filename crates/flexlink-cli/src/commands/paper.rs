//! `flexlink paper`: reproduce the paper's Table 3 and figures, and the robustness study.

use std::path::PathBuf;

use flexlink::output::OutputDir;
use flexlink_report::paper::PaperError;

use crate::say;
use crate::terminal::{Failure, emit, failed, invalid, progress_bar};

/// Flags of `flexlink paper`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// Output directory.
    #[arg(long, default_value = "flexlink-paper")]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
    /// Modal damping ratio of plant and model (the paper does not give it; the
    /// shipped scenarios use 0.045).
    #[arg(long, allow_hyphen_values = true)]
    damping_ratio: Option<f64>,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    if let Some(xi) = args.damping_ratio
        && !(xi.is_finite() && xi >= 0.0)
    {
        return Err(invalid(format!(
            "--damping-ratio must be a non-negative finite number, got {xi:?}"
        )));
    }
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let total = flexlink::studies::paper::total_study_steps().map_err(failed)?;
    let bar = progress_bar(total, "paper");
    let summary = flexlink_report::paper::write(
        &args.figures.report(&dir),
        !args.no_plots,
        args.damping_ratio,
        &|n| bar.inc(n),
    )
    .map_err(|e| match e {
        // An output that cannot be written is the user's directory: exit 2.
        PaperError::Report(e) => invalid(e),
        PaperError::Study(e) => failed(e),
    })?;
    bar.finish_and_clear();
    dir.commit().map_err(invalid)?;
    emit(&summary)?;
    say!("wrote {}", args.out.display())
}
