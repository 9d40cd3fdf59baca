//! The doors of the two platforms: `flexlink sdk --platform` and the FMU packager refuse
//! a platform that is not built, naming the ones that are, and leave no output behind;
//! a packed unit says which binaries it carries.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A copy of the built program `name` in `dir`, away from any cross build's folder.
fn copied(name: &str, dir: &Path) -> PathBuf {
    let built = Path::new(env!("CARGO_BIN_EXE_flexlink")).with_file_name(name);
    let copy = dir.join(name);
    std::fs::copy(&built, &copy).unwrap_or_else(|e| panic!("{}: {e}", built.display()));
    copy
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn run(program: &Path, args: &[&str]) -> Output {
    Command::new(program).args(args).output().unwrap()
}

#[test]
fn sdk_refuses_a_platform_that_is_not_built_naming_the_ones_that_are() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let flexlink = copied("flexlink", &bin);
    let out = tmp.path().join("sdk");
    let o = run(
        &flexlink,
        &[
            "sdk",
            "--platform",
            "windows",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--platform windows") && err.contains("not built"),
        "{err}"
    );
    assert!(
        err.contains("x86_64-pc-windows-gnu"),
        "names the build: {err}"
    );
    assert!(err.contains("available: linux"), "names what is: {err}");
    assert!(!out.exists(), "a refused SDK leaves nothing");
    let o = run(&flexlink, &["sdk", "--platform", "macos"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("linux") && err.contains("windows"), "{err}");
}

#[test]
fn the_packager_says_which_binaries_a_unit_carries_and_refuses_a_missing_one() {
    let built = Path::new(env!("CARGO_BIN_EXE_flexlink")).with_file_name("flexlink-fmu");
    if !built.exists() {
        // Building it from here would nest cargo in the test run; .ci/run builds it first.
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let packager = copied("flexlink-fmu", &bin);
    copied("libflexlink_fmi.so", &bin);

    let out = tmp.path().join("fmus");
    let o = run(&packager, &["--out", out.to_str().unwrap()]);
    let said = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(said.contains("with binaries for linux64"), "{said}");
    assert!(
        said.contains("no win64 binary") && said.contains("x86_64-pc-windows-gnu"),
        "{said}"
    );
    let unit = std::fs::read(out.join("flexlink_plant.fmu")).unwrap();
    let holds = |name: &str| unit.windows(name.len()).any(|w| w == name.as_bytes());
    assert!(holds("binaries/linux64/flexlink_plant.so"));
    assert!(
        !holds("binaries/win64/"),
        "no win64 folder without its binary"
    );

    let refused = tmp.path().join("refused");
    let o = run(
        &packager,
        &[
            "--out",
            refused.to_str().unwrap(),
            "--platform",
            "linux64,win64",
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--platform win64") && err.contains("not built"),
        "{err}"
    );
    assert!(err.contains("built: [linux64]"), "names what is: {err}");
    assert!(!refused.exists(), "a refused packing leaves nothing");

    let o = run(
        &packager,
        &["--out", refused.to_str().unwrap(), "--platform", "darwin64"],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("darwin64") && err.contains("linux64") && err.contains("win64"),
        "{err}"
    );
}
