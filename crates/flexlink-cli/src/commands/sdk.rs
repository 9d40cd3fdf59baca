//! `flexlink sdk --out DIR [--platform linux|windows]`: the C SDK of the controller and
//! plant — `include/flexlink.h`, the library, and an example loop. For Linux,
//! `lib/libflexlink.so` and `lib/pkgconfig/flexlink.pc`, so that
//! `cc rig.c $(pkg-config --cflags --libs flexlink)` builds a rig loop; for Windows,
//! `lib/flexlink.dll` and its MinGW import library `lib/libflexlink.dll.a`.

use std::fs;
use std::path::{Path, PathBuf};

use super::platform::{self, Library, Platform};
use crate::say;
use crate::terminal::{Failure, failed, invalid};

/// Flags of `flexlink sdk`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory (replaced whole when it holds an earlier SDK).
    #[arg(long, default_value = "flexlink-sdk")]
    out: PathBuf,
    /// The platform whose library the SDK carries (default: this one).
    #[arg(long)]
    platform: Option<Platform>,
}

/// The header, as cbindgen made it (checked current by `cargo test -p flexlink-capi`).
const HEADER: &str = include_str!("../../../../capi/include/flexlink.h");

/// A complete rig loop against the plant, the C test program of `flexlink-capi`.
const EXAMPLE: &str = include_str!("../../../../capi/tests/rig.c");

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let target = args.platform.unwrap_or_else(Platform::host);
    let library = platform::bytes(target, Library::C)?;
    match target {
        Platform::Linux => {
            write_sdk(&args.out, |root| linux_files(root, library))?;
            say!(
                "wrote {0}/include/flexlink.h, {0}/lib/libflexlink.so, {0}/lib/pkgconfig/flexlink.pc \
                 and the example {0}/share/flexlink/rig.c\n\
                 build a rig loop:\n  export PKG_CONFIG_PATH={0}/lib/pkgconfig\n  \
                 cc {0}/share/flexlink/rig.c $(pkg-config --cflags --libs flexlink) -o rig\n  \
                 ./rig scenarios/quanser_rfl.toml",
                args.out.display()
            )
        }
        Platform::Windows => {
            let import = super::import_library::gnu(&library, "flexlink.dll")?;
            write_sdk(&args.out, |_| {
                Ok(vec![
                    ("lib/flexlink.dll".into(), library),
                    ("lib/libflexlink.dll.a".into(), import),
                ])
            })?;
            say!(
                "wrote {0}/include/flexlink.h, {0}/lib/flexlink.dll, its import library \
                 {0}/lib/libflexlink.dll.a and the example {0}/share/flexlink/rig.c\n\
                 build a rig loop with MinGW-w64 (x86_64-w64-mingw32-gcc, or gcc in MSYS2):\n  \
                 x86_64-w64-mingw32-gcc {0}/share/flexlink/rig.c -I {0}/include -L {0}/lib \
                 -lflexlink -o rig.exe\n  \
                 copy {0}/lib/flexlink.dll beside rig.exe (Windows looks for it there), then \
                 rig.exe scenarios\\quanser_rfl.toml",
                args.out.display()
            )
        }
    }
}

/// The Linux library and its pkg-config file, for an SDK that will live at `root`.
fn linux_files(root: &Path, library: Vec<u8>) -> Result<Vec<(String, Vec<u8>)>, Failure> {
    let pc = format!(
        "prefix={}\nlibdir=${{prefix}}/lib\nincludedir=${{prefix}}/include\n\n\
         Name: flexlink\nDescription: flexlink's robust predictive controller of a flexible link, from C\n\
         Version: {}\nLibs: -L${{libdir}} -Wl,-rpath,${{libdir}} -lflexlink -lm\nCflags: -I${{includedir}}\n",
        root.display(),
        env!("CARGO_PKG_VERSION")
    );
    Ok(vec![
        ("lib/libflexlink.so".into(), library),
        ("lib/pkgconfig/flexlink.pc".into(), pc.into_bytes()),
    ])
}

/// Write the header, the example and the platform's `files` (given the SDK's final
/// path) into a staging directory beside `out`, then move it into place: the directory
/// appears whole or not at all. An existing `out` is replaced only when it is empty or
/// holds an earlier SDK (its `include/flexlink.h`).
fn write_sdk(
    out: &Path,
    files: impl FnOnce(&Path) -> Result<Vec<(String, Vec<u8>)>, Failure>,
) -> Result<(), Failure> {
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
    let mut all = vec![
        ("include/flexlink.h".to_string(), HEADER.as_bytes().to_vec()),
        (
            "share/flexlink/rig.c".to_string(),
            EXAMPLE.as_bytes().to_vec(),
        ),
    ];
    all.extend(files(&target)?);
    for (rel, bytes) in &all {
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
