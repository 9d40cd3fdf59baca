//! `flexlink-fmu --out DIR [SCENARIO]`: write `flexlink_plant.fmu` and
//! `flexlink_controller.fmu` for SCENARIO (default: the paper's case 3) into DIR, as
//! one unit (both or neither). The shared library is the one this binary was built
//! with: `libflexlink_fmi.so` beside it (`cargo build --release -p flexlink-fmi`).

#![warn(missing_docs)]

use std::path::PathBuf;
use std::process::ExitCode;

use flexlink_fmi::package::{library_extension, write_units};

const USAGE: &str = "usage: flexlink-fmu --out DIR [SCENARIO.toml]";

fn main() -> ExitCode {
    match run() {
        Ok(dir) => {
            println!(
                "wrote {}/flexlink_plant.fmu and flexlink_controller.fmu",
                dir.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", flexlink::output::printable(&e));
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<PathBuf, String> {
    let mut args = std::env::args().skip(1);
    let (mut out, mut scenario_path) = (None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or(USAGE)?)),
            "-h" | "--help" => {
                println!(
                    "{USAGE}\nWrites flexlink_plant.fmu and flexlink_controller.fmu (FMI 2.0 co-simulation) for SCENARIO (default: the paper's case 3)."
                );
                std::process::exit(0);
            }
            s if s.starts_with('-') => return Err(format!("unknown flag `{s}`\n{USAGE}")),
            s => scenario_path = Some(PathBuf::from(s)),
        }
    }
    let out = out.ok_or(USAGE)?;
    // The library of this build: beside the binary (`cargo build -p flexlink-fmi`), or
    // in deps/ (`cargo run --bin flexlink-fmu` builds it there without copying it up).
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let file = format!("libflexlink_fmi.{}", library_extension());
    let beside = exe.with_file_name(&file);
    let in_deps = exe.with_file_name("deps").join(&file);
    let library = std::fs::read(&beside)
        .or_else(|_| std::fs::read(&in_deps))
        .map_err(|e| {
            format!(
                "cannot read the FMU library {}: {e} (build it with `cargo build --release -p flexlink-fmi`)",
                beside.display()
            )
        })?;
    write_units(&out, scenario_path.as_deref(), &library)?;
    Ok(out)
}
