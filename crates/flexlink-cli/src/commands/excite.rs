//! `flexlink excite`: design an identification experiment for a scenario's arm and
//! simulate it on the scenario's plant and sensors, so that its log can be seen (and
//! identified) before the experiment runs on the arm.

use std::path::PathBuf;

use flexlink::identify::{ExcitationSpec, Signal, parse_range, simulate_experiment};
use flexlink::output::OutputDir;
use flexlink::scenario::Scenario;

use crate::say;
use crate::terminal::{Failure, identify_failure, invalid};

/// Flags of `flexlink excite`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// The scenario whose arm (plant, actuator, `[sensors]`, `[safety]`) is excited.
    scenario: PathBuf,
    /// The excitation: `prbs`, `chirp` or `multisine`.
    #[arg(long)]
    signal: Signal,
    /// Length of the experiment (s).
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
    /// Peak of the excitation in the plant's input unit (N m or V); a fifth of the input
    /// limit by default (0.2 without a limit). Refused above the limit.
    #[arg(long, allow_hyphen_values = true)]
    amplitude: Option<f64>,
    /// The band excited, `LO..HI` in Hz; 0.1 Hz to three times the first clamped
    /// mode's frequency by default.
    #[arg(long)]
    band: Option<String>,
    /// Close a proportional hub-angle loop, `u = excitation - KP theta_encoder` (input
    /// unit per rad): the rigid mode is an integrator, and open loop the arm drifts.
    #[arg(long, allow_hyphen_values = true)]
    closed_loop_kp: Option<f64>,
    /// Seed of the PRBS register (and of the multisine's phases when not 1).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long, default_value = "flexlink-excite")]
    out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    no_plots: bool,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    let mut spec = ExcitationSpec::defaults_for(&scenario, args.signal);
    spec.duration_s = args.duration;
    if let Some(a) = args.amplitude {
        spec.amplitude = a;
    }
    if let Some(b) = &args.band {
        spec.band_hz = parse_range(b)
            .map_err(|_| invalid(format!("--band `{b}`: expected LO..HI in Hz, LO < HI")))?;
    }
    spec.closed_loop_kp = args.closed_loop_kp;
    spec.seed = args.seed;
    let (t, u) = spec.profile(&scenario).map_err(identify_failure)?;
    let log =
        simulate_experiment(&scenario, &t, &u, spec.closed_loop_kp).map_err(identify_failure)?;
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    flexlink_report::excite::write(
        &args.figures.report(&dir),
        &scenario,
        &spec,
        (&t, &u),
        &log,
        !args.no_plots,
    )
    .map_err(invalid)?;
    let unit = scenario.input_unit();
    let path = dir.commit().map_err(invalid)?;
    let peak = log.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    say!(
        "{:?} excitation, {} s at {} Hz, amplitude {} {unit}, band {}..{} Hz{}; peak applied |u| = {peak:.3} {unit}\nwrote {}",
        spec.signal,
        spec.duration_s,
        1.0 / scenario.settings.step_s,
        spec.amplitude,
        spec.band_hz.0,
        spec.band_hz.1,
        spec.closed_loop_kp
            .map_or(String::new(), |k| format!(", under u = e - {k} theta")),
        path.display()
    )?;
    Ok(())
}
