//! `--platform` of `flexlink sdk` and `flexlink fmu`: Linux or Windows x86-64, and where
//! the libraries of each come from — embedded in this binary when it was built with
//! them (`--features fmu,sdk`, as `scripts/dist.sh` builds it), else a checkout's builds
//! (`target/release/`, and `target/x86_64-pc-windows-gnu/release/` for Windows).

use std::path::{Path, PathBuf};

use crate::terminal::{Failure, failed, invalid};

/// A platform flexlink builds for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Platform {
    /// Linux x86-64 (FMI folder `linux64`).
    #[value(alias = "linux64")]
    Linux,
    /// Windows x86-64, cross-built with `x86_64-pc-windows-gnu` (FMI folder `win64`).
    #[value(alias = "win64")]
    Windows,
}

/// One of the two libraries a platform needs: the C SDK's or the FMI units'.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Library {
    /// The C library (`flexlink-capi`).
    C,
    /// The FMI units' library (`flexlink-fmi`); without `--features fmu` the packager
    /// `flexlink-fmu` looks it up itself.
    #[cfg_attr(not(feature = "fmu"), allow(dead_code))]
    Fmi,
}

/// The names of one library: its crate, the crate's folder in a checkout, cargo's file
/// stem for it, and how messages call it.
struct About {
    package: &'static str,
    dir: &'static str,
    stem: &'static str,
    what: &'static str,
}

impl Library {
    fn about(self) -> About {
        match self {
            Library::C => About {
                package: "flexlink-capi",
                dir: "capi",
                stem: "flexlink_c",
                what: "the C library",
            },
            Library::Fmi => About {
                package: "flexlink-fmi",
                dir: "fmi",
                stem: "flexlink_fmi",
                what: "the FMI library",
            },
        }
    }
}

impl Platform {
    /// Every platform.
    pub const ALL: [Platform; 2] = [Platform::Linux, Platform::Windows];

    /// The platform this binary runs on.
    pub fn host() -> Platform {
        if cfg!(windows) {
            Platform::Windows
        } else {
            Platform::Linux
        }
    }

    /// `linux` or `windows`, as `--platform` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Platform::Linux => "linux",
            Platform::Windows => "windows",
        }
    }

    /// The word for this platform where `library` is asked for: the FMI folder for the
    /// units (`flexlink fmu --platform win64`), the name for the SDK.
    fn word(self, library: Library) -> &'static str {
        match library {
            Library::C => self.name(),
            Library::Fmi => self.fmi_folder(),
        }
    }

    /// The FMI 2.0 folder of `binaries/`.
    pub fn fmi_folder(self) -> &'static str {
        match self {
            Platform::Linux => "linux64",
            Platform::Windows => "win64",
        }
    }

    fn rust_target(self) -> &'static str {
        match self {
            Platform::Linux => "x86_64-unknown-linux-gnu",
            Platform::Windows => "x86_64-pc-windows-gnu",
        }
    }

    /// The file name cargo gives `library` on this platform.
    pub fn file(self, library: Library) -> String {
        match self {
            Platform::Linux => format!("lib{}.so", library.about().stem),
            Platform::Windows => format!("{}.dll", library.about().stem),
        }
    }

    /// The command that builds `library` for this platform in a checkout.
    pub fn build_command(self, library: Library) -> String {
        if self == Platform::host() {
            format!("cargo build --release -p {}", library.about().package)
        } else {
            format!(
                "cargo build --release --target {} -p {}",
                self.rust_target(),
                library.about().package
            )
        }
    }
}

/// `library` for `platform` as embedded in this binary at build time, if it was.
pub fn embedded(platform: Platform, library: Library) -> Option<&'static [u8]> {
    #[cfg(feature = "sdk")]
    if platform == Platform::host() && library == Library::C {
        return Some(include_bytes!(env!("FLEXLINK_C_LIBRARY")));
    }
    #[cfg(feature = "fmu")]
    if platform == Platform::host() && library == Library::Fmi {
        return Some(include_bytes!(env!("FLEXLINK_FMI_LIBRARY")));
    }
    #[cfg(flexlink_win64_c)]
    if platform == Platform::Windows && library == Library::C {
        return Some(include_bytes!(env!("FLEXLINK_C_WIN64_LIBRARY")));
    }
    #[cfg(flexlink_win64_fmi)]
    if platform == Platform::Windows && library == Library::Fmi {
        return Some(include_bytes!(env!("FLEXLINK_FMI_WIN64_LIBRARY")));
    }
    let _ = (platform, library);
    None
}

/// Where a checkout's cross build for `platform` left `library`, beside this binary's
/// target directory (`target/release/flexlink` → `target/<triple>/release/`).
fn cross_built(platform: Platform, library: Library) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    dir.ancestors()
        .skip(1)
        .take(2)
        .map(|root| {
            root.join(platform.rust_target())
                .join("release")
                .join(platform.file(library))
        })
        .find(|p| p.is_file())
}

/// The platforms for which `library` is at hand: embedded, cross-built, or (the host)
/// built on demand in a checkout.
pub fn available(library: Library) -> Vec<Platform> {
    Platform::ALL
        .into_iter()
        .filter(|&p| {
            p == Platform::host()
                || embedded(p, library).is_some()
                || cross_built(p, library).is_some()
        })
        .collect()
}

/// The bytes of `library` for `platform`: embedded, else a checkout's build (the host's
/// built first if need be), else refused naming the platforms at hand.
pub fn bytes(platform: Platform, library: Library) -> Result<Vec<u8>, Failure> {
    if let Some(b) = embedded(platform, library) {
        return Ok(b.to_vec());
    }
    let path = if platform == Platform::host() {
        super::built_beside_exe(
            &platform.file(library),
            library.about().package,
            library.about().dir,
            library.about().what,
        )?
    } else {
        cross_built(platform, library).ok_or_else(|| not_built(platform, library))?
    };
    read(&path)
}

/// The refusal of a platform whose `library` is not at hand.
pub fn not_built(platform: Platform, library: Library) -> Failure {
    let names: Vec<&str> = available(library)
        .into_iter()
        .map(|p| p.word(library))
        .collect();
    invalid(format!(
        "--platform {}: {} for {} is not built into this flexlink nor beside it (build it with \
         `{}` in a flexlink checkout); available: {}",
        platform.word(library),
        library.about().what,
        platform.word(library),
        platform.build_command(library),
        names.join(", ")
    ))
}

fn read(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path).map_err(|e| failed(format!("cannot read {}: {e}", path.display())))
}
