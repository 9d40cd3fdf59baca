//! With the `fmu` (or `sdk`) feature, build the FMI units' shared library (the
//! `flexlink-fmi` cdylib), or the C library (`flexlink-capi`), release profile, into
//! this build's `OUT_DIR` with a nested cargo, for `flexlink fmu` (`flexlink sdk`) to
//! embed (`include_bytes!`): an installed `flexlink` then packs FMUs or writes the C SDK
//! with no checkout. Without the features this script does nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest.join("../..");
    if std::env::var_os("CARGO_FEATURE_FMU").is_some() {
        let lib = build_cdylib(&root, "fmi", "flexlink_fmi");
        println!("cargo:rustc-env=FLEXLINK_FMI_LIBRARY={}", lib.display());
    }
    if std::env::var_os("CARGO_FEATURE_SDK").is_some() {
        let lib = build_cdylib(&root, "capi", "flexlink_c");
        println!("cargo:rustc-env=FLEXLINK_C_LIBRARY={}", lib.display());
    }
}

/// Build the cdylib `name` of the crate in `root/dir`; its path.
fn build_cdylib(root: &Path, dir: &str, name: &str) -> PathBuf {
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
    let file = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("macos") => format!("lib{name}.dylib"),
        Ok("windows") => format!("{name}.dll"),
        _ => format!("lib{name}.so"),
    };
    target_dir.join(target).join("release").join(file)
}
