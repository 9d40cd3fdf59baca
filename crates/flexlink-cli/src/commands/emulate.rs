//! `flexlink emulate`: the scenario's true plant (its `[plant]`, `[sensors]`,
//! `[actuator]` and disturbances) as a rig, talking the rig protocol to a controller
//! (`flexlink rig`). In `--lockstep` it waits for each answer, so its `trajectory.csv`
//! equals `flexlink run`'s bit for bit.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use flexlink::metrics::Metrics;
use flexlink::output::OutputDir;
use flexlink::rig::{EmulateConfig, RigError, emulate};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Flags of `flexlink emulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML): the plant, sensors, actuator and disturbances to emulate.
    scenario: PathBuf,
    /// Where the controller (`flexlink rig`) listens.
    #[arg(long)]
    controller: SocketAddr,
    /// Wait for each command before advancing the plant (no wall clock): the run of
    /// `flexlink run`, bit for bit. Required for now: the paced real-time emulation is
    /// not built yet.
    #[arg(long)]
    lockstep: bool,
    /// Simulated time (s); the scenario's `duration_s` by default.
    #[arg(long)]
    duration: Option<f64>,
    /// How long to wait for one answer before giving up (ms).
    #[arg(long, default_value_t = 5000)]
    answer_timeout_ms: u64,
    /// Output directory.
    #[arg(long, default_value = "flexlink-emulate")]
    out: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    if !args.lockstep {
        return Err(invalid(
            "only --lockstep emulation exists so far (the paced real-time emulator is not \
             built yet): add --lockstep",
        ));
    }
    if !(1..=600_000).contains(&args.answer_timeout_ms) {
        return Err(invalid("--answer-timeout-ms must be in 1..=600000"));
    }
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    let out = OutputDir::create(&args.out).map_err(invalid)?;
    crate::signals::install();
    let cfg = EmulateConfig {
        controller: args.controller,
        duration_s: args.duration,
        answer_timeout: Duration::from_millis(args.answer_timeout_ms),
        bind: None,
    };
    let mut traj = Trajectory::default();
    let outcome = emulate(&scenario, &cfg, &mut traj);
    // Every sample up to a failure is written.
    out.write(
        "trajectory.csv",
        &flexlink_report::closed_loop_csv(&traj, &scenario.plant).map_err(failed)?,
    )
    .map_err(failed)?;
    if !traj.is_empty() {
        out.write_json(
            "metrics.json",
            &Metrics::of(&traj, scenario.reference.theta_rad),
        )
        .map_err(failed)?;
    }
    let dir = out.commit().map_err(failed)?;
    match outcome {
        Ok(()) => say!("{} samples emulated; wrote {}", traj.len(), dir.display()),
        Err(RigError::Interrupted { .. }) => Err(Failure {
            code: crate::signals::exit_code(),
            message: format!("interrupted; wrote {}", dir.display()),
        }),
        Err(e) => Err(failed(format!("{e}; wrote {} up to it", dir.display()))),
    }
}
