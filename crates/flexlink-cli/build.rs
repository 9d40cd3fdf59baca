//! With the `fmu` feature, build the FMI units' shared library (the `flexlink-fmi`
//! cdylib, release profile) into this build's `OUT_DIR` with a nested cargo, for
//! `flexlink fmu` to embed (`include_bytes!`): an installed `flexlink` then packs FMUs
//! with no checkout. Without the feature this script does nothing.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_FMU").is_none() {
        return;
    }
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let fmi = manifest.join("../../fmi");
    for dir in [
        "src",
        "Cargo.toml",
        "../crates/flexlink/src",
        "../crates/flexlink/Cargo.toml",
    ] {
        println!("cargo:rerun-if-changed={}", fmi.join(dir).display());
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    let target_dir = out.join("fmi-target");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let mut build = Command::new(cargo);
    build
        .args(["build", "--release", "--lib", "--locked", "--manifest-path"])
        .arg(fmi.join("Cargo.toml"))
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
    assert!(
        status.success(),
        "building the FMI library (flexlink-fmi) failed"
    );
    let target = std::env::var("TARGET").expect("set by cargo");
    let file = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("macos") => "libflexlink_fmi.dylib",
        Ok("windows") => "flexlink_fmi.dll",
        _ => "libflexlink_fmi.so",
    };
    let library = target_dir.join(target).join("release").join(file);
    println!("cargo:rustc-env=FLEXLINK_FMI_LIBRARY={}", library.display());
}
