//! `flexlink fmu`: FMI 2.0 co-simulation units of a scenario, packed by `flexlink-fmu`.

use std::path::{Path, PathBuf};

use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Flags of `flexlink fmu`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-fmu")]
    out: PathBuf,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let (scenario, out) = (args.scenario.as_deref(), args.out.as_path());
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
