//! `flexlink validate`: how well a scenario's model, as it is, reproduces a logged
//! experiment (the NRMSE fit per channel, as MATLAB's `compare` reports it), each
//! window from its own estimated initial state.

use std::path::PathBuf;

use flexlink::identify::{self, Criterion, IdentifySpec, InitialState, channel_names, parse_range};
use flexlink::output::OutputDir;
use flexlink::scenario::{Scenario, read_scenario_text};

use crate::say;
use crate::terminal::{Failure, identify_failure, invalid};

/// Flags of `flexlink validate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// The log: `t`, `u` and the scenario's channels (see `flexlink identify`).
    log: PathBuf,
    /// The model to check (its `[sensors]` name the log's channels).
    #[arg(long)]
    scenario: PathBuf,
    /// The log's own names for flexlink's: `encoder=theta,strain=alpha`.
    #[arg(long, default_value = "")]
    columns: String,
    /// The span of the log, `LO..HI` in seconds (the whole log by default).
    #[arg(long)]
    range: Option<String>,
    /// Split the span into this many windows, each from its own estimated initial state.
    #[arg(long, default_value_t = 1)]
    windows: usize,
    /// Where each window's initial state comes from: `auto`, `scenario`, `estimate`
    /// (the default for output error; the prediction-error filter estimates its own).
    #[arg(long)]
    initial_state: Option<InitialState>,
    /// What is compared: `output-error` (each window simulated from its initial
    /// state) or `prediction-error` (each measurement predicted --horizon samples ahead
    /// through the EKF on the scenario's channels; for closed-loop data).
    #[arg(long, default_value = "output-error")]
    criterion: String,
    /// Samples ahead of the prediction-error criterion (1 by default).
    #[arg(long)]
    horizon: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-validate")]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let text = read_scenario_text(&args.scenario).map_err(invalid)?;
    let table = Scenario::parse_table(&text).map_err(invalid)?;
    let scenario = Scenario::from_table(table.clone()).map_err(invalid)?;
    let channels = channel_names(&scenario).map_err(identify_failure)?;
    let log = super::read_log(&args.log, &channels, &args.columns)?;
    let criterion = Criterion::parse(&args.criterion, args.horizon).map_err(identify_failure)?;
    let range_s = args
        .range
        .as_deref()
        .map(parse_range)
        .transpose()
        .map_err(identify_failure)?;
    let spec = IdentifySpec::validation(criterion, range_s, args.windows, args.initial_state);
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let pred = identify::validate(&table, &log, &spec).map_err(identify_failure)?;
    let source = args.scenario.display().to_string();
    flexlink_report::identify::write_validation(
        &args.figures.report(&dir),
        &pred,
        spec.windows,
        &source,
        !args.no_plots,
    )
    .map_err(invalid)?;
    let path = dir.commit().map_err(invalid)?;
    let mut text = format!(
        "{source} on {} ({} samples, {} window(s)):\n",
        args.log.display(),
        pred.t.len(),
        spec.windows
    );
    for (c, name) in pred.names.iter().enumerate() {
        text.push_str(&format!(
            "  fit {name}: {:.1} % over the windows together, {:.1} % window by window (residual rms {:.3e} {})\n",
            pred.fit_percent[c], pred.window_fit_percent[c], pred.residual_rms[c], pred.units[c]
        ));
    }
    text.push_str(&format!("wrote {}", path.display()));
    say!("{text}")?;
    if spec.windows == 1 && pred.fit_percent.iter().any(|f| *f < 0.0) {
        let span = pred
            .t
            .last()
            .zip(pred.t.first())
            .map_or(0.0, |(b, a)| b - a);
        eprintln!(
            "hint: one window lets the simulation drift from the log over all {span:.1} s \
             (an integrating hub does); --windows N starts each of N windows from its own \
             estimated state, as flexlink identify's validation does"
        );
    }
    Ok(())
}
