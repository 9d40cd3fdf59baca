//! `flexlink rig` as a child process on an ephemeral loopback port.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A watchdog for tests whose point is not the watchdog: the default (20 ms) would
/// trip when a loaded test machine stalls the emulator for that long.
pub const PATIENT: &[&str] = &["--watchdog-ms", "5000"];

/// Start `flexlink rig` on an ephemeral port; the child and the address it printed.
pub fn start_rig(scenario: &str, out: &std::path::Path, extra: &[&str]) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .args(["rig", scenario, "--listen", "127.0.0.1:0", "--out"])
        .arg(out)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    stdout.read_line(&mut line).unwrap();
    // Keep reading, so that the rig's last words do not meet a closed pipe.
    std::thread::spawn(move || std::io::copy(&mut stdout, &mut std::io::sink()));
    let addr = line
        .split_whitespace()
        .find(|w| w.starts_with("127.0.0.1:"))
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string();
    (child, addr)
}

/// Wait for `child` at most 30 s (the loops stop by themselves well before).
pub fn wait(child: &mut Child) -> i32 {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code().unwrap_or(-1);
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the rig did not stop"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}
