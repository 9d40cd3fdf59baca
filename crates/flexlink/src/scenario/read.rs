//! Reading a scenario (or any text input) from a file, bounded and without blocking.

use std::path::Path;

use super::ScenarioError;

/// Largest scenario file read (bytes): scenarios are a few hundred bytes; this keeps a
/// wrong path (a disk image, a device) from being read into memory.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The text of a scenario file, refused before reading if it is not a regular file of
/// at most [`MAX_SCENARIO_BYTES`].
pub fn read_scenario_text(path: &Path) -> Result<String, ScenarioError> {
    read_text_file(path, MAX_SCENARIO_BYTES).map_err(|source| ScenarioError::Io {
        path: crate::output::shown_path(path),
        source,
    })
}

/// The text of the regular file `path`, refused if it is larger than `max_bytes`.
///
/// The file is opened without blocking (a FIFO or a device would otherwise block the
/// open forever), and anything but a regular file is refused before a byte is read.
pub fn read_text_file(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    if !file.metadata()?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    let mut text = String::new();
    file.take(max_bytes + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max_bytes {
        return Err(std::io::Error::other(format!(
            "larger than the limit of {max_bytes} bytes"
        )));
    }
    Ok(text)
}
