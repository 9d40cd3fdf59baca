//! The platforms a unit can carry a binary for: the FMI 2.0 folder names under
//! `binaries/` (`linux64`, `win64`) and the file names cargo gives the library there.

use std::fmt;
use std::path::{Path, PathBuf};

/// A platform of `binaries/<folder>/` that flexlink builds for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    /// Linux x86-64: `binaries/linux64/*.so`.
    Linux64,
    /// Windows x86-64 (built with `x86_64-pc-windows-gnu`): `binaries/win64/*.dll`.
    Win64,
}

impl Platform {
    /// Every platform, in the order a unit lists them.
    pub const ALL: [Platform; 2] = [Platform::Linux64, Platform::Win64];

    /// The FMI folder name (FMI 2.0 §2.1.5).
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The shared library's extension on the platform.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
        }
    }

    /// The file cargo writes for the `flexlink_fmi` cdylib on the platform.
    pub fn built_file(self) -> &'static str {
        match self {
            Platform::Linux64 => "libflexlink_fmi.so",
            Platform::Win64 => "flexlink_fmi.dll",
        }
    }

    /// The Rust target whose release folder holds the library when it is cross-built
    /// (`target/<triple>/release/`).
    pub fn rust_target(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
        }
    }

    /// The platform this program runs on, when it is one of ours.
    pub fn host() -> Option<Platform> {
        match (std::env::consts::OS, std::env::consts::ARCH) {
            ("linux", "x86_64") => Some(Platform::Linux64),
            ("windows", "x86_64") => Some(Platform::Win64),
            _ => None,
        }
    }

    /// Where a build beside the program `exe` left the library for this platform: next
    /// to `exe` (or in its `deps/`) when it is the program's own platform, else in the
    /// cross build's `target/<triple>/release/` of the same target directory.
    pub fn built_beside(self, exe: &Path) -> Option<PathBuf> {
        let dir = exe.parent()?;
        let mut candidates = Vec::new();
        if Platform::host() == Some(self) {
            candidates.push(dir.join(self.built_file()));
            candidates.push(dir.join("deps").join(self.built_file()));
        }
        // target/release/ or target/<triple>/release/: the target directory is one or
        // two levels up.
        for root in dir.ancestors().skip(1).take(2) {
            candidates.push(
                root.join(self.rust_target())
                    .join("release")
                    .join(self.built_file()),
            );
        }
        candidates.into_iter().find(|p| p.is_file())
    }

    /// The command that builds the library for this platform in a checkout.
    pub fn build_command(self) -> String {
        if Platform::host() == Some(self) {
            "cargo build --release -p flexlink-fmi".into()
        } else {
            format!(
                "cargo build --release --target {} -p flexlink-fmi",
                self.rust_target()
            )
        }
    }

    /// `linux64`/`linux` or `win64`/`windows`; the refusal lists the words accepted.
    pub fn parse(word: &str) -> Result<Platform, String> {
        match word {
            "linux64" | "linux" => Ok(Platform::Linux64),
            "win64" | "windows" => Ok(Platform::Win64),
            other => Err(format!(
                "platform `{other}` is not one flexlink builds: use linux64 (linux) or win64 \
                 (windows)"
            )),
        }
    }
}

impl fmt::Display for Platform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.folder())
    }
}

/// One platform's build of the units' shared library.
#[derive(Debug, Clone, Copy)]
pub struct Binary<'a> {
    /// Where it runs.
    pub platform: Platform,
    /// The library's bytes.
    pub library: &'a [u8],
}

/// `linux64, win64`: the platforms of `binaries`, for messages.
pub fn listed(platforms: impl IntoIterator<Item = Platform>) -> String {
    platforms
        .into_iter()
        .map(|p| p.folder())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_folder_parses_back_and_a_stranger_is_refused_with_the_words() {
        for p in Platform::ALL {
            assert_eq!(Platform::parse(p.folder()), Ok(p));
        }
        let e = Platform::parse("darwin64").unwrap_err();
        assert!(
            e.contains("darwin64") && e.contains("linux64") && e.contains("win64"),
            "{e}"
        );
    }
}
