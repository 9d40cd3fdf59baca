//! `flexlink fmu`: FMI 2.0 co-simulation units of a scenario, each carrying the FMI
//! library of every platform at hand (`binaries/linux64`, `binaries/win64`).

use std::path::PathBuf;

use super::platform::Platform;
use crate::terminal::Failure;

/// Flags of `flexlink fmu`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "flexlink-fmu")]
    out: PathBuf,
    /// Platforms whose binaries the units carry, comma-separated, by their FMI folders
    /// `linux64`, `win64` or as `linux`, `windows` (default: every one built); a platform
    /// that is not built is refused.
    #[arg(long, value_delimiter = ',')]
    platform: Vec<Platform>,
}

/// Run the command: pack the units with the embedded libraries (an installed
/// `flexlink`), else delegate to the packager built beside this binary (a checkout).
pub fn run(args: Args) -> Result<(), Failure> {
    let mut asked = args.platform;
    asked.sort();
    asked.dedup();
    #[cfg(feature = "fmu")]
    return embedded::pack(args.scenario.as_deref(), &args.out, &asked);
    #[cfg(not(feature = "fmu"))]
    delegate::pack(args.scenario.as_deref(), &args.out, &asked)
}

/// Packing with the libraries embedded in this binary.
#[cfg(feature = "fmu")]
mod embedded {
    use std::path::Path;

    use flexlink_fmi::platform::{Binary, Platform as Folder};

    use super::super::platform::{self, Library, Platform};
    use crate::say;
    use crate::terminal::{Failure, invalid};

    pub fn pack(scenario: Option<&Path>, out: &Path, asked: &[Platform]) -> Result<(), Failure> {
        let at_hand: Vec<Platform> = Platform::ALL
            .into_iter()
            .filter(|&p| platform::embedded(p, Library::Fmi).is_some())
            .collect();
        let wanted = if asked.is_empty() { &at_hand } else { asked };
        let mut binaries = Vec::new();
        for &p in wanted {
            let library = platform::embedded(p, Library::Fmi)
                .ok_or_else(|| platform::not_built(p, Library::Fmi))?;
            let platform = match p {
                Platform::Linux => Folder::Linux64,
                Platform::Windows => Folder::Win64,
            };
            binaries.push(Binary { platform, library });
        }
        flexlink_fmi::package::write_units(out, scenario, &binaries).map_err(invalid)?;
        let folders: Vec<&str> = wanted.iter().map(|p| p.fmi_folder()).collect();
        say!(
            "wrote {}/flexlink_plant.fmu and flexlink_controller.fmu, with binaries for {}",
            out.display(),
            folders.join(", ")
        )?;
        for p in Platform::ALL.into_iter().filter(|p| !at_hand.contains(p)) {
            say!(
                "note: no {} binary in the units (this flexlink was built without it)",
                p.fmi_folder()
            )?;
        }
        Ok(())
    }
}

/// `flexlink-fmu --out OUT [--platform P,...] [SCENARIO]`, built first from a checkout if
/// need be.
#[cfg(not(feature = "fmu"))]
mod delegate {
    use std::path::Path;

    use super::super::platform::Platform;
    use crate::terminal::{Failure, failed};

    pub fn pack(scenario: Option<&Path>, out: &Path, asked: &[Platform]) -> Result<(), Failure> {
        let packager = super::super::built_beside_exe(
            &format!("flexlink-fmu{}", std::env::consts::EXE_SUFFIX),
            "flexlink-fmi",
            "fmi",
            "the FMI packager",
        )?;
        let mut command = std::process::Command::new(&packager);
        command.arg("--out").arg(out);
        if !asked.is_empty() {
            let folders: Vec<&str> = asked.iter().map(|p| p.fmi_folder()).collect();
            command.arg("--platform").arg(folders.join(","));
        }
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
}
