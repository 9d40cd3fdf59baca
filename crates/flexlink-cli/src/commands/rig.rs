//! `flexlink rig`: serve the scenario's controller to a rig over the rig protocol
//! (`docs/rig-protocol.md`) — or play an experiment's input profile (`--play`) — then
//! write what happened: `trajectory.csv` (every answered sample: measurement, estimate,
//! command, timing), `log.csv` (`t`, `u` and the channels, for `flexlink identify`),
//! `timing.json`, `safety.json`, `metrics.json` (of the controller's estimate), figures
//! and `report.html`.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use flexlink::names::Door;
use flexlink::output::OutputDir;
use flexlink::rig::{Player, RigLog, ServeConfig, Server, StopReason};
use flexlink::scenario::Scenario;
use flexlink::sim::InputProfile;

use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Flags of `flexlink rig`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub figures: crate::Figures,
    /// Scenario file (TOML): its controller, estimator and channels.
    scenario: PathBuf,
    /// Address to listen on (loopback unless another is given explicitly; port 0: any
    /// free port, printed).
    #[arg(long, default_value = "127.0.0.1:9870", value_parser = super::socket_addr)]
    listen: SocketAddr,
    /// Accept measurements only from this address (default: the first sender).
    #[arg(long, value_parser = super::socket_addr)]
    peer: Option<SocketAddr>,
    /// Stop after the sample at this rig time (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Stop when no valid measurement arrives for this long (ms) once the first has
    /// [default: `[safety] watchdog_samples`, else 20 ms in whole samples, at least
    /// `hold_samples` + 1]
    #[arg(long)]
    watchdog_ms: Option<u64>,
    /// Give up when the rig's first measurement has not arrived after this long (s);
    /// 0: wait for ever.
    #[arg(long, default_value_t = flexlink::rig::DEFAULT_FIRST_PACKET_S)]
    wait_s: u64,
    /// Ask for SCHED_FIFO, locked memory and (with --cpu) a pinned CPU; what the system
    /// grants is said and recorded in timing.json (a refusal is not an error).
    #[arg(long)]
    realtime: bool,
    /// The CPU to pin the loop to (with --realtime).
    #[arg(long, requires = "realtime")]
    cpu: Option<usize>,
    /// Play this input profile (a CSV with columns `t`, `u`: `flexlink excite`'s
    /// `excitation.csv`) instead of the scenario's controller, through the same
    /// `[safety]` layer: an identification experiment on the arm.
    #[arg(long)]
    play: Option<PathBuf>,
    /// With --play: close the experiment's P loop on the encoder, `u = u_play - KP
    /// (theta - theta_0)` (what `flexlink excite --closed-loop-kp` simulated).
    #[arg(long, requires = "play", allow_hyphen_values = true)]
    closed_loop_kp: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-rig")]
    out: PathBuf,
}

/// Largest profile file `--play` reads (1 GiB).
const MAX_PLAY_BYTES: u64 = 1 << 30;

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    if scenario.safety.is_none() {
        eprintln!(
            "warning: {} has no [safety] table: only the actuator's limit clips the command \
             (no angle, rate or deflection trip); see docs/scenario.md",
            args.scenario.display()
        );
    }
    let cfg = ServeConfig {
        listen: args.listen,
        peer: args.peer,
        duration_s: args.duration,
        watchdog: args.watchdog_ms.map(Duration::from_millis),
        first_packet: (args.wait_s > 0).then(|| Duration::from_secs(args.wait_s)),
    };
    cfg.validate().map_err(|e| invalid(e.spelled(Door::Cli)))?;
    let mut player = match &args.play {
        Some(path) => {
            let text = flexlink::scenario::read_text_file(path, MAX_PLAY_BYTES)
                .map_err(|e| invalid(format!("--play {}: {e}", path.display())))?;
            let profile = InputProfile::from_csv(&text, "u")
                .map_err(|e| invalid(format!("--play {}: {e}", path.display())))?;
            Some(Player::new(&scenario, profile, args.closed_loop_kp).map_err(invalid)?)
        }
        None => None,
    };
    let out = OutputDir::create(&args.out).map_err(invalid)?;
    crate::signals::install();
    let granted = super::realtime(args.realtime, args.cpu);
    let server = Server::bind(args.listen).map_err(failed)?;
    say!(
        "listening on {} (rig protocol v{})",
        server.local_addr(),
        flexlink::rig::protocol::PROTOCOL_VERSION
    )?;
    let mut log = RigLog::default();
    let report = match &mut player {
        Some(p) => server.serve_with(&scenario, p, &cfg, &mut log),
        None => server.serve(&scenario, &cfg, &mut log),
    }
    .map_err(failed)?;
    flexlink_report::rig::session(
        &args.figures.report(&out),
        &scenario,
        &log,
        &report,
        &granted,
    )
    .map_err(failed)?;
    let dir = out.commit().map_err(failed)?;
    say!(
        "{} samples answered; stopped: {}; wrote {}",
        log.t.len(),
        report.stop.describe(),
        dir.display()
    )?;
    match report.stop {
        StopReason::RigEnded | StopReason::Duration => Ok(()),
        StopReason::Interrupted => Err(Failure {
            code: crate::signals::exit_code(),
            message: String::new(),
        }),
        ref stop if stop.is_safety() => Err(Failure {
            code: crate::terminal::SAFETY_STOP,
            // describe() says "safety: ..." for a limit; once is enough.
            message: format!(
                "safety stop: {}",
                report.stop.describe().trim_start_matches("safety: ")
            ),
        }),
        StopReason::NoRig => Err(failed(format!(
            "no measurement arrived within {} s (--wait-s)",
            args.wait_s
        ))),
        _ => Ok(()),
    }
}
