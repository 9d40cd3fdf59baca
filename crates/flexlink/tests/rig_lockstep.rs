//! The rig loop over loopback UDP: `Server` (what `flexlink rig` runs) answering the
//! lockstep `emulate` (the scenario's plant as a rig) reproduces `Scenario::run` bit for
//! bit — the controller across a socket is the same controller. Foreign senders and
//! garbage are dropped and counted while the peer is answered.

use std::net::UdpSocket;
use std::path::Path;
use std::time::Duration;

use flexlink::rig::{EmulateConfig, RigLog, ServeConfig, Server, StopReason, emulate};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

fn shipped(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_path(Path::new(&path)).unwrap()
}

/// Serve `scenario` on an ephemeral loopback port, emulate its rig against it.
fn lockstep(scenario: &Scenario) -> (Trajectory, RigLog, flexlink::rig::ServeReport) {
    let server = Server::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = server.local_addr();
    let cfg = ServeConfig {
        listen: addr,
        peer: None,
        duration_s: None,
        watchdog: Some(Duration::from_secs(5)),
        first_packet: Some(Duration::from_secs(30)),
    };
    let s = scenario.clone();
    let handle = std::thread::spawn(move || {
        let mut log = RigLog::default();
        let report = server.serve(&s, &cfg, &mut log).unwrap();
        (log, report)
    });
    let mut traj = Trajectory::default();
    let ecfg = EmulateConfig {
        controller: addr,
        duration_s: None,
        answer_timeout: Duration::from_secs(5),
        bind: None,
    };
    emulate(scenario, &ecfg, &mut traj).unwrap();
    let (log, report) = handle.join().unwrap();
    (traj, log, report)
}

/// The plant's columns bit for bit, and the channels sent when the scenario declares
/// them (without `[sensors]` the rig sends the full state; a bare `[estimator]`
/// simulates its encoder + tip inside the controller, so `run` logs those instead).
fn assert_same(name: &str, got: &Trajectory, want: &Trajectory, declared: bool) {
    assert_eq!(got.len(), want.len(), "{name}");
    let differ = |a: &[f64], b: &[f64]| {
        a.len() != b.len() || a.iter().zip(b).any(|(x, y)| x.to_bits() != y.to_bits())
    };
    assert!(!differ(&got.states, &want.states), "{name}: states differ");
    assert!(!differ(&got.u, &want.u), "{name}: u differs");
    assert!(!differ(&got.u_nom, &want.u_nom), "{name}: u_nom differs");
    assert!(!differ(&got.u_ism, &want.u_ism), "{name}: u_ism differs");
    assert!(
        !differ(&got.disturbance, &want.disturbance),
        "{name}: disturbance differs"
    );
    if declared {
        assert!(
            !differ(&got.measurements, &want.measurements),
            "{name}: y differs"
        );
    }
}

#[test]
fn lockstep_emulation_over_udp_equals_run() {
    let ekf = Scenario::from_toml_str(
        "name = \"ekf\"\nduration_s = 3.0\n[reference]\ntheta_rad = 1.0\n\
         [estimator]\nkind = \"ekf\"\n[ism]\nkind = \"super-twisting\"\n\
         [[disturbance]]\nkind = \"sine\"\namplitude_nm = 0.2\nfrequency_hz = 1.0\n",
    )
    .unwrap();
    for (name, scenario) in [
        ("paper case 3", shipped("paper_case3.toml")),
        ("ekf + disturbance", ekf),
        ("quanser", shipped("quanser_rfl.toml")),
    ] {
        let want = scenario.run(&mut |_| {}).unwrap();
        let (got, log, report) = lockstep(&scenario);
        assert_same(name, &got, &want, scenario.sensors_declared);
        assert_eq!(report.stop, StopReason::RigEnded, "{name}");
        assert_eq!(
            log.t.len(),
            want.len(),
            "{name}: every sample answered once"
        );
        assert_eq!(
            (report.lost, report.foreign, report.rejected.total()),
            (0, 0, 0)
        );
    }
}

#[test]
fn foreign_senders_and_garbage_are_dropped_while_the_peer_is_answered() {
    let scenario =
        Scenario::from_toml_str("duration_s = 0.3\n[reference]\ntheta_rad = 1.0\n").unwrap();
    let want = scenario.run(&mut |_| {}).unwrap();
    let server = Server::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = server.local_addr();
    // The peer is fixed in advance, so the intruder cannot take its place by racing.
    let peer_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let peer = peer_socket.local_addr().unwrap();
    drop(peer_socket);
    let cfg = ServeConfig {
        listen: addr,
        peer: Some(peer),
        duration_s: None,
        watchdog: Some(Duration::from_secs(5)),
        first_packet: Some(Duration::from_secs(30)),
    };
    let s = scenario.clone();
    let server_thread = std::thread::spawn(move || {
        let mut log = RigLog::default();
        let report = server.serve(&s, &cfg, &mut log).unwrap();
        (log, report)
    });
    // An intruder floods the port with garbage and well-formed packets (bounded: 20 000).
    let (started, wait_started) = std::sync::mpsc::channel();
    let intruder = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut x: u64 = 1;
        for i in 0..20_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let len = (x % 80) as usize;
            let bytes: Vec<u8> = (0..len).map(|j| (x >> (j % 56)) as u8).collect();
            let _ = socket.send_to(&bytes, addr);
            if i == 1000 {
                // Queued at the server before the peer's first sample: counted for sure.
                started.send(()).unwrap();
            }
            if i % 100 == 0 {
                let mut good = Vec::new();
                for v in [i as f64, 0.0, 1.0, 0.0, 0.0, 0.0] {
                    good.extend_from_slice(&f64::to_le_bytes(v));
                }
                let _ = socket.send_to(&good, addr);
            }
        }
    });
    // The peer: the emulator, bound to the address the server accepts.
    wait_started.recv().unwrap();
    let mut traj = Trajectory::default();
    let ecfg = EmulateConfig {
        controller: addr,
        duration_s: None,
        answer_timeout: Duration::from_secs(5),
        bind: Some(peer),
    };
    let result = emulate(&scenario, &ecfg, &mut traj);
    intruder.join().unwrap();
    result.unwrap();
    let (_, report) = server_thread.join().unwrap();
    assert_same("under attack", &traj, &want, false);
    assert!(report.foreign > 0, "{report:?}");
}

/// A controller that adapts keys logs their estimates at the rig as `run` does: the
/// payload scenario's tip mass, sample for sample, with the plant's payload step.
#[test]
fn the_rig_log_has_the_adapted_keys_estimates_of_run() {
    let scenario = shipped("quanser_rfl_payload.toml");
    let want = scenario.run(&mut |_| {}).unwrap();
    let (got, log, _) = lockstep(&scenario);
    assert_same("payload", &got, &want, true);
    let columns = log.columns(&scenario.model);
    let column = |name: &str| {
        columns
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .values
            .clone()
    };
    let (value, std) = want.parameter_component(0);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&column("p_plant.tip_mass_kg")), bits(&value));
    assert_eq!(bits(&column("p_plant.tip_mass_kg_std")), bits(&std));
    // The estimate moved: 80 g joined at 0.5 s.
    assert!(value.last().is_some_and(|m| *m > 0.03), "{value:?}");
}
