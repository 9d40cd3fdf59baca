//! `rig_loopback`: `flexlink rig` and the paced emulator on this machine, over loopback,
//! for a given time at the scenario's rate (paper case 3: 1 kHz, Np = 2000, one mode),
//! without and with the real-time setup (what the system grants is recorded).

use std::collections::BTreeMap;
use std::time::Duration;

use flexlink::rig::{
    EmulateConfig, PacedConfig, PacedTiming, RigLog, ServeConfig, Server, emulate_paced,
    request_realtime,
};
use flexlink::scenario::{PAPER_SCENARIOS, Scenario};
use flexlink::sim::Trajectory;
use serde::Serialize;

/// One loopback run's timing.
#[derive(Debug, Clone, Serialize)]
pub struct RigLoopback {
    /// Samples the emulated rig sent.
    pub samples: usize,
    /// The controller's step inside the server loop (µs), median and 99.9th percentile.
    pub compute_us_p50: Option<f64>,
    /// See `compute_us_p50`.
    pub compute_us_p999: Option<f64>,
    /// The emulator's send-to-answer time (µs), median and 99th percentile.
    pub round_trip_us_p50: Option<f64>,
    /// See `round_trip_us_p50`.
    pub round_trip_us_p99: Option<f64>,
    /// Commands that arrived after their sample.
    pub late: u64,
    /// The scheduler granted (`fifo` or `other`) to the two loops.
    pub sched: String,
}

fn quantile(v: &[f64], p: f64) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (!s.is_empty()).then(|| s[((s.len() - 1) as f64 * p).round() as usize])
}

/// Run `seconds` of paper case 3 over loopback; why not, if it could not run.
pub fn rig_loopback(seconds: f64, realtime: bool) -> Result<RigLoopback, String> {
    let (_, text) = PAPER_SCENARIOS[2];
    let mut scenario = Scenario::from_toml_str(text).map_err(|e| e.to_string())?;
    scenario.settings.duration_s = seconds;
    let loopback = "127.0.0.1:0".parse().map_err(|e| format!("{e}"))?;
    let server = Server::bind(loopback).map_err(|e| e.to_string())?;
    let local = server.local_addr();
    let serve_cfg = ServeConfig {
        listen: local,
        peer: None,
        duration_s: None,
        watchdog: Some(Duration::from_secs(2)),
        first_packet: Some(Duration::from_secs(10)),
    };
    let s = scenario.clone();
    let rig = std::thread::spawn(move || {
        let granted = realtime.then(|| request_realtime(Some(0)));
        let mut log = RigLog::default();
        server
            .serve(&s, &serve_cfg, &mut log)
            .map_err(|e| format!("the rig: {e}"))?;
        Ok::<_, String>((log.compute_us, granted.map(|g| g.sched)))
    });
    let granted = realtime.then(|| request_realtime(Some(1)));
    let cfg = EmulateConfig {
        controller: local,
        duration_s: Some(seconds),
        answer_timeout: Duration::from_millis(500),
        bind: None,
    };
    let paced = PacedConfig {
        loss: 0.0,
        latency_us: 0,
        faults: Vec::new(),
        seed: 1,
    };
    let (mut traj, mut timing) = (Trajectory::default(), PacedTiming::default());
    let outcome = emulate_paced(&scenario, &cfg, &paced, &mut traj, &mut timing);
    let (compute, rig_sched) = rig
        .join()
        .map_err(|_| "the rig's thread panicked".to_string())??;
    outcome.map_err(|e| format!("the emulator: {e}"))?;
    let sched = match (granted.map(|g| g.sched), rig_sched) {
        (Some(a), Some(b)) => format!("emulator {a}, rig {b}"),
        _ => "other".to_string(),
    };
    Ok(RigLoopback {
        samples: timing.samples,
        compute_us_p50: quantile(&compute, 0.5),
        compute_us_p999: quantile(&compute, 0.999),
        round_trip_us_p50: quantile(&timing.round_trip_us, 0.5),
        round_trip_us_p99: quantile(&timing.round_trip_us, 0.99),
        late: timing.late,
        sched,
    })
}

/// The rig part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct RigBench {
    /// `flexlink rig` against the paced emulator over loopback (paper case 3, 1 kHz),
    /// 60 s (1 s with --quick), keys "default" and "realtime" (what the system grants).
    pub rig_loopback: BTreeMap<String, Option<RigLoopback>>,
    /// Why a run of `rig_loopback` is null (a shared machine can starve the loop for
    /// longer than the rig's watchdog allows).
    pub rig_loopback_errors: BTreeMap<String, String>,
}

/// Run the rig part.
pub fn run(effort: super::Effort) -> RigBench {
    let seconds = effort.pick(60.0, 1.0);
    let mut bench = RigBench {
        rig_loopback: BTreeMap::new(),
        rig_loopback_errors: BTreeMap::new(),
    };
    for (k, realtime) in [("default", false), ("realtime", true)] {
        let run = rig_loopback(seconds, realtime);
        if let Err(why) = &run {
            bench.rig_loopback_errors.insert(k.to_string(), why.clone());
        }
        bench.rig_loopback.insert(k.to_string(), run.ok());
    }
    bench
}
