//! `flexlink fmu`: FMI 2.0 co-simulation units of a scenario, packed by `flexlink-fmu`.

#[cfg(not(feature = "fmu"))]
use std::path::Path;
use std::path::PathBuf;

#[cfg(feature = "fmu")]
use crate::say;
use crate::terminal::Failure;
#[cfg(not(feature = "fmu"))]
use crate::terminal::failed;
#[cfg(feature = "fmu")]
use crate::terminal::invalid;

/// Flags of `flexlink fmu`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-fmu")]
    out: PathBuf,
}

/// The FMI units' shared library, embedded at build time (`--features fmu`).
#[cfg(feature = "fmu")]
static LIBRARY: &[u8] = include_bytes!(env!("FLEXLINK_FMI_LIBRARY"));

/// Run the command: pack the units with the embedded library (an installed
/// `flexlink`), else delegate to the packager built beside this binary (a checkout).
pub fn run(args: Args) -> Result<(), Failure> {
    #[cfg(feature = "fmu")]
    {
        flexlink_fmi::package::write_units(&args.out, args.scenario.as_deref(), LIBRARY)
            .map_err(invalid)?;
        say!(
            "wrote {}/flexlink_plant.fmu and flexlink_controller.fmu",
            args.out.display()
        )
    }
    #[cfg(not(feature = "fmu"))]
    delegate(args.scenario.as_deref(), args.out.as_path())
}

/// `flexlink-fmu --out OUT [SCENARIO]`, built first from a checkout if need be.
#[cfg(not(feature = "fmu"))]
fn delegate(scenario: Option<&Path>, out: &Path) -> Result<(), Failure> {
    let packager =
        super::built_beside_exe("flexlink-fmu", "flexlink-fmi", "fmi", "the FMI packager")?;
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
