//! `flexlink identify`: fit a scenario's parameters to a logged experiment (output error,
//! Levenberg–Marquardt), with standard errors, and write the identified scenario.

use std::path::PathBuf;
use std::time::Instant;

use flexlink::identify::{
    self, Criterion, Holdout, Identification, IdentifyRequest, IdentifySpec, InitialState,
    Prediction, channel_names, parse_range,
};
use flexlink::output::OutputDir;
use flexlink::scenario::{MAX_SCENARIO_BYTES, Scenario, read_scenario_text};

use crate::say;
use crate::terminal::{Failure, failed, identify_failure, invalid};

/// Flags of `flexlink identify`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// The log: a CSV with a header, columns `t` (s), `u` (the plant's input, N m or V)
    /// and the scenario's measurement channels (`encoder`, `strain`, ...).
    log: PathBuf,
    /// The model to fit: its preset, modes, actuator and `[sensors]`; the shipped
    /// `scenarios/quanser_rfl.toml` by default.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The keys to estimate, comma separated: any numeric scenario key
    /// (`plant.stiffness`, `plant.beam.ei`, `sensors.strain.gain`,
    /// `actuator.resistance_ohm`, ...), an array entry as `plant.stiffness[1]`.
    #[arg(long, value_delimiter = ',', required = true)]
    fit: Vec<String>,
    /// A second log (or the same one with --validate-range) on which the identified
    /// model's fit is reported.
    #[arg(long)]
    validate: Option<PathBuf>,
    /// The log's own names for flexlink's: `encoder=theta,strain=alpha,u=volts`.
    #[arg(long, default_value = "")]
    columns: String,
    /// The span of the log fitted, `LO..HI` in seconds (the whole log by default).
    #[arg(long)]
    range: Option<String>,
    /// The span of the validation log, `LO..HI` in seconds.
    #[arg(long, requires = "validate")]
    validate_range: Option<String>,
    /// Split the span into this many windows, each from its own estimated initial state.
    #[arg(long, default_value_t = 1)]
    windows: usize,
    /// Windows of the validation span; by default as many as give the fit's window
    /// length.
    #[arg(long, requires = "validate")]
    validate_windows: Option<usize>,
    /// Where each window's initial state comes from: `auto` (the scenario's for one
    /// window from the log's start, else estimated), `scenario`, `estimate`.
    #[arg(long, default_value = "auto")]
    initial_state: InitialState,
    /// What is minimized: `output-error` (each window simulated from its initial
    /// state) or `prediction-error` (each measurement predicted --horizon samples ahead
    /// through the EKF on the scenario's channels; for closed-loop data).
    #[arg(long, default_value = "output-error")]
    criterion: String,
    /// Samples ahead of the prediction-error criterion (1 by default).
    #[arg(long)]
    horizon: Option<usize>,
    /// Limit on model simulations of Levenberg–Marquardt.
    #[arg(long, default_value_t = identify::DEFAULT_MAX_EVALUATIONS)]
    max_evaluations: usize,
    /// Output directory.
    #[arg(long, default_value = "flexlink-identify")]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (text, source) = match &args.scenario {
        Some(p) => (
            read_scenario_text(p).map_err(invalid)?,
            p.display().to_string(),
        ),
        None => (
            identify::DEFAULT_SCENARIO_TOML.to_string(),
            "scenarios/quanser_rfl.toml (built in)".to_string(),
        ),
    };
    debug_assert!(text.len() as u64 <= MAX_SCENARIO_BYTES);
    let table = Scenario::parse_table(&text).map_err(invalid)?;
    let scenario = Scenario::from_table(table.clone()).map_err(invalid)?;
    let channels = channel_names(&scenario).map_err(identify_failure)?;
    let log = super::read_log(&args.log, &channels, &args.columns)?;
    let spec = IdentifySpec {
        fit: args.fit.clone(),
        range_s: args
            .range
            .as_deref()
            .map(parse_range)
            .transpose()
            .map_err(identify_failure)?,
        windows: args.windows,
        initial_state: args.initial_state,
        max_evaluations: args.max_evaluations,
        solver: Default::default(),
        criterion: Criterion::parse(&args.criterion, args.horizon).map_err(identify_failure)?,
    };
    let request = IdentifyRequest {
        table,
        log,
        spec,
        holdout: holdout(&args, &channels)?,
    };
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let started = Instant::now();
    let id = request.fit().map_err(identify_failure)?;
    let seconds = started.elapsed().as_secs_f64();
    let validation = request.check(&id).map_err(identify_failure)?;
    let source_log = format!("{} with {}", args.log.display(), source);
    flexlink_report::identify::write(
        &args.figures.report(&dir),
        &id,
        validation.as_ref(),
        &source_log,
        !args.no_plots,
    )
    .map_err(invalid)?;
    let path = dir.commit().map_err(invalid)?;
    let text = summary(&id, validation.as_ref(), seconds);
    say!("{text}wrote {}", path.display())?;

    if let Some(why) = &id.unidentifiable {
        eprintln!("warning: not identifiable: {why}");
    }
    for (k, c) in id.keys.iter().zip(id.interval_crossings()) {
        if let Some(c) = c {
            eprintln!("warning: {k}: {c}");
        }
    }
    if !id.converged {
        return Err(failed(format!(
            "the fit did not converge ({}); {} holds the last iterate",
            id.termination,
            path.display()
        )));
    }
    Ok(())
}

/// The validation log (`--validate`), its span and windows.
fn holdout(args: &Args, channels: &[&str]) -> Result<Option<Holdout>, Failure> {
    let Some(path) = &args.validate else {
        return Ok(None);
    };
    Ok(Some(Holdout {
        log: super::read_log(path, channels, &args.columns)?,
        range_s: args
            .validate_range
            .as_deref()
            .map(parse_range)
            .transpose()
            .map_err(identify_failure)?,
        windows: args.validate_windows,
    }))
}

/// What the fit found, a line per estimate with its unit and standard error, then each
/// channel's agreement: the validation first, window by window (the statistic the guide
/// quotes), then over the windows together, named as `flexlink validate` names them;
/// the fit's own agreement last, as it is the least telling.
fn summary(id: &Identification, validation: Option<&Prediction>, seconds: f64) -> String {
    let mut text = format!(
        "identified {} parameter(s) from {} samples in {seconds:.2} s ({} iterations, {} simulations):\n",
        id.keys.len(),
        id.prediction.t.len(),
        id.iterations,
        id.simulations
    );
    for (i, k) in id.keys.iter().enumerate() {
        let se = id
            .std_errors
            .as_ref()
            .map_or(String::from("(no standard error)"), |s| {
                format!("+- {:.2e}", s[i])
            });
        // A pure number ("1") goes without a unit here; the report's column says 1.
        let unit = match flexlink::scenario::unit_of_key(k) {
            Some(u) if u != "1" => format!(" {u}"),
            _ => String::new(),
        };
        text.push_str(&format!(
            "  {k:<28} {:>14.6e}{unit} {se}   (start {:.6e})\n",
            id.estimates[i], id.start[i]
        ));
    }
    if let Some((d, profile)) = &id.delay {
        let costs: Vec<String> = profile.iter().map(|(_, c)| format!("{c:.3e}")).collect();
        text.push_str(&format!(
            "  {:<28} {d:>14}   (profiled over 0..={}; cost at each: {})\n",
            flexlink::identify::DELAY_KEY,
            flexlink::identify::MAX_FIT_DELAY,
            costs.join(" ")
        ));
    }
    for (c, name) in id.prediction.names.iter().enumerate() {
        text.push_str(&format!("  {name}: "));
        if let Some(v) = validation {
            text.push_str(&format!(
                "validation {:.1} % window by window, {:.1} % over the windows together; ",
                v.window_fit_percent[c], v.fit_percent[c]
            ));
        }
        text.push_str(&format!(
            "fit {:.1} % over the windows together\n",
            id.prediction.fit_percent[c]
        ));
    }
    text
}
