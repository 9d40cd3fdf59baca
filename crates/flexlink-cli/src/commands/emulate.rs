//! `flexlink emulate`: the scenario's true plant (its `[plant]`, `[sensors]`,
//! `[actuator]` and disturbances) as a rig, talking the rig protocol to a controller
//! (`flexlink rig`). In `--lockstep` it waits for each answer, so its `trajectory.csv`
//! equals `flexlink run`'s bit for bit; otherwise it runs on the wall clock, every
//! `step_s`, with the faults asked for, and writes `timing.json` too.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use flexlink::names::Door;
use flexlink::output::OutputDir;
use flexlink::rig::{
    EmulateConfig, Fault, LoopTiming, PacedConfig, PacedTiming, RigError, emulate, emulate_paced,
};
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
    #[arg(long, value_parser = super::socket_addr)]
    controller: SocketAddr,
    /// Wait for each command before advancing the plant (no wall clock): the run of
    /// `flexlink run`, bit for bit. Without it the rig runs on the wall clock.
    #[arg(long)]
    lockstep: bool,
    /// Probability that a datagram is lost, each way (real time only).
    #[arg(long, default_value_t = 0.0, conflicts_with = "lockstep")]
    loss: f64,
    /// Delay before each measurement leaves (µs; real time only).
    #[arg(long, default_value_t = 0, conflicts_with = "lockstep")]
    latency_us: u64,
    /// A fault from rig time T on: sensor-nan@T, silence@T, stuck-encoder@T (repeat for
    /// several; real time only).
    #[arg(long, conflicts_with = "lockstep")]
    fault: Vec<Fault>,
    /// Seed of the losses.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated time (s); the scenario's `duration_s` by default.
    #[arg(long)]
    duration: Option<f64>,
    /// How long to wait for one answer before giving up (ms).
    #[arg(long, default_value_t = 5000)]
    answer_timeout_ms: u64,
    /// Ask for SCHED_FIFO, locked memory and (with --cpu) a pinned CPU; what the system
    /// grants is said and recorded in timing.json (a refusal is not an error).
    #[arg(long)]
    realtime: bool,
    /// The CPU to pin the loop to (with --realtime).
    #[arg(long, requires = "realtime")]
    cpu: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-emulate")]
    out: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let cfg = EmulateConfig {
        controller: args.controller,
        duration_s: args.duration,
        answer_timeout: Duration::from_millis(args.answer_timeout_ms),
        bind: None,
    };
    let paced = PacedConfig {
        loss: args.loss,
        latency_us: args.latency_us,
        faults: args.fault.clone(),
        seed: args.seed,
    };
    let spelled = |e: flexlink::rig::RigError| invalid(e.spelled(Door::Cli));
    cfg.validate().map_err(spelled)?;
    paced.validate().map_err(spelled)?;
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    let out = OutputDir::create(&args.out).map_err(invalid)?;
    crate::signals::install();
    let granted = super::realtime(args.realtime, args.cpu);
    let mut traj = Trajectory::default();
    let mut timing = PacedTiming::default();
    let outcome = if args.lockstep {
        emulate(&scenario, &cfg, &mut traj)
    } else {
        emulate_paced(&scenario, &cfg, &paced, &mut traj, &mut timing)
    };
    // Every sample up to a failure is written.
    out.write(
        "trajectory.csv",
        &flexlink_report::closed_loop_csv(&traj, &scenario.plant).map_err(failed)?,
    )
    .map_err(failed)?;
    if !traj.is_empty() {
        out.write_json("metrics.json", &scenario.metrics_of(&traj))
            .map_err(failed)?;
    }
    if !args.lockstep {
        out.write_json(
            "timing.json",
            &LoopTiming::of_emulator(&timing, scenario.settings.step_s, &granted).to_json(),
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
        // The controller ended the experiment (status 2: its duration, a safety stop,
        // SIGINT): a clean end of the rehearsal, with its own code.
        Err(RigError::Stopped { t_s }) => Err(Failure {
            code: CONTROLLER_STOPPED,
            message: format!(
                "the controller stopped the experiment at t = {t_s} s (status 2); wrote {}",
                dir.display()
            ),
        }),
        // The rig's own watchdog: a stop, as every safety stop.
        Err(e @ RigError::RigStopped { .. }) => Err(Failure {
            code: crate::terminal::SAFETY_STOP,
            message: format!("{e}; wrote {}", dir.display()),
        }),
        Err(e) => Err(failed(format!("{e}; wrote {} up to it", dir.display()))),
    }
}

/// The exit code when the controller answers "stopped" before the emulation's end.
pub const CONTROLLER_STOPPED: u8 = 4;
