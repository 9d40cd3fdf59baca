//! The C door as a C user meets it: the checked-in `include/flexlink.h` is what cbindgen
//! makes of the sources, and a C program compiled by the system `cc` against the built
//! library drives the controller against the plant — `flexlink run`'s loop — and gets
//! `flexlink run`'s commands, bit for bit; null and wrong-length arguments are statuses.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexlink::scenario::Scenario;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_checked_in_header_is_current() {
    let config = cbindgen::Config::from_file(crate_dir().join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::generate_with_config(crate_dir(), config)
        .unwrap()
        .write(&mut generated);
    let path = crate_dir().join("include/flexlink.h");
    if std::env::var_os("FLEXLINK_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/flexlink.h is stale: run FLEXLINK_BLESS=1 cargo test -p flexlink-capi --release"
    );
}

/// The directory of the built `libflexlink_c.so`: this test's `target/<profile>`.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_path_buf()
}

fn compile(out: &Path) -> PathBuf {
    let lib = library_dir();
    assert!(lib.join("libflexlink_c.so").exists(), "{}", lib.display());
    let exe = out.join("rig");
    let status = Command::new("cc")
        .arg(crate_dir().join("tests/rig.c"))
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg("-L")
        .arg(&lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lflexlink_c", "-lm", "-Wall", "-Werror", "-std=c99", "-o"])
        .arg(&exe)
        .status()
        .expect("the system C compiler `cc` runs");
    assert!(status.success(), "cc failed");
    exe
}

#[test]
fn a_c_rig_loop_equals_flexlink_run() {
    let tmp = tempfile::tempdir().unwrap();
    let exe = compile(tmp.path());
    let repo = crate_dir().join("..");
    for scenario in [
        "scenarios/quanser_rfl.toml",
        "scenarios/robust_disturbed.toml",
    ] {
        let path = repo.join(scenario);
        let out = Command::new(&exe).arg(&path).output().unwrap();
        assert!(
            out.status.success(),
            "{scenario}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let run = Scenario::from_path(&path)
            .unwrap()
            .run(&mut |_| {})
            .unwrap();
        let u: Vec<f64> = text
            .lines()
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        assert_eq!(u.len(), run.len(), "{scenario}");
        for (k, (c, r)) in u.iter().zip(&run.u).enumerate() {
            // %.17g round-trips a double: equality is the same bits.
            assert_eq!(
                c.to_bits(),
                r.to_bits(),
                "{scenario} sample {k}: {c} vs {r}"
            );
        }
    }
}
