//! `flexlink run`: simulate one closed-loop scenario and write its report.

use std::path::PathBuf;

use flexlink::output::OutputDir;
use flexlink::scenario::{Scenario, Setting};
use flexlink::studies::run::{run_scenario_keeping_failures, warnings};
use flexlink_report::printable;

use crate::say;
use crate::terminal::{Failure, emit, failed, invalid, progress_bar, step_ticker};

/// Flags of `flexlink run`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// Scenario file (TOML; see docs/scenario.md).
    scenario: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "flexlink-run")]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
    /// Also run the nominal twin (plant = model, no disturbance, no ISM) and report
    /// the deviation from it.
    #[arg(long)]
    compare_nominal: bool,
    /// `KEY=VALUE`: set a dotted scenario key before validation (repeat for several;
    /// later ones win). VALUE is TOML (`500`, `[10, 1e4]`, `"ekf"`) or a bare word.
    /// Example: --set ampc.np=500
    #[arg(long = "set", value_name = "KEY=VALUE")]
    settings: Vec<Setting>,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (scenario, text) =
        Scenario::from_path_with(&args.scenario, &args.settings).map_err(invalid)?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let steps = scenario.settings.n_steps() as u64;
    let runs = if args.compare_nominal { 2 } else { 1 };
    let bar = progress_bar(steps * runs, "simulating");
    let outcome =
        run_scenario_keeping_failures(&scenario, args.compare_nominal, &mut step_ticker(&bar));
    bar.finish_and_clear();
    let outcome = match outcome {
        Ok(outcome) => outcome,
        Err(failure) => {
            // What it did up to the failure, and what may explain it, marked as failed.
            let warnings = warnings(&scenario, &failure.partial);
            flexlink_report::run::write_failure(
                &args.figures.report(&dir),
                &scenario,
                &failure,
                &warnings,
            )
            .map_err(invalid)?;
            dir.commit().map_err(invalid)?;
            let hints: String = warnings.iter().map(|w| format!("\n  hint: {w}")).collect();
            return Err(failed(format!(
                "{}{hints}\n(wrote {} with the trajectory up to the failure and failure.json)",
                failure.error,
                args.out.display()
            )));
        }
    };
    flexlink_report::run::write(
        &args.figures.report(&dir),
        &scenario,
        &text,
        &outcome,
        !args.no_plots,
    )
    .map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    for w in warnings(&scenario, &outcome.trajectory) {
        eprintln!("warning: {}", printable(&w));
    }
    let report = &outcome.report;
    say!(
        "{}: {} s simulated, {steps} steps",
        printable(&scenario.name),
        scenario.settings.duration_s
    )?;
    emit(&flexlink_report::describe::metrics_lines(
        &report.metrics,
        scenario.ism.is_some(),
        scenario.input_unit(),
    ))?;
    if let (Some(dt), Some(dq)) = (report.max_abs_theta_deviation, report.max_abs_q_deviation) {
        say!(
            "  vs nominal run       max |theta - theta_nom| = {dt:.3e} rad, max |q - q_nom| = {dq:.3e}"
        )?;
    }
    if let Some(g) = &report.gain_check {
        say!("{}", g.summary())?;
    }
    say!("wrote {}", args.out.display())
}
