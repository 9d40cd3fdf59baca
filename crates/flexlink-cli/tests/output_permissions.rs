//! The output directory as a user who may not write it: refused with exit 2 and left as
//! it was, in a plain and in a sticky parent (`/tmp`'s mode), with nothing left beside it;
//! and a directory the user may write but does not own is written into, keeping its
//! owner. Run as root (as CI does), the runs go through `setpriv` as `nobody`; run as a
//! user, the cases that need a second user are skipped, saying so.
#![cfg(target_os = "linux")]

mod common;

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::Path;
use std::process::Command;

use common::{listing, stderr};

const NOBODY: u32 = 65534;

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// `flexlink run paper_case1 --out OUT` as the other user (nobody under root, else self).
fn run_as_user(out: &Path) -> std::process::Output {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper_case1.toml"
    );
    let bin = env!("CARGO_BIN_EXE_flexlink");
    let args = ["run", scenario, "--out", out.to_str().unwrap()];
    let mut cmd = if is_root() {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups", bin]);
        c
    } else {
        Command::new(bin)
    };
    cmd.args(args).output().expect("the binary runs")
}

/// A scratch root every user may enter, with `plain` (0777) and `sticky` (1777) parents.
fn parents() -> (tempfile::TempDir, Vec<std::path::PathBuf>) {
    let root = tempfile::tempdir().unwrap();
    std::fs::set_permissions(root.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    let mut out = Vec::new();
    for (name, mode) in [("plain", 0o777), ("sticky", 0o1777)] {
        let p = root.path().join(name);
        std::fs::create_dir(&p).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
        out.push(p);
    }
    (root, out)
}

/// An earlier run's directory at `dir`, made by this process (root, or self), `mode`.
fn earlier_run(dir: &Path, mode: u32) {
    let o = common::flexlink(&[
        "run",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper_case1.toml"
        ),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(mode)).unwrap();
}

#[test]
fn a_directory_the_user_may_not_write_is_refused_and_left_as_it_was() {
    let (_root, parents) = parents();
    for parent in &parents {
        for earlier in [true, false] {
            let out = parent.join(if earlier { "earlier" } else { "empty" });
            if earlier {
                earlier_run(&out, 0o555);
            } else {
                std::fs::create_dir(&out).unwrap();
                std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o555)).unwrap();
            }
            if is_root() {
                // Root's 0555 would not stop nobody any more than root; 0755 does.
                std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o755)).unwrap();
            }
            let before = (listing(&out), std::fs::metadata(&out).unwrap().uid());
            let beside = listing(parent);
            for attempt in 0..2 {
                let o = run_as_user(&out);
                let err = stderr(&o);
                assert_eq!(o.status.code(), Some(2), "attempt {attempt}: {err}");
                assert!(
                    err.contains(out.to_str().unwrap()),
                    "names the directory: {err}"
                );
                assert!(err.contains("may not write"), "{err}");
                let after = (listing(&out), std::fs::metadata(&out).unwrap().uid());
                assert_eq!(after, before, "the directory is untouched");
                assert_eq!(
                    listing(parent),
                    beside,
                    "nothing is left beside it: {parent:?}"
                );
            }
        }
    }
}

#[test]
fn a_writable_directory_of_another_owner_keeps_its_owner() {
    if !is_root() {
        eprintln!("skipped: needs a second user (run as root, as CI does)");
        return;
    }
    let (_root, parents) = parents();
    for parent in &parents {
        let out = parent.join("shared");
        earlier_run(&out, 0o777);
        let beside = listing(parent);
        let o = run_as_user(&out);
        assert!(o.status.success(), "{}", stderr(&o));
        let meta = std::fs::metadata(&out).unwrap();
        assert_eq!(meta.uid(), 0, "still root's directory");
        let manifest = std::fs::metadata(out.join(".flexlink-manifest")).unwrap();
        assert_eq!(manifest.uid(), NOBODY, "written by the other user");
        assert!(out.join("trajectory.csv").is_file());
        assert_eq!(
            listing(parent),
            beside,
            "nothing is left beside it: {parent:?}"
        );
    }
}
