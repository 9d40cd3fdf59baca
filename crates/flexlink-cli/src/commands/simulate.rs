//! `flexlink simulate`: the plant alone, open loop — under a torque step, or driven by a
//! logged input profile to check a scenario's model against an experiment.

use std::path::PathBuf;

use clap::ValueEnum;
use flexlink::control::OpenLoop;
use flexlink::model::{BeamParameters, FlexibleLink, ModeNormalization, PAPER_DAMPING_RATIO};
use flexlink::output::OutputDir;
use flexlink::scenario::{MAX_DURATION_S, MAX_STEP_S, Scenario};
use flexlink::sim::{
    DEFAULT_DIVERGENCE_BOUND, DisturbanceSignal, InputProfile, SimSettings, simulate,
};

use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Largest input-profile file read (1 GiB; a 1 kHz log of an hour is about 100 MB).
const MAX_PROFILE_BYTES: u64 = 1 << 30;

/// Flags of `flexlink simulate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// A scenario whose plant (and `step_s`, `initial_state`) to simulate; without it,
    /// the plant of `--preset`.
    #[arg(conflicts_with_all = ["preset", "modes", "damping_ratio", "step"])]
    scenario: Option<PathBuf>,
    /// A logged input profile: a CSV with a header and columns `t` (s) and the input
    /// (`--input-column`), held between samples; the run covers the log's span, its
    /// first sample at t = 0. Needs SCENARIO.
    #[arg(long, requires = "scenario", conflicts_with_all = ["torque_step", "duration"])]
    input: Option<PathBuf>,
    /// The input's column in `--input`, in the plant's input unit (N m, or V for a
    /// dc-motor actuator).
    #[arg(long, default_value = "u", requires = "input")]
    input_column: String,
    /// Constant torque applied from t = 0 (N m).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    torque_step: f64,
    /// Duration (s); with SCENARIO, its `duration_s` by default.
    #[arg(long)]
    duration: Option<f64>,
    /// Integration step (s).
    #[arg(long, default_value_t = 0.001)]
    step: f64,
    /// Plant coefficients: the paper's appendix, or derived from Table 1's beam.
    #[arg(long, value_enum, default_value_t = PresetArg::Paper)]
    preset: PresetArg,
    /// Number of assumed modes (beam preset only).
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Modal damping ratio xi.
    #[arg(long, default_value_t = PAPER_DAMPING_RATIO, allow_hyphen_values = true)]
    damping_ratio: f64,
    /// Output directory.
    #[arg(long, default_value = "flexlink-simulate")]
    out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    no_plots: bool,
}

/// The plant presets of the flags.
#[derive(Clone, Copy, ValueEnum)]
enum PresetArg {
    Paper,
    Beam,
}

/// What drives the plant.
enum Input {
    Step(f64),
    Profile(InputProfile),
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (plant, settings, x0, input) = match &args.scenario {
        Some(path) => from_scenario(path, &args)?,
        None => from_flags(&args)?,
    };
    let dir = OutputDir::create(&args.out).map_err(invalid)?;
    let (title, t0) = match &input {
        Input::Step(torque) => (
            format!("Open loop: tip deflection under a {torque} N m torque step"),
            0.0,
        ),
        Input::Profile(p) => (
            "Open loop: tip deflection under the logged input".to_string(),
            p.start_s(),
        ),
    };
    let traj = simulate(
        &plant,
        &mut OpenLoop(|t: f64| match &input {
            Input::Step(torque) => *torque,
            Input::Profile(p) => p.at(t + t0),
        }),
        &mut DisturbanceSignal::none(),
        &x0,
        &settings,
        &mut |_| {},
    )
    .map_err(failed)?;
    flexlink_report::open_loop::write(
        &args.figures.report(&dir),
        &plant,
        &traj,
        &title,
        !args.no_plots,
    )
    .map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    let last = traj.state(traj.len() - 1);
    let p = plant.n_coords();
    let what = match &input {
        Input::Step(torque) => format!("tau = {torque} N m"),
        Input::Profile(prof) => format!("the logged input ({} samples)", prof.len()),
    };
    let max_tip = traj
        .tip_deflection
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    say!(
        "open loop, {} mode(s), {what} for {} s:\n  final theta = {:.5} rad, theta_dot = {:.5} rad/s\n  max |tip deflection| = {:.5} m, final energy = {:.6} J",
        plant.n_modes(),
        settings.duration_s,
        last[0],
        last[p],
        max_tip,
        traj.energy.last().copied().unwrap_or(0.0)
    )?;
    say!("wrote {}", args.out.display())
}

type Setup = (FlexibleLink, SimSettings, Vec<f64>, Input);

/// The scenario's plant, step and initial state; the profile's span or the duration.
fn from_scenario(path: &std::path::Path, args: &Args) -> Result<Setup, Failure> {
    let scenario = Scenario::from_path(path).map_err(invalid)?;
    let mut settings = scenario.settings;
    let input = match &args.input {
        Some(file) => {
            let text = flexlink::scenario::read_text_file(file, MAX_PROFILE_BYTES)
                .map_err(|e| invalid(format!("cannot read `{}`: {e}", file.display())))?;
            let profile = InputProfile::from_csv(&text, &args.input_column)
                .map_err(|e| invalid(format!("{}: {e}", file.display())))?;
            settings.duration_s = profile.span_s();
            Input::Profile(profile)
        }
        None => {
            if let Some(d) = args.duration {
                settings.duration_s = d;
            }
            Input::Step(finite_torque(args.torque_step)?)
        }
    };
    settings
        .validate()
        .map_err(|e| invalid(format!("{e} (the log's span or --duration)")))?;
    Ok((scenario.plant, settings, scenario.initial_state, input))
}

fn finite_torque(torque: f64) -> Result<f64, Failure> {
    if torque.is_finite() {
        Ok(torque)
    } else {
        Err(invalid(format!(
            "--torque-step must be finite, got {torque:?}"
        )))
    }
}

/// The preset of the flags, at rest, under the torque step.
fn from_flags(args: &Args) -> Result<Setup, Failure> {
    let torque = finite_torque(args.torque_step)?;
    let (step, duration) = (args.step, args.duration.unwrap_or(5.0));
    if !(step.is_finite() && step > 0.0 && step <= MAX_STEP_S) {
        return Err(invalid(format!(
            "--step must be in (0, {MAX_STEP_S}] s, got {step:?}"
        )));
    }
    if !(duration.is_finite() && duration >= step && duration <= MAX_DURATION_S) {
        return Err(invalid(format!(
            "--duration must be in [step, {MAX_DURATION_S}] s, got {duration:?}"
        )));
    }
    let settings = SimSettings {
        step_s: step,
        duration_s: duration,
        divergence_bound: DEFAULT_DIVERGENCE_BOUND,
    };
    settings
        .validate()
        .map_err(|e| invalid(format!("{e} (flags --duration, --step)")))?;
    let plant = match args.preset {
        PresetArg::Paper => {
            if args.modes != 1 {
                return Err(invalid(
                    "--modes: the paper preset has exactly one mode; use --preset beam",
                ));
            }
            FlexibleLink::paper(args.damping_ratio)
        }
        PresetArg::Beam => BeamParameters {
            modes: args.modes,
            damping_ratio: args.damping_ratio,
            normalization: ModeNormalization::Appendix,
            ..BeamParameters::default()
        }
        .coefficients()
        .and_then(FlexibleLink::new),
    }
    .map_err(|e| invalid(format!("{e} (command-line flag --{})", flag_of(&e))))?;
    let x0 = vec![0.0; plant.n_states()];
    Ok((plant, settings, x0, Input::Step(torque)))
}

fn flag_of(e: &flexlink::model::ModelError) -> &'static str {
    match e {
        flexlink::model::ModelError::InvalidParameter { name, .. } if name == "modes" => "modes",
        _ => "damping-ratio",
    }
}
