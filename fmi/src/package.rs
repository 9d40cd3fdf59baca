//! The `.fmu` files: a zip of the model description, the shared library and the
//! scenario, with fixed timestamps and order, so that the same build gives the same bytes.

use std::io::{Cursor, Write};

use flexlink::scenario::Scenario;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::description::model_description;
use crate::variables::Unit;

/// The platform folder of `binaries/` for this build.
pub fn platform() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => "linux64",
        ("linux", "x86") => "linux32",
        ("macos", _) => "darwin64",
        ("windows", "x86_64") => "win64",
        _ => "linux64",
    }
}

/// The shared library's file extension on this platform.
pub fn library_extension() -> &'static str {
    match std::env::consts::OS {
        "macos" => "dylib",
        "windows" => "dll",
        _ => "so",
    }
}

/// The `.fmu` of `unit` for `scenario` (its TOML text `scenario_text`), with the
/// shared library `library`.
pub fn fmu(
    unit: Unit,
    scenario: &Scenario,
    scenario_text: &str,
    library: &[u8],
) -> Result<Vec<u8>, String> {
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let library_path = format!(
        "binaries/{}/{}.{}",
        platform(),
        unit.model_identifier(),
        library_extension()
    );
    let description = model_description(unit, scenario);
    let entries: [(&str, &[u8]); 4] = [
        ("modelDescription.xml", description.as_bytes()),
        (&library_path, library),
        ("resources/scenario.toml", scenario_text.as_bytes()),
        ("resources/unit.txt", unit.name().as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// Write `flexlink_plant.fmu` and `flexlink_controller.fmu` of the scenario file
/// `scenario_path` (default: the paper's case 3) into `out` as one unit (both or
/// neither), with the shared library `library` inside. The one packaging path of the
/// `flexlink-fmu` packager and of `flexlink fmu` with the library embedded.
pub fn write_units(
    out: &std::path::Path,
    scenario_path: Option<&std::path::Path>,
    library: &[u8],
) -> Result<(), String> {
    use flexlink::output::OutputDir;
    use flexlink::scenario::{PAPER_SCENARIOS, read_scenario_text};
    let text = match scenario_path {
        Some(p) => read_scenario_text(p).map_err(|e| e.to_string())?,
        None => PAPER_SCENARIOS[2].1.to_string(),
    };
    let scenario = Scenario::from_toml_str(&text).map_err(|e| e.to_string())?;
    let dir = OutputDir::create(out).map_err(|e| e.to_string())?;
    for unit in [Unit::Plant, Unit::Controller] {
        let bytes = fmu(unit, &scenario, &text, library)?;
        dir.write(&format!("{}.fmu", unit.model_identifier()), &bytes)
            .map_err(|e| e.to_string())?;
    }
    dir.commit().map(|_| ()).map_err(|e| e.to_string())
}
