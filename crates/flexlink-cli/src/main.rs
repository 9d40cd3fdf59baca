//! The `flexlink` command line.

#![warn(missing_docs)]

mod bench;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use flexlink::control::OpenLoop;
use flexlink::metrics::{Metrics, max_abs_deviation};
use flexlink::model::{BeamParameters, FlexibleLink, ModeNormalization, PAPER_DAMPING_RATIO};
use flexlink::scenario::Scenario;
use flexlink::sim::{DisturbanceSignal, SimSettings, simulate};
use flexlink_report::plot::{self, Figure, PALETTE, Series};
use flexlink_report::{OutputDir, fmt_opt, fmt_opt_unit};

#[derive(Parser)]
#[command(
    name = "flexlink",
    version,
    about = "Robust adaptive MPC of a one-link flexible manipulator (AMPC + super-twisting ISM)",
    after_help = "Exit codes: 0 success; 1 a run failed (diverged, singular controller); \
                  2 invalid input (scenario, flags, unwritable output directory).\n\
                  Scenario format: docs/scenario.md"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper: Table 3, Figs. 3–5 and the robustness study (Figs. 6–9).
    Paper {
        /// Output directory.
        #[arg(long, default_value = "flexlink-paper")]
        out: PathBuf,
        /// Skip the figures.
        #[arg(long)]
        no_plots: bool,
        /// Modal damping ratio of plant and model (the paper does not give it; the
        /// shipped scenarios use 0.045).
        #[arg(long, allow_hyphen_values = true)]
        damping_ratio: Option<f64>,
    },
    /// Write FMI 2.0 co-simulation units of SCENARIO (default: the paper's case 3):
    /// DIR/flexlink_plant.fmu and DIR/flexlink_controller.fmu. Runs the packager
    /// `flexlink-fmu` built beside this binary (`cargo build --release -p flexlink-fmi`);
    /// from a checkout it builds it first.
    Fmu {
        /// Scenario file (TOML).
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "flexlink-fmu")]
        out: PathBuf,
    },
    /// Animate a scenario's closed loop as a looping GIF (for slides and READMEs).
    Animate {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The GIF to write.
        #[arg(long, default_value = "flexlink.gif")]
        out: PathBuf,
        /// Frames per second of the animation (real time).
        #[arg(long, default_value_t = 15.0)]
        fps: f64,
        /// Side of the square image (pixels).
        #[arg(long, default_value_t = 480)]
        size: u32,
        /// Animate only the first SECONDS of the run (default: all of it).
        #[arg(long, allow_hyphen_values = true)]
        seconds: Option<f64>,
    },
    /// Simulate a closed-loop scenario file.
    Run {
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
    },
    /// Run scenarios with keys set to several values, in parallel, and tabulate the
    /// metrics (e.g. the sensitivity of Table 3 to the damping ratio).
    Sweep {
        /// Scenario files; none = the paper's three shipped cases.
        scenarios: Vec<PathBuf>,
        /// `KEY=V1,V2,...` with a dotted scenario key and TOML scalar values; repeat
        /// for a grid. Example: --set plant.damping_ratio=0,0.02,0.045,0.07
        #[arg(long = "set", required = true, value_name = "KEY=V1,V2,...")]
        axes: Vec<flexlink::studies::sweep::SweepAxis>,
        /// Output directory for sweep.csv and sweep.md.
        #[arg(long, default_value = "flexlink-sweep")]
        out: PathBuf,
    },
    /// Monte Carlo robustness study: random plant (or controller) parameters drawn
    /// uniformly, in parallel, with the distribution of every metric.
    Montecarlo {
        /// Scenario files; none = the paper's case 3 (Np = 2000).
        scenarios: Vec<PathBuf>,
        /// `KEY=LO..HI` or `KEY=CENTER+-PCT%`; repeat for several keys. Example:
        /// --vary plant.rigid_inertia=0.13+-20%
        #[arg(long = "vary", required = true, value_name = "KEY=RANGE")]
        axes: Vec<flexlink::studies::sweep::RandomAxis>,
        /// Number of random samples per scenario.
        #[arg(long, default_value_t = 100)]
        samples: usize,
        /// Seed of the random draws (ChaCha8): the same seed gives the same study.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output directory for montecarlo.csv and montecarlo.md.
        #[arg(long, default_value = "flexlink-montecarlo")]
        out: PathBuf,
    },
    /// Compare controllers on equal terms: every controller under every condition
    /// (built in: the paper's AMPC + STISMC, the AMPC alone, LQR, PD + strain feedback
    /// and an input-shaped PD, each tuned by a stated rule; nominal, the paper's sine
    /// disturbance, 20 % inertia mismatch, an unmodelled tip payload, a ±1 N m torque
    /// limit, noisy sensors with the EKF). Writes compare.md, compare.json,
    /// compare.csv, figures and report.html.
    Compare {
        /// Add a controller: a scenario file with `[controller]` (and `[ampc]`, `[ism]`
        /// as needed), merged over the common base; its `name` labels the rows.
        #[arg(long = "controller", value_name = "FILE")]
        controllers: Vec<PathBuf>,
        /// Add a condition: a scenario file (plant, model, disturbances, estimator,
        /// actuator) merged over the base before the controller.
        #[arg(long = "condition", value_name = "FILE")]
        conditions: Vec<PathBuf>,
        /// Use only the given files on each axis that has some (no built-in entries).
        #[arg(long)]
        only: bool,
        /// Output directory.
        #[arg(long, default_value = "flexlink-compare")]
        out: PathBuf,
        /// Skip the figures.
        #[arg(long)]
        no_plots: bool,
    },
    /// Check a scenario file and print what it resolves to, without simulating.
    Check { scenario: PathBuf },
    /// Open-loop simulation of the plant under a torque step.
    Simulate(SimulateArgs),
    /// Measure the AMPC step (fast vs dense horizon) and closed-loop wall times.
    Bench {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Short measurements (smoke test; not for quoting).
        #[arg(long)]
        quick: bool,
    },
}

#[derive(Args)]
struct SimulateArgs {
    /// Constant torque applied from t = 0 (N m).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    torque_step: f64,
    /// Duration (s).
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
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

#[derive(Clone, Copy, ValueEnum)]
enum PresetArg {
    Paper,
    Beam,
}

/// A failure and its exit code: 2 for invalid input (including an output directory
/// that cannot be written), 1 for a run that failed (divergence, singular controller).
struct Failure {
    code: u8,
    message: String,
}

fn invalid(e: impl std::fmt::Display) -> Failure {
    Failure {
        code: 2,
        message: e.to_string(),
    }
}

fn failed(e: impl std::fmt::Display) -> Failure {
    Failure {
        code: 1,
        message: e.to_string(),
    }
}

/// Standard output closed under us (`flexlink check s.toml | head -0`): stop quietly,
/// as `grep` or `rg` do; any other write error is a failure.
fn stdout_error(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure {
            code: 0,
            message: String::new(),
        }
    } else {
        failed(format!("cannot write to standard output: {e}"))
    }
}

/// Print to standard output; a closed pipe is not a panic.
fn emit(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(stdout_error)
}

/// `emit` with `format!` arguments and a newline.
macro_rules! say {
    ($($arg:tt)*) => {
        emit(&format!("{}\n", format_args!($($arg)*)))
    };
}

fn progress_bar(total: u64, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(label.to_string());
    bar
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A malformed FLEXLINK_KERNEL is refused here (the library would fall back to the
    // fastest kernel, which is not what someone pinning `portable` wants).
    let result = flexlink::numerics::kernel::Kernel::activate_from_env()
        .map_err(invalid)
        .and_then(|_| run_command(cli.command));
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

fn run_command(command: Command) -> Result<(), Failure> {
    match command {
        Command::Paper {
            out,
            no_plots,
            damping_ratio,
        } => cmd_paper(&out, !no_plots, damping_ratio),
        Command::Run {
            scenario,
            out,
            no_plots,
            compare_nominal,
        } => cmd_run(&scenario, &out, !no_plots, compare_nominal),
        Command::Check { scenario } => cmd_check(&scenario),
        Command::Compare {
            controllers,
            conditions,
            only,
            out,
            no_plots,
        } => cmd_compare(&controllers, &conditions, only, &out, !no_plots),
        Command::Fmu { scenario, out } => cmd_fmu(scenario.as_deref(), &out),
        Command::Animate {
            scenario,
            out,
            fps,
            size,
            seconds,
        } => cmd_animate(&scenario, &out, fps, size, seconds),
        Command::Sweep {
            scenarios,
            axes,
            out,
        } => cmd_sweep(&scenarios, &axes, &out),
        Command::Montecarlo {
            scenarios,
            axes,
            samples,
            seed,
            out,
        } => cmd_montecarlo(&scenarios, &axes, samples, seed, &out),
        Command::Simulate(args) => cmd_simulate(&args),
        Command::Bench { json, quick } => cmd_bench(json, quick),
    }
}

fn metrics_lines(m: &Metrics, has_ism: bool) -> String {
    format!(
        "  overshoot            {} % (standard, / theta_ref); {:.2} % (paper's convention, / 2 pi)\n\
         \x20 settling time (5 %)  {}\n\
         \x20 max |q|              {:.5}\n\
         \x20 max |tip|            {:.2} mm\n\
         \x20 RMSE(q)              {:.5}\n\
         \x20 max |u|              {:.4} N m (total variation {:.3} N m, ∫u² dt {:.4} N² m² s)\n\
         \x20 max |s|              {}\n\
         \x20 u_ism variation      {:.4} N m/s (total variation per second)\n",
        fmt_opt(m.overshoot_pct, 2),
        m.paper_overshoot_pct,
        fmt_opt_unit(m.settling_time_s, 4, "s"),
        m.max_abs_q,
        1e3 * m.max_abs_tip_m,
        m.rmse_q,
        m.max_abs_u,
        m.u_total_variation_nm,
        m.input_energy_n2m2s,
        if has_ism {
            format!("{:.3e}", m.max_abs_s)
        } else {
            "– (no sliding-mode layer)".to_string()
        },
        m.ism_total_variation_per_s,
    )
}

fn cmd_check(path: &Path) -> Result<(), Failure> {
    let scenario = Scenario::from_path(path).map_err(invalid)?;
    say!(
        "scenario `{}` is valid",
        flexlink_report::printable(&scenario.name)
    )?;
    emit(&flexlink_report::describe::resolved(&scenario))?;
    Ok(())
}

fn cmd_fmu(scenario: Option<&Path>, out: &Path) -> Result<(), Failure> {
    let exe = std::env::current_exe().map_err(|e| failed(e.to_string()))?;
    let packager = exe.with_file_name("flexlink-fmu");
    if !packager.exists() {
        // target/<profile>/flexlink inside a checkout: build the FMI crate with cargo.
        let checkout = exe.parent().and_then(Path::parent).and_then(Path::parent);
        let Some(root) = checkout.filter(|r| r.join("fmi").join("Cargo.toml").is_file()) else {
            return Err(invalid(format!(
                "the FMI packager {} is not built: run `cargo build --release -p flexlink-fmi` \
                 in a flexlink checkout",
                packager.display()
            )));
        };
        say!("building the FMI units' library (cargo build --release -p flexlink-fmi)...")?;
        let built = std::process::Command::new("cargo")
            .args(["build", "--release", "-p", "flexlink-fmi"])
            .current_dir(root)
            .status()
            .map_err(|e| failed(format!("cannot run cargo: {e}")))?;
        if !built.success() || !packager.exists() {
            return Err(failed("building flexlink-fmi failed"));
        }
    }
    let mut command = std::process::Command::new(&packager);
    command.arg("--out").arg(out);
    if let Some(s) = scenario {
        command.arg(s);
    }
    let status = command
        .status()
        .map_err(|e| failed(format!("cannot run {}: {e}", packager.display())))?;
    match status.code() {
        Some(0) => Ok(()),
        // The packager has said why on standard error already.
        Some(code) => Err(Failure {
            code: code.clamp(1, 255) as u8,
            message: String::new(),
        }),
        None => Err(failed(format!("{} was killed", packager.display()))),
    }
}

fn cmd_animate(
    path: &Path,
    out: &Path,
    fps: f64,
    size: u32,
    seconds: Option<f64>,
) -> Result<(), Failure> {
    use flexlink_report::gif::{MAX_GIF_FRAMES, MAX_GIF_SIZE};
    if !(fps.is_finite() && (1.0..=60.0).contains(&fps)) {
        return Err(invalid(format!("--fps must be in 1..=60, got {fps:?}")));
    }
    if !(64..=MAX_GIF_SIZE).contains(&size) {
        return Err(invalid(format!(
            "--size must be in 64..={MAX_GIF_SIZE} pixels, got {size}"
        )));
    }
    let scenario = Scenario::from_path(path).map_err(invalid)?;
    let span = match seconds {
        Some(s) if s.is_finite() && s > 0.0 => s.min(scenario.settings.duration_s),
        Some(s) => return Err(invalid(format!("--seconds must be positive, got {s:?}"))),
        None => scenario.settings.duration_s,
    };
    let frames = (span * fps).round() as usize + 1;
    if frames > MAX_GIF_FRAMES {
        return Err(invalid(format!(
            "{frames} frames (--seconds x --fps) exceed the limit {MAX_GIF_FRAMES}"
        )));
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Written beside the target and renamed over it: the GIF appears whole or not at all.
    let staged = tempfile::NamedTempFile::new_in(&parent)
        .map_err(|e| invalid(format!("cannot write into {}: {e}", parent.display())))?;
    let bar = progress_bar(scenario.settings.n_steps() as u64, "simulating");
    let mut done = 0;
    let traj = scenario
        .run(&mut |k| {
            bar.inc((k - done) as u64);
            done = k;
        })
        .map_err(failed)?;
    bar.finish_and_clear();
    let samples = (span / scenario.settings.step_s).round() as usize + 1;
    let motion = flexlink_report::motion::LinkMotion::of(&scenario, &traj, samples, frames);
    let bytes = flexlink_report::gif::encode(&motion, size, fps, &scenario.name)
        .map_err(|e| failed(format!("encoding the GIF: {e}")))?;
    std::fs::write(staged.path(), &bytes)
        .and_then(|()| {
            use std::os::unix::fs::PermissionsExt;
            // A temporary file is private; the GIF is an ordinary file.
            staged
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644))
        })
        .map_err(|e| invalid(format!("cannot write {}: {e}", out.display())))?;
    staged
        .persist(out)
        .map_err(|e| invalid(format!("cannot write {}: {}", out.display(), e.error)))?;
    say!(
        "wrote {} ({} frames, {:.1} s at {fps} fps, deflection x {})",
        out.display(),
        motion.t.len(),
        span,
        motion.exaggeration
    )?;
    Ok(())
}

fn cmd_run(path: &Path, out: &Path, plots: bool, compare_nominal: bool) -> Result<(), Failure> {
    let scenario = Scenario::from_path(path).map_err(invalid)?;
    let dir = OutputDir::create(out).map_err(invalid)?;
    let steps = scenario.settings.n_steps() as u64;
    let bar = progress_bar(steps * if compare_nominal { 2 } else { 1 }, "simulating");
    let tick = |k: usize, done: &mut usize| {
        bar.inc((k - *done) as u64);
        *done = k;
    };
    // Steps restart from 0 in the nominal twin's run.
    let mut done = 0;
    let outcome = flexlink::studies::run::run_scenario(&scenario, compare_nominal, &mut |k| {
        if k < done {
            done = 0;
        }
        tick(k, &mut done)
    })
    .map_err(failed)?;
    bar.finish_and_clear();
    let flexlink::studies::run::RunOutcome {
        trajectory: traj,
        nominal,
        report,
    } = outcome;
    let name = flexlink_report::printable(&scenario.name);
    dir.write(
        "trajectory.csv",
        &flexlink_report::closed_loop_csv(&traj, &scenario.plant).map_err(failed)?,
    )
    .map_err(invalid)?;
    dir.write_json("metrics.json", &report).map_err(invalid)?;
    if plots {
        flexlink_report::run::run_figures(&dir, &scenario, &traj, nominal.as_ref())
            .map_err(invalid)?;
    }
    let toml = flexlink::scenario::read_scenario_text(path).map_err(invalid)?;
    let html =
        flexlink_report::html::run_page(&dir, &scenario, &toml, &report, &traj).map_err(invalid)?;
    dir.write("report.html", html.as_bytes()).map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    say!(
        "{name}: {} s simulated, {steps} steps",
        scenario.settings.duration_s
    )?;
    emit(&metrics_lines(&report.metrics, scenario.ism.is_some()))?;
    if let (Some(dt), Some(dq)) = (report.max_abs_theta_deviation, report.max_abs_q_deviation) {
        say!(
            "  vs nominal run       max |theta - theta_nom| = {dt:.3e} rad, max |q - q_nom| = {dq:.3e}"
        )?;
    }
    if let Some(g) = &report.gain_check {
        say!("{}", g.summary())?;
    }
    say!("wrote {}", out.display())?;
    Ok(())
}

fn cmd_paper(out: &Path, plots: bool, damping_ratio: Option<f64>) -> Result<(), Failure> {
    if let Some(xi) = damping_ratio
        && !(xi.is_finite() && xi >= 0.0)
    {
        return Err(invalid(format!(
            "--damping-ratio must be a non-negative finite number, got {xi:?}"
        )));
    }
    let dir = OutputDir::create(out).map_err(invalid)?;
    let total = flexlink::studies::paper::total_study_steps().map_err(failed)?;
    let bar = progress_bar(total, "paper");
    let summary = flexlink_report::paper::reproduce(&dir, plots, damping_ratio, &|n| bar.inc(n))
        .map_err(failed)?;
    bar.finish_and_clear();
    let scenarios: Vec<Scenario> = flexlink::scenario::PAPER_SCENARIOS
        .iter()
        .filter_map(|(_, text)| Scenario::from_toml_str(text).ok())
        .collect();
    let html = flexlink_report::html::paper_page(&dir, &scenarios).map_err(invalid)?;
    dir.write("report.html", html.as_bytes()).map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&summary)?;
    say!("wrote {}", out.display())?;
    Ok(())
}

fn cmd_simulate(args: &SimulateArgs) -> Result<(), Failure> {
    let SimulateArgs {
        torque_step: torque,
        duration,
        step,
        preset,
        modes,
        damping_ratio,
        ref out,
        no_plots,
    } = *args;
    let plots = !no_plots;
    if !torque.is_finite() {
        return Err(invalid(format!(
            "--torque-step must be finite, got {torque:?}"
        )));
    }
    if !(step.is_finite() && step > 0.0 && step <= flexlink::scenario::MAX_STEP_S) {
        return Err(invalid(format!(
            "--step must be in (0, {}] s, got {step:?}",
            flexlink::scenario::MAX_STEP_S
        )));
    }
    if !(duration.is_finite() && duration >= step && duration <= flexlink::scenario::MAX_DURATION_S)
    {
        return Err(invalid(format!(
            "--duration must be in [step, {}] s, got {duration:?}",
            flexlink::scenario::MAX_DURATION_S
        )));
    }
    let settings = SimSettings {
        step_s: step,
        duration_s: duration,
        divergence_bound: flexlink::sim::DEFAULT_DIVERGENCE_BOUND,
    };
    settings
        .validate()
        .map_err(|e| invalid(format!("{e} (flags --duration, --step)")))?;
    let plant = match preset {
        PresetArg::Paper => {
            if modes != 1 {
                return Err(invalid(
                    "--modes: the paper preset has exactly one mode; use --preset beam",
                ));
            }
            FlexibleLink::paper(damping_ratio)
        }
        PresetArg::Beam => BeamParameters {
            modes,
            damping_ratio,
            normalization: ModeNormalization::Appendix,
            ..BeamParameters::default()
        }
        .coefficients()
        .and_then(FlexibleLink::new),
    }
    .map_err(|e| invalid(format!("{e} (command-line flag --{})", flag_of(&e))))?;
    let dir = OutputDir::create(out).map_err(invalid)?;
    let x0 = vec![0.0; plant.n_states()];
    let traj = simulate(
        &plant,
        &mut OpenLoop(|_| torque),
        &mut DisturbanceSignal::none(),
        &x0,
        &settings,
        &mut |_| {},
    )
    .map_err(failed)?;
    dir.write(
        "trajectory.csv",
        &flexlink_report::open_loop_csv(&traj, &plant).map_err(failed)?,
    )
    .map_err(invalid)?;
    if plots {
        let tip = &traj.tip_deflection;
        plot::save(
            &dir,
            "tip_deflection",
            &Figure {
                title: format!("Open loop: tip deflection under a {torque} N m torque step"),
                y_label: "w(L) (m)".to_string(),
                y_log10: false,
                series: vec![Series {
                    label: format!("{} mode(s)", plant.n_modes()),
                    t: &traj.t,
                    y: tip,
                    color: PALETTE[0],
                    dashed: false,
                }],
            },
        )
        .map_err(invalid)?;
    }
    dir.commit().map_err(invalid)?;
    let last = traj.state(traj.len() - 1);
    let p = plant.n_coords();
    say!(
        "open loop, {} mode(s), tau = {torque} N m for {duration} s:\n  final theta = {:.5} rad, theta_dot = {:.5} rad/s\n  max |tip deflection| = {:.5} m, final energy = {:.6} J",
        plant.n_modes(),
        last[0],
        last[p],
        tip_max(&traj.tip_deflection),
        traj.energy.last().copied().unwrap_or(0.0)
    )?;
    say!("wrote {}", out.display())?;
    Ok(())
}

fn tip_max(v: &[f64]) -> f64 {
    max_abs_deviation(v, &vec![0.0; v.len()])
}

fn flag_of(e: &flexlink::model::ModelError) -> &'static str {
    match e {
        flexlink::model::ModelError::InvalidParameter { name, .. } if name == "modes" => "modes",
        _ => "damping-ratio",
    }
}

/// `(name, text)` of the scenario files, or of the built-in `defaults` if none are given.
fn read_scenarios(
    files: &[PathBuf],
    defaults: &[(&str, &str)],
) -> Result<Vec<(String, String)>, Failure> {
    if files.is_empty() {
        return Ok(defaults
            .iter()
            .map(|(name, text)| (name.to_string(), text.to_string()))
            .collect());
    }
    files
        .iter()
        .map(|f| {
            flexlink::scenario::read_scenario_text(f)
                .map(|t| (f.display().to_string(), t))
                .map_err(invalid)
        })
        .collect()
}

fn cmd_sweep(
    files: &[PathBuf],
    axes: &[flexlink::studies::sweep::SweepAxis],
    out: &Path,
) -> Result<(), Failure> {
    let scenarios = read_scenarios(files, &flexlink::scenario::PAPER_SCENARIOS)?;
    let total = flexlink::studies::sweep::sweep_runs(scenarios.len(), axes).map_err(invalid)?;
    let dir = OutputDir::create(out).map_err(invalid)?;
    let bar = progress_bar(total as u64, "sweep");
    let points =
        flexlink::studies::sweep::run(&scenarios, axes, &|| bar.inc(1)).map_err(invalid)?;
    bar.finish_and_clear();
    let md = flexlink::studies::sweep::markdown(&points);
    dir.write("sweep.md", md.as_bytes()).map_err(invalid)?;
    dir.write(
        "sweep.csv",
        &flexlink::studies::sweep::csv(&points).map_err(failed)?,
    )
    .map_err(invalid)?;
    let html = flexlink_report::html::study_page("flexlink sweep", &md, &points, false, &scenarios);
    dir.write("report.html", html.as_bytes()).map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", out.display())?;
    Ok(())
}

fn cmd_montecarlo(
    files: &[PathBuf],
    axes: &[flexlink::studies::sweep::RandomAxis],
    samples: usize,
    seed: u64,
    out: &Path,
) -> Result<(), Failure> {
    if samples == 0 || samples > flexlink::studies::sweep::MAX_STUDY_RUNS {
        return Err(invalid(format!(
            "--samples must be in 1..={}, got {samples}",
            flexlink::studies::sweep::MAX_STUDY_RUNS
        )));
    }
    let scenarios = read_scenarios(files, &flexlink::scenario::PAPER_SCENARIOS[2..])?;
    let dir = OutputDir::create(out).map_err(invalid)?;
    let bar = progress_bar((scenarios.len() * samples) as u64, "monte carlo");
    let points =
        flexlink::studies::sweep::monte_carlo(&scenarios, axes, samples, seed, &|| bar.inc(1))
            .map_err(invalid)?;
    bar.finish_and_clear();
    let md = flexlink::studies::sweep::summary_markdown(&points);
    dir.write("montecarlo.md", md.as_bytes()).map_err(invalid)?;
    dir.write(
        "montecarlo.csv",
        &flexlink::studies::sweep::csv(&points).map_err(failed)?,
    )
    .map_err(invalid)?;
    let html =
        flexlink_report::html::study_page("flexlink montecarlo", &md, &points, true, &scenarios);
    dir.write("report.html", html.as_bytes()).map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", out.display())?;
    Ok(())
}

/// One axis of the matrix: `files` read and parsed, then `compare::axis`.
fn compare_entries(
    files: &[PathBuf],
    defaults: Vec<flexlink::studies::compare::Entry>,
    only: bool,
) -> Result<Vec<flexlink::studies::compare::Entry>, Failure> {
    let given = files
        .iter()
        .map(|f| {
            let text = flexlink::scenario::read_scenario_text(f).map_err(invalid)?;
            flexlink::studies::compare::Entry::parse(&f.display().to_string(), &text)
                .map_err(invalid)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(flexlink::studies::compare::axis(defaults, given, only))
}

fn cmd_compare(
    controller_files: &[PathBuf],
    condition_files: &[PathBuf],
    only: bool,
    out: &Path,
    plots: bool,
) -> Result<(), Failure> {
    let (builtin_controllers, builtin_conditions) = flexlink::studies::compare::defaults();
    let controllers = compare_entries(controller_files, builtin_controllers, only)?;
    let conditions = compare_entries(condition_files, builtin_conditions, only)?;
    let dir = OutputDir::create(out).map_err(invalid)?;
    let bar = progress_bar((controllers.len() * conditions.len()) as u64, "compare");
    let comparison = flexlink::studies::compare::run(
        flexlink::studies::compare::BASE,
        &controllers,
        &conditions,
        &|| bar.inc(1),
    )
    .map_err(invalid)?;
    bar.finish_and_clear();
    let md = flexlink_report::compare::write(&dir, &comparison, plots).map_err(invalid)?;
    dir.commit().map_err(invalid)?;
    emit(&md)?;
    say!("wrote {}", out.display())?;
    Ok(())
}

fn cmd_bench(json: bool, quick: bool) -> Result<(), Failure> {
    let report = crate::bench::run(quick);
    if json {
        say!("{}", serde_json::to_string(&report).map_err(failed)?)?;
    } else {
        emit(&report.table())?;
    }
    Ok(())
}
