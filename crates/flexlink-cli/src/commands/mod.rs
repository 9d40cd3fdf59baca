//! One file per command: each converts its flags, calls the core and the report, and
//! says what it wrote.

pub mod animate;
pub mod bench;
pub mod check;
pub mod compare;
pub mod emulate;
pub mod excite;
pub mod firmware;
pub mod fmu;
pub mod identify;
pub mod import_library;
pub mod montecarlo;
pub mod paper;
pub mod platform;
pub mod rig;
pub mod run;
pub mod sdk;
pub mod simulate;
pub mod sweep;
pub mod tune;
pub mod validate;

use std::net::SocketAddr;
use std::path::PathBuf;

use crate::terminal::{Failure, identify_failure, invalid};

/// `(name, text)` of the scenario files, or of the built-in `defaults` if none are given.
pub fn read_scenarios(
    files: &[PathBuf],
    defaults: &[(&str, &str)],
) -> Result<Vec<(String, String)>, Failure> {
    if files.is_empty() {
        return Ok(defaults
            .iter()
            .map(|(name, text)| (name.to_string(), text.to_string()))
            .collect());
    }
    files
        .iter()
        .map(|f| {
            flexlink::scenario::read_scenario_text(f)
                .map(|t| (f.display().to_string(), t))
                .map_err(invalid)
        })
        .collect()
}

/// The file `name` beside this binary (`target/release/`), built first with
/// `cargo build --release -p PACKAGE` when this binary runs from a checkout whose folder
/// `dir` holds that crate; `what` names it for people.
pub fn built_beside_exe(
    name: &str,
    package: &str,
    dir: &str,
    what: &str,
) -> Result<PathBuf, Failure> {
    use crate::terminal::failed;
    use std::path::Path;
    let exe = std::env::current_exe().map_err(|e| failed(e.to_string()))?;
    let path = exe.with_file_name(name);
    if path.exists() {
        return Ok(path);
    }
    // target/<profile>/flexlink inside a checkout: build the crate with cargo.
    let checkout = exe.parent().and_then(Path::parent).and_then(Path::parent);
    let Some(root) = checkout.filter(|r| r.join(dir).join("Cargo.toml").is_file()) else {
        return Err(invalid(format!(
            "{what} {} is not built: run `cargo build --release -p {package}` in a flexlink \
             checkout",
            path.display()
        )));
    };
    crate::say!("building {what} (cargo build --release -p {package})...")?;
    let built = std::process::Command::new("cargo")
        .args(["build", "--release", "-p", package])
        .current_dir(root)
        .status()
        .map_err(|e| failed(format!("cannot run cargo: {e}")))?;
    if !built.success() || !path.exists() {
        return Err(failed(format!("building {package} failed")));
    }
    Ok(path)
}

/// `--realtime [--cpu N]` of the rig commands: ask, say what was refused (on standard
/// error: the loop runs on), and return what was granted, for `timing.json`.
pub fn realtime(asked: bool, cpu: Option<usize>) -> flexlink::rig::Granted {
    if !asked {
        return flexlink::rig::Granted::none();
    }
    let granted = flexlink::rig::request_realtime(cpu);
    for r in &granted.refused {
        eprintln!("warning: --realtime: refused, running on without it: {r}");
    }
    granted
}

/// `HOST:PORT` with a name (`localhost:9870`) or an address; the first IPv4 address a
/// name resolves to (the rig protocol's examples are IPv4), else the first at all.
pub fn socket_addr(text: &str) -> Result<SocketAddr, String> {
    let addrs: Vec<SocketAddr> = std::net::ToSocketAddrs::to_socket_addrs(text)
        .map_err(|e| format!("`{text}` is not HOST:PORT: {e}"))?
        .collect();
    addrs
        .iter()
        .find(|a| a.is_ipv4())
        .or(addrs.first())
        .copied()
        .ok_or_else(|| format!("`{text}` resolves to no address"))
}

/// Largest experiment log read (1 GiB; an hour at 1 kHz is about 100 MB).
const MAX_LOG_BYTES: u64 = 1 << 30;

/// An experiment's log for `identify` and `validate`: `t`, `u` and `channels`, other
/// names mapped by `columns` (`encoder=theta,strain=alpha`); errors name the file.
pub fn read_log(
    path: &std::path::Path,
    channels: &[&str],
    columns: &str,
) -> Result<flexlink::identify::ExperimentLog, Failure> {
    let text = flexlink::scenario::read_text_file(path, MAX_LOG_BYTES)
        .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    let map = flexlink::identify::parse_column_map(columns).map_err(identify_failure)?;
    flexlink::identify::ExperimentLog::from_csv(&text, channels, &map).map_err(|e| {
        invalid(format!(
            "{}: {}",
            path.display(),
            e.spelled(flexlink::identify::Door::Cli)
        ))
    })
}
