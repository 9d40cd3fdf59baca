//! The firmware project `flexlink firmware` writes: a standalone Cargo project for
//! `thumbv7em-none-eabihf` (cortex-m-rt, semihosting) with the core's sources beside it
//! and the scenario's controller and replay compiled in as constants.

use std::fmt::Write;

use super::{CoreController, Precision, Replay, Target};
use crate::output::{OutputDir, ReportError};

/// The ELF `cargo build --release` makes, under `target/thumbv7em-none-eabihf/release/`.
pub const ELF_NAME: &str = "flexlink-firmware";

/// The core's sources, vendored into the project so that it builds on its own.
const CORE_SOURCES: [(&str, &str); 10] = [
    ("lib.rs", include_str!("../../../flexlink-core/src/lib.rs")),
    (
        "ampc.rs",
        include_str!("../../../flexlink-core/src/ampc.rs"),
    ),
    (
        "cholesky.rs",
        include_str!("../../../flexlink-core/src/cholesky.rs"),
    ),
    (
        "discretize.rs",
        include_str!("../../../flexlink-core/src/discretize.rs"),
    ),
    (
        "horizon.rs",
        include_str!("../../../flexlink-core/src/horizon.rs"),
    ),
    (
        "kernel.rs",
        include_str!("../../../flexlink-core/src/kernel.rs"),
    ),
    (
        "link.rs",
        include_str!("../../../flexlink-core/src/link.rs"),
    ),
    (
        "real.rs",
        include_str!("../../../flexlink-core/src/real.rs"),
    ),
    ("rk4.rs", include_str!("../../../flexlink-core/src/rk4.rs")),
    (
        "selfcheck.rs",
        include_str!("../../../flexlink-core/src/selfcheck.rs"),
    ),
];

/// The names of the vendored core files (a test checks they are all of the core's).
pub fn core_source_names() -> impl Iterator<Item = &'static str> {
    CORE_SOURCES.iter().map(|(name, _)| *name)
}

const CORE_MANIFEST: &str = include_str!("../../../flexlink-core/Cargo.toml");
const MAIN: &str = include_str!("template/main.rs");
const MEASURE: &str = include_str!("template/measure.rs");
const MANIFEST: &str = include_str!("template/Cargo.toml");
const LOCK: &str = include_str!("template/Cargo.lock");
const BUILD: &str = include_str!("../../../../firmware/qemu-check/build.rs");
const MEMORY: &str = include_str!("../../../../firmware/qemu-check/memory.x");

/// The core's manifest outside the workspace: the package fields spelled out, the
/// sources beside it, no dev-dependencies.
fn core_manifest() -> String {
    let own = CORE_MANIFEST
        .split("[dev-dependencies]")
        .next()
        .unwrap_or(CORE_MANIFEST);
    let mut text = own
        .replace("version.workspace = true", "version = \"0.1.0\"")
        .replace("edition.workspace = true", "edition = \"2024\"")
        .replace(
            "license.workspace = true",
            "license = \"MIT OR Apache-2.0\"",
        );
    text.push_str("\n[lib]\npath = \"lib.rs\"\n");
    text
}

/// `.cargo/config.toml`: the target, cortex-m-rt's linker script, and the CPU (whose
/// FPU the code uses: single precision on the M4F, double on the M7).
fn cargo_config(target: Target) -> String {
    format!(
        "[build]\ntarget = \"thumbv7em-none-eabihf\"\n\n[target.thumbv7em-none-eabihf]\n\
         rustflags = [\"-C\", \"link-arg=-Tlink.x\", \"-C\", \"target-cpu={}\"]\n",
        target.cpu()
    )
}

/// `xs` as a Rust array of `f64` literals (shortest round-trip: the same bits back).
fn array(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn matrix<const N: usize>(rows: &[[f64; N]]) -> String {
    let items: Vec<String> = rows.iter().map(|r| array(r)).collect();
    format!("[{}]", items.join(", "))
}

/// `src/controller.rs`: the resolved settings as one constant, the type of the
/// controller.
fn controller_source(core: &CoreController, precision: Precision) -> String {
    let spec = &core.spec;
    let link = &spec.link;
    let nx = core.n_states();
    let nz = nx + (spec.filter_pole != 0.0) as usize;
    let mut s = String::new();
    let _ = write!(
        s,
        "//! The scenario's AMPC, resolved by `flexlink firmware` (do not edit: generate again).\n\n\
         use flexlink_core::ampc::{{Ampc, AmpcError, AmpcSpec}};\n\
         use flexlink_core::discretize::Discretization;\n\
         use flexlink_core::link::LinkDynamics;\n\n\
         /// The scalar the controller computes in.\npub type Scalar = {precision};\n\
         /// Model states.\npub const NX: usize = {nx};\n\
         /// Predicted states (the model's, and the command filter's).\npub const NZ: usize = {nz};\n\
         /// Augmented states.\npub const NA: usize = {na};\n\
         /// Moves of the control horizon.\npub const NC: usize = {nc};\n\
         /// The controller.\npub type Controller = Ampc<NX, NZ, NA, NC, Scalar>;\n\n\
         /// The settings, in `f64`.\nconst SPEC: AmpcSpec<f64> = AmpcSpec {{\n    \
         link: LinkDynamics {{\n        n_modes: {modes},\n        \
         transverse: {transverse},\n        modal_inverse: {inverse},\n        \
         modal_inverse_c: {inverse_c},\n        damping: {damping},\n        \
         stiffness: {stiffness},\n        schur_at_rest: {schur:?},\n        \
         hub_damping: {hub:?},\n        coulomb_friction_nm: {coulomb:?},\n        \
         coulomb_smoothing_rad_s: {smoothing:?},\n        torque_per_input: {kt:?},\n        \
         dead_zone: {dead:?},\n    }},\n    \
         outputs: {outputs},\n    reference: {reference},\n    q_weights: {q},\n    \
         r_weights: {r},\n    nc: NC,\n    np: {np},\n    sample_time_s: {dt:?},\n    \
         discretization: Discretization::{discretization:?},\n    filter_pole: {pole:?},\n}};\n\n\
         /// The controller with the scenario's settings, rounded once to [`Scalar`].\n\
         pub fn controller() -> Result<Controller, AmpcError> {{\n    \
         Controller::new(&SPEC.cast())\n}}\n",
        precision = precision.name(),
        na = nz + 2,
        nc = spec.nc,
        modes = link.n_modes,
        transverse = matrix(&link.transverse),
        inverse = matrix(&link.modal_inverse),
        inverse_c = array(&link.modal_inverse_c),
        damping = array(&link.damping),
        stiffness = array(&link.stiffness),
        schur = link.schur_at_rest,
        hub = link.hub_damping,
        coulomb = link.coulomb_friction_nm,
        smoothing = link.coulomb_smoothing_rad_s,
        kt = link.torque_per_input,
        dead = link.dead_zone,
        outputs = matrix(&spec.outputs),
        reference = array(&spec.reference),
        q = array(&spec.q_weights),
        r = array(&spec.r_weights),
        np = spec.np,
        dt = spec.sample_time_s,
        discretization = spec.discretization,
        pole = spec.filter_pole,
    );
    s
}

/// `src/replay.rs`: the samples, one line each.
fn replay_source(replay: &Replay, measure: bool) -> String {
    let n = replay.len();
    let mut s = format!(
        "//! The samples the firmware replays (the run `flexlink firmware` was given, or the initial state).\n\n\
         use crate::controller::NX;\n\n\
         /// Whether the firmware measures its steps instead of printing their commands.\n\
         pub const MEASURE: bool = {measure};\n\n\
         /// Number of samples.\npub const SAMPLES: usize = {n};\n\n\
         /// Their times (s).\npub static T: [f64; SAMPLES] = [\n"
    );
    for t in &replay.t {
        let _ = writeln!(s, "    {t:?},");
    }
    s.push_str("];\n\n/// Their states.\npub static STATES: [[f64; NX]; SAMPLES] = [\n");
    for k in 0..n {
        let _ = writeln!(s, "    {},", array(replay.state(k)));
    }
    s.push_str("];\n");
    s
}

/// What a project is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// The microcontroller.
    pub target: Target,
    /// The scalar.
    pub precision: Precision,
    /// Whether the samples are a run's or the initial state alone.
    pub replayed: bool,
    /// Whether the firmware measures its steps instead of printing their commands.
    pub measure: bool,
}

fn readme(options: Options, scenario: &str) -> String {
    let Options {
        target, precision, ..
    } = options;
    let (board, cpu) = target.qemu();
    let what = if options.measure {
        "measures its steps over the replayed samples (at most 1000) and prints \
         `key=value` lines: instructions per step (median and maximum), the step's stack \
         and the controller's memory; run it under QEMU with `-icount shift=0,align=off` \
         (the figures are instructions, not cycles)"
    } else if options.replayed {
        "replays the measurements of a run and prints one `t,u` line per sample"
    } else {
        "steps once at the scenario's initial state and prints that `t,u` line (give \
         it a run's trajectory to replay)"
    };
    format!(
        "# flexlink firmware: {scenario}\n\n\
         Written by `flexlink firmware` for the {target} in `{precision}`. The scenario's AMPC \
         (`src/controller.rs`, its numbers compiled in) {what}, on semihosting stdout, then \
         exits through semihosting. `flexlink-core/` is the `no_std` core's source, so that the \
         project builds on its own.\n\n\
         ```console\n\
         rustup target add thumbv7em-none-eabihf\n\
         cargo build --release              # the target and CPU are in .cargo/config.toml\n\
         qemu-system-arm -M {board} -cpu {cpu} -nographic \\\n    \
         -semihosting-config enable=on,target=native \\\n    \
         -kernel target/thumbv7em-none-eabihf/release/{ELF_NAME}\n\
         ```\n\n\
         `expected_output.txt` holds what the core computes on the host in the same precision for \
         the same samples: the emulator's lines should equal it.\n",
        target = target.name(),
        precision = precision.name(),
    )
}

/// Write the project into `out` (whole or not at all) and return where it is.
pub fn write_project(
    out: &std::path::Path,
    scenario_name: &str,
    core: &CoreController,
    replay: &Replay,
    options: Options,
) -> Result<std::path::PathBuf, String> {
    let Options {
        target, precision, ..
    } = options;
    // The host's lines, to compare the emulator's with (a measuring firmware prints none).
    let expected = if options.measure {
        None
    } else {
        Some(core.host_lines(precision, replay)?)
    };
    let write = || -> Result<std::path::PathBuf, ReportError> {
        let dir = OutputDir::create(out)?;
        dir.write("Cargo.toml", MANIFEST.as_bytes())?;
        dir.write("Cargo.lock", LOCK.as_bytes())?;
        dir.write("build.rs", BUILD.as_bytes())?;
        dir.write("memory.x", MEMORY.as_bytes())?;
        dir.write(".cargo/config.toml", cargo_config(target).as_bytes())?;
        dir.write("src/main.rs", MAIN.as_bytes())?;
        dir.write("src/measure.rs", MEASURE.as_bytes())?;
        dir.write(
            "src/controller.rs",
            controller_source(core, precision).as_bytes(),
        )?;
        dir.write(
            "src/replay.rs",
            replay_source(replay, options.measure).as_bytes(),
        )?;
        dir.write("flexlink-core/Cargo.toml", core_manifest().as_bytes())?;
        for (name, text) in CORE_SOURCES {
            dir.write(&format!("flexlink-core/{name}"), text.as_bytes())?;
        }
        if let Some(lines) = &expected {
            dir.write("expected_output.txt", lines.as_bytes())?;
        }
        dir.write("README.md", readme(options, scenario_name).as_bytes())?;
        dir.commit()
    };
    write().map_err(|e| e.to_string())
}
