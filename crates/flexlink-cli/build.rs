//! With the `fmu` feature, tell `flexlink fmu` where cargo put the FMI shared library:
//! the `flexlink-fmi` dependency is built as rlib and cdylib in one rustc call, into the
//! `deps/` directory beside this build script's output, before this crate compiles and
//! embeds it (`include_bytes!`).

use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_FMU").is_none() {
        return;
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    // OUT_DIR is <target>/<profile>/build/<package>-<hash>/out.
    let deps = out
        .ancestors()
        .nth(3)
        .expect("OUT_DIR has the layout cargo gives it")
        .join("deps");
    let file = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("macos") => "libflexlink_fmi.dylib",
        Ok("windows") => "flexlink_fmi.dll",
        _ => "libflexlink_fmi.so",
    };
    println!(
        "cargo:rustc-env=FLEXLINK_FMI_LIBRARY={}",
        deps.join(file).display()
    );
}
