//! What a rig relies on from `flexlink rig`, driven by a hand-written rig over loopback
//! (raw datagrams, as a lab's own program would send them): the server checks the rig's
//! sample period, answers the end packet with its own seq, counts a repeat as a repeat,
//! and counts its log's time from the first sample; the emulator sees a stop as one.

use std::net::UdpSocket;
use std::path::Path;
use std::time::Duration;

mod common;
use common::rig::{start_rig, wait};
use common::{bin, stderr};

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// paper_case3: the full state (one mode: 4 channels), `step_s` = 1 ms.
const STEP_S: f64 = 0.001;

/// A rig: sends the full state at rest and reads the answer of each sample.
struct HandRig {
    socket: UdpSocket,
}

impl HandRig {
    fn new(addr: &str) -> Self {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket.connect(addr).unwrap();
        socket
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        HandRig { socket }
    }

    fn send(&self, seq: f64, t: f64) {
        let mut packet = Vec::new();
        for v in [seq, t, 0.0, 0.0, 0.0, 0.0] {
            packet.extend_from_slice(&v.to_le_bytes());
        }
        self.socket.send(&packet).unwrap();
    }

    /// The next answer: (seq, u, status).
    fn answer(&self) -> (f64, f64, f64) {
        let mut buf = [0u8; 48];
        let n = self.socket.recv(&mut buf).expect("an answer");
        assert_eq!(n, 48);
        let d = |i: usize| f64::from_le_bytes(buf[8 * i..8 * i + 8].try_into().unwrap());
        (d(0), d(1), d(5))
    }

    /// Samples `0..n` at `period_s`, each answered.
    fn run(&self, n: usize, period_s: f64) -> Vec<(f64, f64, f64)> {
        (0..n)
            .map(|k| {
                self.send(k as f64, k as f64 * period_s);
                self.answer()
            })
            .collect()
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_rig_at_twice_or_half_the_rate_is_stopped_by_its_clock() {
    for (rate, period_s) in [("twice", STEP_S / 2.0), ("half", STEP_S * 2.0)] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("rig");
        let (mut child, addr) = start_rig(
            &scenario("paper_case3.toml"),
            &out,
            &["--watchdog-ms", "300"],
        );
        let rig = HandRig::new(&addr);
        let answers = rig.run(12, period_s);
        // period_trip_samples = 5: samples 1..=4 are beyond the tolerance, sample 5
        // trips; its answer and every later one say "stopping".
        let status: Vec<f64> = answers.iter().map(|a| a.2).collect();
        assert_eq!(&status[..5], &[0.0; 5], "{rate}: {status:?}");
        assert!(status[5..].iter().all(|s| *s == 1.0), "{rate}: {status:?}");
        // Then the rig falls silent: the watchdog ends the ramp, the reason stays.
        assert_eq!(wait(&mut child), 3, "{rate}: a safety stop");
        let safety = json(&out.join("safety.json"));
        assert_eq!(safety["limit_key"], "sample_period", "{rate}: {safety}");
        assert_eq!(safety["sample"], 5, "{rate}: {safety}");
        assert_eq!(safety["limit"], STEP_S, "{rate}: {safety}");
        let reason = safety["reason"].as_str().unwrap();
        let seen = format!("{} Hz", (1.0 / period_s).round());
        assert!(
            reason.contains(&seen) && reason.contains("1000 Hz"),
            "{rate}: {reason}"
        );
        let timing = json(&out.join("timing.json"));
        let p50 = timing["sample_period_us"]["p50"].as_f64().unwrap();
        assert!((p50 - period_s * 1e6).abs() < 1e-6, "{rate}: {timing}");
        assert_eq!(timing["scenario_period_us"], STEP_S * 1e6);
    }
}

#[test]
fn a_rig_within_tolerance_runs_and_its_end_and_repeats_are_kept_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rig");
    let (mut child, addr) = start_rig(
        &scenario("paper_case3.toml"),
        &out,
        &["--watchdog-ms", "5000"],
    );
    let rig = HandRig::new(&addr);
    // 5 % slow and a lost packet (seq 10 skipped): within the 10 % tolerance.
    let slow = STEP_S * 1.05;
    let mut answers = rig.run(10, slow);
    for k in 11..20 {
        rig.send(k as f64, k as f64 * slow);
        answers.push(rig.answer());
    }
    assert!(answers.iter().all(|a| a.2 == 0.0), "{answers:?}");
    // Sample 19 again (its answer "lost"): the same answer, no second step.
    rig.send(19.0, 19.0 * slow);
    assert_eq!(rig.answer(), answers[answers.len() - 1]);
    // The end packet is answered with its own seq, a zero command, status stopped.
    rig.send(-1.0, 20.0 * slow);
    assert_eq!(rig.answer(), (-1.0, 0.0, 2.0));
    assert_eq!(wait(&mut child), 0);
    let timing = json(&out.join("timing.json"));
    assert_eq!(timing["repeated"], 1, "{timing}");
    assert_eq!(timing["rejected"], 0, "a repeat is no rejection: {timing}");
    assert_eq!(timing["rejected_by_reason"]["stale"], 0, "{timing}");
    assert_eq!(timing["lost"], 1, "{timing}");
    // rx_ns and tx_ns count from the first sample's arrival.
    let mut r = csv::Reader::from_path(out.join("trajectory.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let (irx, itx) = (
        h.iter().position(|c| c == "rx_ns").unwrap(),
        h.iter().position(|c| c == "tx_ns").unwrap(),
    );
    assert_eq!(rows[0][irx].parse::<f64>().unwrap(), 0.0);
    let tx0: f64 = rows[0][itx].parse().unwrap();
    assert!(tx0 > 0.0 && tx0 < 1e9, "the first answer {tx0} ns after it");
}

#[test]
fn the_emulator_ends_with_its_own_code_when_the_rig_is_interrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("paper_case3.toml");
    let (mut child, addr) = start_rig(&s, &tmp.path().join("rig"), &["--watchdog-ms", "5000"]);
    let emu = tmp.path().join("emu");
    let emulator = bin()
        // Lockstep: no wall clock in the emulator, so a loaded machine changes nothing
        // but the speed.
        .args(["emulate", &s, "--lockstep", "--duration", "300"])
        .args(["--controller", &addr, "--out"])
        .arg(&emu)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Let the loop run a little (the emulator's 300 s are far from over), then SIGINT.
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: a plain kill(2) of our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let code = wait(&mut child);
    let why = std::fs::read_to_string(tmp.path().join("rig/safety.json")).unwrap_or_default();
    assert_eq!(code, 130, "the rig stopped otherwise: {why}");
    let o = emulator.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("status 2"), "{}", stderr(&o));
    // The emulator's log ends with the stopped (zero) command.
    let mut r = csv::Reader::from_path(emu.join("trajectory.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let iu = h.iter().position(|c| c == "u").unwrap();
    let last = r.records().last().unwrap().unwrap();
    assert_eq!(last[iu].parse::<f64>().unwrap(), 0.0);
}
