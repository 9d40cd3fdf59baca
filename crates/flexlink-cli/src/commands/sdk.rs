//! `flexlink sdk --out DIR`: the C SDK of the controller and plant — `include/flexlink.h`,
//! `lib/libflexlink.so`, `lib/pkgconfig/flexlink.pc`, and an example loop — so that
//! `cc rig.c $(pkg-config --cflags --libs flexlink)` builds a rig loop against it.

use std::fs;
use std::path::{Path, PathBuf};

use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Flags of `flexlink sdk`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory (replaced whole when it holds an earlier SDK).
    #[arg(long, default_value = "flexlink-sdk")]
    out: PathBuf,
}

/// The header, as cbindgen made it (checked current by `cargo test -p flexlink-capi`).
const HEADER: &str = include_str!("../../../../capi/include/flexlink.h");

/// A complete rig loop against the plant, the C test program of `flexlink-capi`.
const EXAMPLE: &str = include_str!("../../../../capi/tests/rig.c");

/// The C library, embedded at build time (`--features sdk`).
#[cfg(feature = "sdk")]
static LIBRARY: &[u8] = include_bytes!(env!("FLEXLINK_C_LIBRARY"));

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let library = library()?;
    write_sdk(&args.out, &library)?;
    say!(
        "wrote {0}/include/flexlink.h, {0}/lib/libflexlink.so, {0}/lib/pkgconfig/flexlink.pc \
         and the example {0}/share/flexlink/rig.c\n\
         build a rig loop:\n  export PKG_CONFIG_PATH={0}/lib/pkgconfig\n  \
         cc {0}/share/flexlink/rig.c $(pkg-config --cflags --libs flexlink) -o rig\n  \
         ./rig scenarios/quanser_rfl.toml",
        args.out.display()
    )
}

#[cfg(feature = "sdk")]
fn library() -> Result<Vec<u8>, Failure> {
    Ok(LIBRARY.to_vec())
}

/// The library built beside this binary (`cargo build --release` builds it), built
/// first from a checkout if need be.
#[cfg(not(feature = "sdk"))]
fn library() -> Result<Vec<u8>, Failure> {
    let path =
        super::built_beside_exe("libflexlink_c.so", "flexlink-capi", "capi", "the C library")?;
    fs::read(&path).map_err(|e| failed(format!("cannot read {}: {e}", path.display())))
}

/// Write the SDK into a staging directory beside `out`, then move it into place: the
/// directory appears whole or not at all. An existing `out` is replaced only when it
/// is empty or holds an earlier SDK (its `include/flexlink.h`).
fn write_sdk(out: &Path, library: &[u8]) -> Result<(), Failure> {
    let io = |what: &Path, e: std::io::Error| failed(format!("{}: {e}", what.display()));
    let empty = fs::read_dir(out).is_ok_and(|mut d| d.next().is_none());
    if out.exists() && !empty && !out.join("include/flexlink.h").is_file() {
        return Err(invalid(format!(
            "{} exists and is not a flexlink SDK: choose another --out",
            out.display()
        )));
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
    let parent = parent.canonicalize().map_err(|e| io(&parent, e))?;
    let name = out
        .file_name()
        .ok_or_else(|| invalid(format!("--out {} names no directory", out.display())))?;
    let target = parent.join(name);
    let staging = tempfile::Builder::new()
        .prefix(".flexlink-sdk-")
        .tempdir_in(&parent)
        .map_err(|e| io(&parent, e))?;
    let root = staging.path();
    let pc = format!(
        "prefix={}\nlibdir=${{prefix}}/lib\nincludedir=${{prefix}}/include\n\n\
         Name: flexlink\nDescription: flexlink's robust predictive controller of a flexible link, from C\n\
         Version: {}\nLibs: -L${{libdir}} -Wl,-rpath,${{libdir}} -lflexlink -lm\nCflags: -I${{includedir}}\n",
        target.display(),
        env!("CARGO_PKG_VERSION")
    );
    for (rel, bytes) in [
        ("include/flexlink.h", HEADER.as_bytes()),
        ("lib/libflexlink.so", library),
        ("lib/pkgconfig/flexlink.pc", pc.as_bytes()),
        ("share/flexlink/rig.c", EXAMPLE.as_bytes()),
    ] {
        let path = root.join(rel);
        fs::create_dir_all(path.parent().expect("a file in a directory"))
            .map_err(|e| io(&path, e))?;
        fs::write(&path, bytes).map_err(|e| io(&path, e))?;
    }
    let staged = staging.keep();
    if target.exists() {
        let old = parent.join(format!(".flexlink-sdk-old-{}", std::process::id()));
        fs::rename(&target, &old).map_err(|e| io(&target, e))?;
        fs::rename(&staged, &target).map_err(|e| io(&target, e))?;
        let _ = fs::remove_dir_all(&old);
    } else {
        fs::rename(&staged, &target).map_err(|e| io(&target, e))?;
    }
    Ok(())
}
