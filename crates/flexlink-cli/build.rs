//! With the `fmu` (or `sdk`) feature, the FMI units' shared library (the `flexlink-fmi`
//! cdylib), or the C library (`flexlink-capi`), for `flexlink fmu` (`flexlink sdk`) to
//! embed (`include_bytes!`): an installed `flexlink` then packs FMUs or writes the C SDK
//! with no checkout. The library is built, release profile, into this build's `OUT_DIR`
//! with a nested cargo — or taken from `FLEXLINK_PREBUILT_LIBS=DIR` when a build of the
//! same target left it there (`scripts/dist.sh`: one build of the core, not three).
//! `FLEXLINK_WINDOWS_LIBS=DIR` (the cross build's `target/x86_64-pc-windows-gnu/release`)
//! embeds the Windows DLLs too, for `--platform windows`. Without the features this
//! script does nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=FLEXLINK_PREBUILT_LIBS");
    println!("cargo:rerun-if-env-changed=FLEXLINK_WINDOWS_LIBS");
    println!("cargo::rustc-check-cfg=cfg(flexlink_win64_c, flexlink_win64_fmi)");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest.join("../..");
    let prebuilt = std::env::var_os("FLEXLINK_PREBUILT_LIBS").map(PathBuf::from);
    let windows = std::env::var_os("FLEXLINK_WINDOWS_LIBS").map(PathBuf::from);
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    for (feature, dir, name, env, cfg) in [
        (
            "CARGO_FEATURE_FMU",
            "fmi",
            "flexlink_fmi",
            "FLEXLINK_FMI_LIBRARY",
            "flexlink_win64_fmi",
        ),
        (
            "CARGO_FEATURE_SDK",
            "capi",
            "flexlink_c",
            "FLEXLINK_C_LIBRARY",
            "flexlink_win64_c",
        ),
    ] {
        if std::env::var_os(feature).is_none() {
            continue;
        }
        let lib = match &prebuilt {
            Some(d) => existing(d.join(file_name(&os, name))),
            None => build_cdylib(&root, dir, &file_name(&os, name)),
        };
        println!("cargo:rustc-env={env}={}", lib.display());
        if let Some(d) = windows.as_ref().filter(|_| os != "windows") {
            let dll = existing(d.join(file_name("windows", name)));
            let win_env = env.replace("_LIBRARY", "_WIN64_LIBRARY");
            println!("cargo:rustc-env={win_env}={}", dll.display());
            println!("cargo:rustc-cfg={cfg}");
        }
    }
}

/// The file cargo gives the cdylib `name` on `os`.
fn file_name(os: &str, name: &str) -> String {
    match os {
        "macos" => format!("lib{name}.dylib"),
        "windows" => format!("{name}.dll"),
        _ => format!("lib{name}.so"),
    }
}

/// `path`, watched, or a build failure that names it.
fn existing(path: PathBuf) -> PathBuf {
    assert!(
        path.is_file(),
        "{} is not there: build it first (scripts/dist.sh builds it)",
        path.display()
    );
    println!("cargo:rerun-if-changed={}", path.display());
    path
}

/// Build the cdylib of the crate in `root/dir` (its file `file`); its path.
fn build_cdylib(root: &Path, dir: &str, file: &str) -> PathBuf {
    let krate = root.join(dir);
    for watched in [
        krate.join("src"),
        krate.join("Cargo.toml"),
        root.join("crates/flexlink/src"),
        root.join("crates/flexlink/Cargo.toml"),
    ] {
        println!("cargo:rerun-if-changed={}", watched.display());
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    let target_dir = out.join(format!("{dir}-target"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let mut build = Command::new(cargo);
    build
        .args(["build", "--release", "--lib", "--locked", "--manifest-path"])
        .arg(krate.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir);
    if let Ok(target) = std::env::var("TARGET") {
        build.args(["--target", &target]);
    }
    // The outer build's own settings are not the nested one's.
    for var in [
        "CARGO_TARGET_DIR",
        "RUSTFLAGS",
        "CARGO_ENCODED_RUSTFLAGS",
        "CARGO_MAKEFLAGS",
    ] {
        build.env_remove(var);
    }
    let status = build.status().expect("cargo runs");
    assert!(status.success(), "building the library of {dir}/ failed");
    let target = std::env::var("TARGET").expect("set by cargo");
    target_dir.join(target).join("release").join(file)
}
