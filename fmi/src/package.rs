//! The `.fmu` files: a zip of the model description, the shared library and the
//! scenario, with fixed timestamps and order, so that the same build gives the same bytes.

use std::io::{Cursor, Write};

use flexlink::scenario::Scenario;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::description::model_description;
use crate::platform::{Binary, listed};
use crate::variables::Unit;

/// The `.fmu` of `unit` for `scenario` (its TOML text `scenario_text`), with one
/// shared library per platform in `binaries`.
pub fn fmu(
    unit: Unit,
    scenario: &Scenario,
    scenario_text: &str,
    binaries: &[Binary],
) -> Result<Vec<u8>, String> {
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let description = model_description(unit, scenario);
    let libraries: Vec<(String, &[u8])> = binaries
        .iter()
        .map(|b| {
            let path = format!(
                "binaries/{}/{}.{}",
                b.platform.folder(),
                unit.model_identifier(),
                b.platform.extension()
            );
            (path, b.library)
        })
        .collect();
    let mut entries: Vec<(&str, &[u8])> = vec![("modelDescription.xml", description.as_bytes())];
    entries.extend(libraries.iter().map(|(p, b)| (p.as_str(), *b)));
    entries.push(("resources/scenario.toml", scenario_text.as_bytes()));
    entries.push(("resources/unit.txt", unit.name().as_bytes()));
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// Write `flexlink_plant.fmu` and `flexlink_controller.fmu` of the scenario file
/// `scenario_path` (default: the paper's case 3) into `out` as one unit (both or
/// neither), with a shared library per platform of `binaries` inside (at least one,
/// each platform once). The one packaging path of the `flexlink-fmu` packager and of
/// `flexlink fmu` with the libraries embedded.
pub fn write_units(
    out: &std::path::Path,
    scenario_path: Option<&std::path::Path>,
    binaries: &[Binary],
) -> Result<(), String> {
    use flexlink::output::OutputDir;
    use flexlink::scenario::{PAPER_SCENARIOS, read_scenario_text};
    let mut platforms: Vec<_> = binaries.iter().map(|b| b.platform).collect();
    platforms.sort();
    platforms.dedup();
    if binaries.is_empty() || platforms.len() != binaries.len() {
        return Err(format!(
            "a unit needs one library per platform, got {} for [{}]",
            binaries.len(),
            listed(platforms)
        ));
    }
    let text = match scenario_path {
        Some(p) => read_scenario_text(p).map_err(|e| e.to_string())?,
        None => PAPER_SCENARIOS[2].1.to_string(),
    };
    let scenario = Scenario::from_toml_str(&text).map_err(|e| e.to_string())?;
    let dir = OutputDir::create(out).map_err(|e| e.to_string())?;
    for unit in [Unit::Plant, Unit::Controller] {
        let bytes = fmu(unit, &scenario, &text, binaries)?;
        dir.write(&format!("{}.fmu", unit.model_identifier()), &bytes)
            .map_err(|e| e.to_string())?;
    }
    dir.commit().map(|_| ()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::Platform;

    #[test]
    fn a_unit_needs_one_library_per_platform() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("units");
        let lib = Binary {
            platform: Platform::Linux64,
            library: b"bytes",
        };
        for binaries in [&[][..], &[lib, lib][..]] {
            let e = write_units(&out, None, binaries).unwrap_err();
            assert!(e.contains("one library per platform"), "{e}");
            assert!(!out.exists(), "a refused packing leaves nothing");
        }
        write_units(&out, None, &[lib]).unwrap();
        assert!(out.join("flexlink_plant.fmu").is_file());
    }
}
