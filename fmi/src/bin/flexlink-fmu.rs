//! `flexlink-fmu --out DIR [--platform P]... [SCENARIO]`: write `flexlink_plant.fmu` and
//! `flexlink_controller.fmu` for SCENARIO (default: the paper's case 3) into DIR, as
//! one unit (both or neither). Each unit carries the FMI library of every platform
//! built beside this binary: `libflexlink_fmi.so` next to it (`cargo build --release
//! -p flexlink-fmi`) and `flexlink_fmi.dll` of the Windows cross build (`cargo build
//! --release --target x86_64-pc-windows-gnu -p flexlink-fmi`). `--platform` asks for a
//! platform and refuses to pack without it.

#![warn(missing_docs)]

use std::path::PathBuf;
use std::process::ExitCode;

use flexlink_fmi::package::write_units;
use flexlink_fmi::platform::{Binary, Platform, listed};

const USAGE: &str = "usage: flexlink-fmu --out DIR [--platform linux64|win64]... [SCENARIO.toml]";

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", flexlink::output::printable(&e));
            ExitCode::from(2)
        }
    }
}

/// The command line: the output folder, the scenario and the platforms asked for;
/// `None` when it asked for help (printed).
#[allow(clippy::type_complexity)]
fn parse_args() -> Result<Option<(PathBuf, Option<PathBuf>, Vec<Platform>)>, String> {
    let mut args = std::env::args().skip(1);
    let (mut out, mut scenario_path, mut asked) = (None, None, Vec::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or(USAGE)?)),
            "--platform" => {
                let words = args.next().ok_or(USAGE)?;
                for word in words.split(',') {
                    asked.push(Platform::parse(word).map_err(|e| format!("--platform: {e}"))?);
                }
            }
            "-h" | "--help" => {
                println!(
                    "{USAGE}\nWrites flexlink_plant.fmu and flexlink_controller.fmu (FMI 2.0 co-simulation) for SCENARIO (default: the paper's case 3), with the library of every platform built (or of each --platform, refused if it is not built)."
                );
                return Ok(None);
            }
            s if s.starts_with('-') => return Err(format!("unknown flag `{s}`\n{USAGE}")),
            s => scenario_path = Some(PathBuf::from(s)),
        }
    }
    Ok(Some((out.ok_or(USAGE)?, scenario_path, asked)))
}

fn run() -> Result<(), String> {
    let Some((out, scenario_path, mut asked)) = parse_args()? else {
        return Ok(());
    };
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let found: Vec<(Platform, PathBuf)> = Platform::ALL
        .into_iter()
        .filter_map(|p| p.built_beside(&exe).map(|path| (p, path)))
        .collect();
    let available = listed(found.iter().map(|(p, _)| *p));
    let wanted: Vec<Platform> = if asked.is_empty() {
        found.iter().map(|(p, _)| *p).collect()
    } else {
        asked.sort();
        asked.dedup();
        asked
    };
    if let Some(missing) = wanted.iter().find(|p| !found.iter().any(|(f, _)| f == *p)) {
        return Err(format!(
            "--platform {missing}: the FMI library for {missing} is not built (build it with \
             `{}`); built: [{available}]",
            missing.build_command()
        ));
    }
    if wanted.is_empty() {
        return Err(format!(
            "no FMI library is built beside {} (build it with `{}`)",
            exe.display(),
            Platform::Linux64.build_command()
        ));
    }
    let libraries = found
        .iter()
        .filter(|(p, _)| wanted.contains(p))
        .map(|(p, path)| {
            std::fs::read(path)
                .map(|bytes| (*p, bytes))
                .map_err(|e| format!("cannot read the FMU library {}: {e}", path.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let binaries: Vec<Binary> = libraries
        .iter()
        .map(|(platform, bytes)| Binary {
            platform: *platform,
            library: bytes,
        })
        .collect();
    write_units(&out, scenario_path.as_deref(), &binaries)?;
    println!(
        "wrote {}/flexlink_plant.fmu and flexlink_controller.fmu, with binaries for {}",
        out.display(),
        listed(wanted.iter().copied())
    );
    let not_built = Platform::ALL
        .into_iter()
        .filter(|p| !found.iter().any(|(f, _)| f == p));
    for p in not_built {
        println!(
            "note: no {p} binary in the units ({p} is not built: `{}`)",
            p.build_command()
        );
    }
    Ok(())
}
