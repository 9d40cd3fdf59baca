//! The `flexlink` command line: parses flags, shows progress, maps errors to exit
//! codes. Each command (one file under `commands/`) converts its flags, calls the core
//! (`flexlink`) and the report (`flexlink-report`), and says what it wrote.

#![warn(missing_docs)]

mod bench;
mod commands;
mod signals;
mod terminal;

use std::io::Write;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use flexlink::output::OutputDir;
use flexlink_report::ReportDir;

use commands::{
    animate, bench as bench_cmd, check, compare, emulate, excite, firmware, fmu, identify,
    montecarlo, paper, rig, run, sdk, simulate, sweep, tune, validate,
};
use terminal::{Failure, invalid};

#[derive(Parser)]
#[command(
    name = "flexlink",
    version,
    about = "Robust adaptive MPC of a one-link flexible manipulator (AMPC + super-twisting ISM)",
    after_help = "Exit codes: 0 success; 1 a run failed (diverged, singular controller); \
                  2 invalid input (scenario, flags, unwritable output directory); \
                  3 a safety stop (rig; emulate: the emulated rig's own watchdog); \
                  4 the controller stopped the experiment \
                  (emulate); 130/143 SIGINT/SIGTERM.\n\
                  Scenario format: docs/scenario.md"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// `--figure-style`, on the commands that draw figures (and only there).
#[derive(Clone, Copy, clap::Args)]
pub struct Figures {
    /// How figures are drawn: `screen` (960 × 540 px, titled) or `paper` (a journal
    /// column, 3.5 in — 7.16 in with more than four curves —, fonts of 8 pt and more, no
    /// titles: the captions go to figures.md). Every figure is written as SVG, PNG and PDF.
    #[arg(long, value_enum, default_value_t = FigureStyle::Screen)]
    figure_style: FigureStyle,
}

impl Figures {
    /// The report folder of a command that draws figures: `dir`, its figures in the
    /// style asked for, its pages quoting this command line.
    pub fn report<'a>(&self, dir: &'a OutputDir) -> ReportDir<'a> {
        report_dir(dir).styled(match self.figure_style {
            FigureStyle::Screen => flexlink_report::plot::Style::Screen,
            FigureStyle::Paper => flexlink_report::plot::Style::Paper,
        })
    }
}

/// The report folder of a command: `dir`, its pages quoting this command line.
pub fn report_dir(dir: &OutputDir) -> ReportDir<'_> {
    ReportDir::new(dir).made_by(invocation(std::env::args().collect()))
}

/// `--figure-style`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum FigureStyle {
    Screen,
    Paper,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper: Table 3, Figs. 3–5 and the robustness study (Figs. 6–9).
    Paper(paper::Args),
    /// Write FMI 2.0 co-simulation units of SCENARIO (default: the paper's case 3):
    /// DIR/flexlink_plant.fmu and DIR/flexlink_controller.fmu, with the binaries of every
    /// platform built (linux64, win64). A downloaded flexlink carries the libraries; from a
    /// checkout it runs the packager `flexlink-fmu` built beside it (building it first).
    Fmu(fmu::Args),
    /// Write a standalone Cortex-M firmware project (cortex-m-rt, semihosting) running
    /// SCENARIO's AMPC in the no_std core, its numbers compiled in: `--target cortex-m4f
    /// | cortex-m7`, `--precision f32 | f64`; with `--replay TRAJECTORY.csv` (a `flexlink
    /// run`) it replays that run's states and prints one `t,u` line per sample, checked
    /// under QEMU against expected_output.txt (the host core's lines).
    Firmware(firmware::Args),
    /// Write the C SDK: DIR/include/flexlink.h and, for Linux, DIR/lib/libflexlink.so and
    /// DIR/lib/pkgconfig/flexlink.pc (`cc rig.c $(pkg-config --cflags --libs flexlink)`);
    /// for Windows (`--platform windows`), DIR/lib/flexlink.dll and its MinGW import
    /// library DIR/lib/libflexlink.dll.a.
    Sdk(sdk::Args),
    /// Serve the scenario's controller to a rig over UDP (docs/rig-protocol.md): answer
    /// each measurement packet with its command, through the scenario's [safety] limits
    /// (clip, fences, watchdog, ramp or zero stop); or --play an experiment's profile.
    /// Writes trajectory.csv, log.csv, timing.json, safety.json, metrics.json (of the
    /// controller's estimate) and report.html. Exit 0 when the rig
    /// ends or the duration is reached, 3 on a safety stop ([safety] limit, the rig's
    /// sample period, watchdog, controller failure), 1 when no rig came (--wait-s),
    /// 130/143 on SIGINT/SIGTERM.
    Rig(rig::Args),
    /// Play the scenario's plant as a rig against `flexlink rig` (--lockstep: equal to
    /// `flexlink run` bit for bit). Exit 0 at the end of its duration, 3 when the
    /// emulated rig stops itself (no answer for more than `[safety] hold_samples`), 4
    /// when the controller answers "stopped" first (status 2), 1 when it fails or is not
    /// there.
    Emulate(emulate::Args),
    /// Animate a scenario's closed loop as a looping GIF (for slides and READMEs).
    Animate(animate::Args),
    /// Simulate a closed-loop scenario file.
    Run(run::Args),
    /// Run scenarios with keys set to several values, in parallel, and tabulate the
    /// metrics (e.g. the sensitivity of Table 3 to the damping ratio).
    Sweep(sweep::Args),
    /// Monte Carlo robustness study: random plant (or controller) parameters drawn
    /// uniformly, in parallel, with the distribution of every metric.
    Montecarlo(montecarlo::Args),
    /// Compare controllers on equal terms: every controller under every condition
    /// (built in: the paper's AMPC + STISMC, the same retuned by `flexlink tune`, the
    /// AMPC alone, LQR, PD + strain feedback
    /// and an input-shaped PD, each tuned by a stated rule; nominal, the paper's sine
    /// disturbance, 20 % inertia mismatch, an unmodelled tip payload, a ±1 N m torque
    /// limit, noisy sensors with the EKF). Writes compare.md, compare.json,
    /// compare.csv, figures and report.html.
    Compare(compare::Args),
    /// Design an identification experiment (PRBS, chirp or multisine within the input
    /// and [safety] limits, optionally under a proportional hub loop) and simulate it on
    /// the scenario's plant and sensors: excitation.csv, log.csv.
    Excite(excite::Args),
    /// Fit a scenario's parameters (any numeric keys) to a logged experiment: output
    /// error by Levenberg–Marquardt, with standard errors, 95 % intervals, correlations
    /// and an identifiability check. Writes identified.toml, identify.json, figures and
    /// report.html.
    Identify(identify::Args),
    /// Tune the scenario's controller to a specification: CMA-ES over numeric keys
    /// (weights, gains) minimizing a weighted objective of metrics over conditions
    /// (compare's, fragments, Monte Carlo draws) under constraints. Writes tuned.toml,
    /// tune.json, figures and report.html.
    Tune(tune::Args),
    /// How well a scenario's model reproduces a logged experiment: NRMSE fit per
    /// channel over windows, each from its estimated initial state (validate.json).
    Validate(validate::Args),
    /// Check a scenario file and print what it resolves to, without simulating.
    Check(check::Args),
    /// Open-loop simulation of the plant: under a torque step, or a scenario's plant
    /// driven by a logged input (`flexlink simulate SCENARIO.toml --input log.csv`).
    Simulate(simulate::Args),
    /// Measure the AMPC step (fast vs dense horizon) and closed-loop wall times.
    Bench(bench_cmd::Args),
}

/// The command line as the reports show it: the program as a user types it, and
/// without `--out DIR`, so that a run's files do not depend on where they were written.
fn invocation(args: Vec<String>) -> String {
    let mut kept = vec!["flexlink".to_string()];
    let mut skip = false;
    for a in args.into_iter().skip(1) {
        if std::mem::take(&mut skip) {
            continue;
        }
        if a == "--out" {
            skip = true;
        } else if !a.starts_with("--out=") {
            kept.push(a);
        }
    }
    flexlink_report::html::shell_line(&kept)
}

/// The command line as clap reads it, a negative number taken as an option's value: the
/// command then refuses `--duration -1` naming the flag and the reason, where clap alone
/// would call `-1` an unknown argument.
fn command() -> clap::Command {
    Cli::command().mut_subcommands(|s| s.mut_args(|a| a.allow_negative_numbers(true)))
}

fn main() -> ExitCode {
    let cli = Cli::from_arg_matches(&command().get_matches()).unwrap_or_else(|e| e.exit());
    // A malformed FLEXLINK_KERNEL is refused here (the library would fall back to the
    // fastest kernel, which is not what someone pinning `portable` wants).
    let result = flexlink::numerics::kernel::Kernel::activate_from_env()
        .map_err(invalid)
        .and_then(|_| dispatch(cli.command));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if !f.message.is_empty() {
                // Standard error may be closed too: nothing more to tell then.
                let _ = writeln!(
                    std::io::stderr(),
                    "error: {}",
                    flexlink_report::printable(&f.message)
                );
            }
            ExitCode::from(f.code)
        }
    }
}

fn dispatch(command: Command) -> Result<(), Failure> {
    match command {
        Command::Paper(a) => paper::run(a),
        Command::Fmu(a) => fmu::run(a),
        Command::Firmware(a) => firmware::run(a),
        Command::Sdk(a) => sdk::run(a),
        Command::Rig(a) => rig::run(a),
        Command::Emulate(a) => emulate::run(a),
        Command::Animate(a) => animate::run(a),
        Command::Run(a) => run::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Montecarlo(a) => montecarlo::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Excite(a) => excite::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Check(a) => check::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Bench(a) => bench_cmd::run(a),
    }
}
