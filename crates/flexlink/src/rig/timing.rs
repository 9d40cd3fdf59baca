//! `timing.json`: one set of keys with one meaning each for both ends of a rig session —
//! `flexlink rig` (the server) and `flexlink emulate` (the rig played) — a key the side
//! cannot measure being null.

use serde::Serialize;

use super::paced::PacedTiming;
use super::period::sample_period;
use super::protocol::Rejections;
use super::realtime::Granted;
use super::serve::{RigLog, ServeReport};

/// `{min, p50, p99, p999, max}` of a series (each null when the series is empty).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    /// The least.
    pub min: Option<f64>,
    /// The median.
    pub p50: Option<f64>,
    /// The 99th percentile.
    pub p99: Option<f64>,
    /// The 99.9th percentile.
    pub p999: Option<f64>,
    /// The largest.
    pub max: Option<f64>,
}

impl Quantiles {
    /// The quantiles of `v` (nearest rank).
    pub fn of(v: &[f64]) -> Quantiles {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let q = |p: f64| (!s.is_empty()).then(|| s[((s.len() - 1) as f64 * p).round() as usize]);
        Quantiles {
            min: q(0.0),
            p50: q(0.5),
            p99: q(0.99),
            p999: q(0.999),
            max: q(1.0),
        }
    }
}

/// What one side of a rig session measured of its loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopTiming {
    /// Samples run (the emulator) or answered (the server).
    pub samples: usize,
    /// Datagrams the server rejected (malformed, non-finite, stale).
    pub rejected: Option<u64>,
    /// The same, by reason.
    pub rejected_by_reason: Option<Rejections>,
    /// Datagrams the server dropped from a sender other than its peer.
    pub foreign: Option<u64>,
    /// Samples missing from the measurement sequence the server received (gaps).
    pub lost: Option<u64>,
    /// Measurements the emulator dropped on purpose (`--loss`, `silence`).
    pub dropped: Option<u64>,
    /// Repeats of the last sample the server answered again without a step.
    pub repeated: Option<u64>,
    /// Commands that missed their sample at the emulator (the previous one was held).
    pub late: Option<u64>,
    /// The rig time (s) at which the emulated rig began its own stop.
    pub rig_stop_s: Option<f64>,
    /// The controller's step at the server (µs).
    pub compute_us: Option<Quantiles>,
    /// The period between arrivals (server) or sends (emulator), µs.
    pub period_us: Quantiles,
    /// The rig's own clock: each sample's time step per sequence step (µs; the server).
    pub sample_period_us: Option<Quantiles>,
    /// The scenario's sample time (µs).
    pub scenario_period_us: f64,
    /// From a measurement's send to its answer at the emulator (µs).
    pub round_trip_us: Option<Quantiles>,
    /// The server socket's receive buffer as granted (bytes).
    pub receive_buffer_bytes: Option<u64>,
    /// What the real-time request was granted.
    pub realtime: Granted,
}

impl LoopTiming {
    /// As `timing.json` holds it, its keys in alphabetical order (a value that cannot
    /// be a JSON number is null).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The server's side, from its log and report.
    pub fn of_server(
        log: &RigLog,
        report: &ServeReport,
        step_s: f64,
        granted: &Granted,
    ) -> LoopTiming {
        let periods: Vec<f64> = log
            .rx_ns
            .windows(2)
            .map(|w| (w[1] as f64 - w[0] as f64) / 1e3)
            .collect();
        // The rig's own clock: each sample's t_s step per seq step (a lost packet is not
        // a slow clock), beside the arrival periods above.
        let sample_periods: Vec<f64> = (1..log.t.len())
            .filter_map(|k| sample_period((log.seq[k - 1], log.t[k - 1]), (log.seq[k], log.t[k])))
            .map(|p| p * 1e6)
            .collect();
        LoopTiming {
            samples: log.t.len(),
            rejected: Some(report.rejected.total()),
            rejected_by_reason: Some(report.rejected),
            foreign: Some(report.foreign),
            lost: Some(report.lost),
            dropped: None,
            repeated: Some(report.repeated),
            late: None,
            rig_stop_s: None,
            compute_us: Some(Quantiles::of(&log.compute_us)),
            period_us: Quantiles::of(&periods),
            sample_period_us: Some(Quantiles::of(&sample_periods)),
            scenario_period_us: step_s * 1e6,
            round_trip_us: None,
            receive_buffer_bytes: report.receive_buffer_bytes,
            realtime: granted.clone(),
        }
    }

    /// The paced emulator's side.
    pub fn of_emulator(t: &PacedTiming, step_s: f64, granted: &Granted) -> LoopTiming {
        LoopTiming {
            samples: t.samples,
            rejected: None,
            rejected_by_reason: None,
            foreign: None,
            lost: None,
            dropped: Some(t.dropped),
            repeated: None,
            late: Some(t.late),
            rig_stop_s: t.rig_stop_s,
            compute_us: None,
            period_us: Quantiles::of(&t.period_us),
            sample_period_us: None,
            scenario_period_us: step_s * 1e6,
            round_trip_us: Some(Quantiles::of(&t.round_trip_us)),
            receive_buffer_bytes: None,
            realtime: granted.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(v: &serde_json::Value) -> Vec<String> {
        v.as_object().unwrap().keys().cloned().collect()
    }

    #[test]
    fn both_sides_write_the_same_keys_and_null_what_they_cannot_measure() {
        let granted = Granted {
            sched: "other",
            priority: None,
            memory_locked: false,
            cpu: None,
            refused: Vec::new(),
        };
        let log = RigLog {
            t: vec![0.0, 1e-3],
            seq: vec![0, 1],
            rx_ns: vec![0, 1_000_000],
            compute_us: vec![3.0, 5.0],
            ..RigLog::default()
        };
        let report = ServeReport {
            stop: super::super::StopReason::RigEnded,
            local: "127.0.0.1:1".parse().unwrap(),
            rejected: Rejections::default(),
            foreign: 0,
            lost: 2,
            repeated: 0,
            receive_buffer_bytes: None,
        };
        let server = LoopTiming::of_server(&log, &report, 1e-3, &granted).to_json();
        let paced = PacedTiming {
            samples: 2,
            dropped: 7,
            period_us: vec![1000.0],
            ..PacedTiming::default()
        };
        let emulator = LoopTiming::of_emulator(&paced, 1e-3, &granted).to_json();
        assert_eq!(keys(&server), keys(&emulator));
        // "lost" is the server's gaps, "dropped" the emulator's own losses: never both.
        assert_eq!(
            (&server["lost"], &server["dropped"]),
            (&2.into(), &serde_json::Value::Null)
        );
        assert_eq!(
            (&emulator["lost"], &emulator["dropped"]),
            (&serde_json::Value::Null, &7.into())
        );
        assert_eq!(server["period_us"]["p50"], 1000.0);
        assert_eq!(server["sample_period_us"]["max"], 1000.0);
    }

    #[test]
    fn quantiles_take_the_nearest_rank_and_are_null_when_empty() {
        let q = Quantiles::of(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!((q.min, q.p50, q.max), (Some(1.0), Some(3.0), Some(5.0)));
        assert_eq!(Quantiles::of(&[]).p99, None);
    }
}
