//! `flexlink firmware`: the scenario's controller as a standalone Cortex-M firmware
//! project (cortex-m-rt, semihosting), optionally replaying a run's measurements.

use std::path::PathBuf;

use flexlink::firmware::{
    ELF_NAME, Options, Precision, Replay, Target, read_replay, write_project,
};
use flexlink::scenario::Scenario;

use crate::say;
use crate::terminal::{Failure, invalid};

/// Flags of `flexlink firmware`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario whose controller the firmware runs (its AMPC on the full state).
    scenario: PathBuf,
    /// The microcontroller: `cortex-m4f` or `cortex-m7`.
    #[arg(long)]
    target: Target,
    /// The scalar the controller computes in: `f32` or `f64`.
    #[arg(long)]
    precision: Precision,
    /// A `flexlink run` of the scenario (its trajectory.csv): the firmware replays its
    /// states and prints one `t,u` line per sample. Without it the firmware steps once
    /// at the scenario's initial state.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Measure instead of printing commands: instructions per step (run under QEMU with
    /// `-icount shift=0,align=off`), the step's stack, the controller's memory.
    #[arg(long)]
    measure: bool,
    /// Output directory (the project).
    #[arg(long, default_value = "flexlink-firmware")]
    out: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let scenario = Scenario::from_path(&args.scenario).map_err(invalid)?;
    let core = scenario.core_controller().map_err(invalid)?;
    let replay = match &args.replay {
        Some(path) => read_replay(path, &scenario.model.state_names()).map_err(invalid)?,
        None => Replay {
            t: vec![0.0],
            states: scenario.initial_state.clone(),
            n_states: core.n_states(),
        },
    };
    let options = Options {
        target: args.target,
        precision: args.precision,
        replayed: args.replay.is_some(),
        measure: args.measure,
    };
    let dir = write_project(&args.out, &scenario.name, &core, &replay, options).map_err(invalid)?;
    let (board, cpu) = args.target.qemu();
    let icount = if args.measure {
        " -icount shift=0,align=off"
    } else {
        ""
    };
    say!(
        "wrote {} ({} in {}, {} sample{}): cd there, `cargo build --release`, then \
         qemu-system-arm -M {board} -cpu {cpu}{icount} -nographic -semihosting-config \
         enable=on,target=native -kernel target/thumbv7em-none-eabihf/release/{ELF_NAME}",
        flexlink::output::shown_path(&dir),
        args.target.name(),
        args.precision.name(),
        replay.len(),
        if replay.len() == 1 { "" } else { "s" }
    )?;
    Ok(())
}
