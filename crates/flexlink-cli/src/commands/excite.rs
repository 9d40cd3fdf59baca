//! `flexlink excite`: design an identification experiment for a scenario's arm and
//! simulate it on the scenario's plant and sensors, so that its log can be seen (and
//! identified) before the experiment runs on the arm.

use std::fmt::Write as _;
use std::path::PathBuf;

use flexlink::identify::{ExcitationSpec, Signal, limit_of, parse_range, simulate_experiment};
use flexlink::output::OutputDir;
use flexlink::scenario::Scenario;
use flexlink_report::plot::{self, Figure, line};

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
    let mut excitation = String::from("t,u\n");
    for (t, u) in t.iter().zip(&u) {
        let _ = writeln!(excitation, "{t},{u}");
    }
    dir.write("excitation.csv", excitation.as_bytes())
        .map_err(invalid)?;
    let mut csv = format!("t,u,{}\n", log.names.join(","));
    for k in 0..log.len() {
        let _ = write!(csv, "{},{}", log.t[k], log.u[k]);
        for c in &log.channels {
            let _ = write!(csv, ",{}", c[k]);
        }
        csv.push('\n');
    }
    dir.write("log.csv", csv.as_bytes()).map_err(invalid)?;
    let unit = scenario.input_unit();
    dir.write_json(
        "excite.json",
        &serde_json::json!({
            "signal": format!("{:?}", spec.signal).to_lowercase(),
            "duration_s": spec.duration_s,
            "amplitude": spec.amplitude,
            "input_unit": unit,
            "band_hz": [spec.band_hz.0, spec.band_hz.1],
            "closed_loop_kp": spec.closed_loop_kp,
            "seed": spec.seed,
            "samples": log.len(),
            "input_limit": limit_of(&scenario),
            "channels": log.names,
        }),
    )
    .map_err(invalid)?;
    if !args.no_plots {
        plot::save(
            &dir,
            "input",
            &Figure {
                title: format!("Excitation ({:?}) and the applied input", spec.signal),
                y_label: format!("u ({unit})"),
                y_log10: false,
                x_label: None,
                series: vec![
                    line("applied input u", &log.t, &log.u, 0, false),
                    line("excitation", &t, &u, 1, true),
                ],
            },
        )
        .map_err(invalid)?;
        for (c, name) in log.names.iter().enumerate() {
            plot::save(
                &dir,
                &format!("log_{name}"),
                &Figure {
                    title: format!("Simulated {name} during the experiment"),
                    y_label: name.clone(),
                    y_log10: false,
                    x_label: None,
                    series: vec![line(name, &log.t, &log.channels[c], 0, false)],
                },
            )
            .map_err(invalid)?;
        }
    }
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
