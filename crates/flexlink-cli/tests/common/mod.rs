//! Helpers shared by the command-line tests.
#![allow(dead_code)] // each test file uses a part

pub mod rig;

use std::path::Path;
use std::process::{Command, Output};

/// The built `flexlink` binary, ready for arguments.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// Run `flexlink ARGS` to completion.
pub fn flexlink(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

/// The process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Files in `dir`, hidden ones included, sorted (empty if it does not exist).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|it| {
            it.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}
