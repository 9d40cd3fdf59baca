//! The served rig's log: every answered sample, with room reserved before the loop so
//! that it does not allocate while it runs.

use crate::control::Command;

/// Every answered sample: what arrived, what was answered, when.
#[derive(Debug, Clone, Default)]
pub struct RigLog {
    /// The channels' names (the state's names without `[sensors]`).
    pub names: Vec<String>,
    /// The rig's time stamps (s).
    pub t: Vec<f64>,
    /// The rig's sequence numbers.
    pub seq: Vec<u64>,
    /// The measurements, row-major, `names.len()` per sample.
    pub y: Vec<f64>,
    /// The estimates, row-major, `n_estimate` per sample (empty without an estimator).
    pub estimates: Vec<f64>,
    /// Values per estimate.
    pub n_estimate: usize,
    /// The commands the controller computed.
    pub commands: Vec<Command>,
    /// The input sent to the rig (after the `[safety]` clip, or the stop ramp).
    pub applied: Vec<f64>,
    /// Nanoseconds from the arrival of the first valid sample to the packet's arrival
    /// and to the answer (the first sample's `rx_ns` is 0).
    pub rx_ns: Vec<u64>,
    /// See `rx_ns`.
    pub tx_ns: Vec<u64>,
    /// The controller's step (µs).
    pub compute_us: Vec<f64>,
}

/// One answered sample, as logged.
pub(super) struct Answered<'a> {
    pub(super) t_s: f64,
    pub(super) seq: u64,
    pub(super) y: &'a [f64],
    /// The state the controller acted on; `None` repeats the last one (a stop ramp).
    pub(super) estimate: Option<&'a [f64]>,
    pub(super) command: Command,
    pub(super) applied: f64,
    pub(super) rx_ns: u64,
    pub(super) tx_ns: u64,
    pub(super) compute_us: f64,
}

impl RigLog {
    /// Append `a` (into room reserved before the loop: no allocation while it runs).
    pub(super) fn record(&mut self, a: Answered) {
        self.t.push(a.t_s);
        self.seq.push(a.seq);
        self.y.extend_from_slice(a.y);
        match a.estimate {
            Some(e) => {
                self.n_estimate = e.len();
                self.estimates.extend_from_slice(e);
            }
            None if self.n_estimate > 0 => {
                let last = self.estimates.len() - self.n_estimate;
                self.estimates.extend_from_within(last..);
            }
            None => {}
        }
        self.commands.push(a.command);
        self.applied.push(a.applied);
        self.rx_ns.push(a.rx_ns);
        self.tx_ns.push(a.tx_ns);
        self.compute_us.push(a.compute_us);
    }
}

impl RigLog {
    /// An empty log of the channels `names` with room for `samples` samples of `m`
    /// channels and `n_estimate` estimated states.
    pub(super) fn with_room(
        names: Vec<String>,
        samples: usize,
        m: usize,
        n_estimate: usize,
    ) -> RigLog {
        RigLog {
            names,
            t: Vec::with_capacity(samples),
            seq: Vec::with_capacity(samples),
            y: Vec::with_capacity(samples * m),
            estimates: Vec::with_capacity(samples * n_estimate),
            commands: Vec::with_capacity(samples),
            applied: Vec::with_capacity(samples),
            rx_ns: Vec::with_capacity(samples),
            tx_ns: Vec::with_capacity(samples),
            compute_us: Vec::with_capacity(samples),
            ..RigLog::default()
        }
    }
}
