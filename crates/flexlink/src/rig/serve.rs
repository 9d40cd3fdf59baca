//! `flexlink rig`: the scenario's controller served over the rig protocol. The rig is
//! the clock: each measurement packet from the peer is answered with the command for
//! it. The first sender becomes the peer (or only the one named); anyone else's
//! datagrams are dropped and counted, rejected packets never reach the controller, and
//! the loop stops when the rig ends the experiment, the duration is reached, the
//! watchdog sees no valid measurement for too long, the controller fails, or an
//! interrupt is requested — answering "stopped" each time.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use super::period::{self, PeriodWatch};
use super::protocol::{
    MAX_CHANNELS, Measurement, MeasurementDecoder, Rejections, Status, encode_applied,
    encode_command, encode_end_answer,
};
use super::{RigController, RigError};
use crate::control::Command;
use crate::scenario::{SafeStop, Scenario, Trip};
use crate::sim::interrupt;

/// How the server runs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// Where to listen.
    pub listen: SocketAddr,
    /// The only sender accepted; the first sender when `None`.
    pub peer: Option<SocketAddr>,
    /// Stop after the sample at this rig time (s); the rig decides when `None`.
    pub duration_s: Option<f64>,
    /// Stop when no valid measurement arrives for this long once the first has; `None`:
    /// `[safety] watchdog_samples`, else 20 ms (at least
    /// `hold_samples + 1` samples).
    pub watchdog: Option<Duration>,
    /// Give up when no valid measurement has arrived this long after the start (a rig
    /// that never comes: the loop must not wait forever); `None`: wait.
    pub first_packet: Option<Duration>,
}

/// How long `flexlink rig` waits for its rig's first measurement by default.
pub const DEFAULT_FIRST_PACKET_S: u64 = 600;

impl ServeConfig {
    /// The watchdog for `scenario`: the flag, else the scenario's
    /// ([`SafetyLimits::watchdog_samples_at`]).
    pub fn watchdog_for(&self, scenario: &Scenario) -> Duration {
        let step = scenario.settings.step_s;
        let samples = scenario.safety_limits().watchdog_samples_at(step);
        self.watchdog
            .unwrap_or_else(|| Duration::from_secs_f64(samples as f64 * step))
    }
}

/// Why the loop stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The rig sent a negative `seq`.
    RigEnded,
    /// The sample at `duration_s` was answered.
    Duration,
    /// No valid measurement for longer than the watchdog.
    Watchdog,
    /// The controller's step failed (the message).
    ControllerFailed(String),
    /// An interrupt was requested (SIGINT, SIGTERM).
    Interrupted,
    /// No valid measurement arrived within `first_packet` of the start.
    NoRig,
    /// A `[safety]` limit was crossed at sample `sample` (rig time `t_s`).
    Safety {
        /// Which limit, its value and the limit.
        trip: Trip,
        /// When.
        t_s: f64,
        /// The sample.
        sample: usize,
    },
}

impl StopReason {
    /// In a few words, for `safety.json`.
    pub fn describe(&self) -> String {
        match self {
            StopReason::RigEnded => "the rig ended the experiment".into(),
            StopReason::Duration => "the duration was reached".into(),
            StopReason::Watchdog => "watchdog: no valid measurement in time".into(),
            StopReason::ControllerFailed(e) => format!("the controller failed: {e}"),
            StopReason::Interrupted => "interrupted".into(),
            StopReason::NoRig => "no rig: no valid measurement arrived in time".into(),
            StopReason::Safety { trip, .. } if trip.reason == period::SAMPLE_PERIOD => {
                format!(
                    "safety: {}: {}",
                    trip.reason,
                    period::describe(trip.value, trip.limit)
                )
            }
            StopReason::Safety { trip, .. } => format!(
                "safety: {} = {} crossed {}",
                trip.reason, trip.value, trip.limit
            ),
        }
    }

    /// Whether it is a safety stop (exit 3): a limit, the watchdog, a failed step.
    pub fn is_safety(&self) -> bool {
        matches!(
            self,
            StopReason::Safety { .. } | StopReason::Watchdog | StopReason::ControllerFailed(_)
        )
    }
}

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
struct Answered<'a> {
    t_s: f64,
    seq: u64,
    y: &'a [f64],
    /// The state the controller acted on; `None` repeats the last one (a stop ramp).
    estimate: Option<&'a [f64]>,
    command: Command,
    applied: f64,
    rx_ns: u64,
    tx_ns: u64,
    compute_us: f64,
}

impl RigLog {
    /// Append `a` (into room reserved before the loop: no allocation while it runs).
    fn record(&mut self, a: Answered) {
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

/// What the loop counted.
#[derive(Debug, Clone, PartialEq)]
pub struct ServeReport {
    /// Why it stopped.
    pub stop: StopReason,
    /// The address it listened on (with the port the system chose for port 0).
    pub local: SocketAddr,
    /// Rejected packets, by reason.
    pub rejected: Rejections,
    /// Datagrams from a sender other than the peer.
    pub foreign: u64,
    /// Samples missing from the peer's sequence (gaps).
    pub lost: u64,
    /// Repeats of the last sample (answered again, not stepped: not rejections).
    pub repeated: u64,
    /// The socket's receive buffer as the kernel granted it (bytes; `None` where it
    /// cannot be asked), sized for [`super::RECEIVE_BUFFER_S`] of the rig's samples.
    pub receive_buffer_bytes: Option<u64>,
}

/// A bound server, ready to run (bind first, so that a caller can learn the port).
pub struct Server {
    socket: UdpSocket,
    local: SocketAddr,
}

impl Server {
    /// Bind `listen`.
    pub fn bind(listen: SocketAddr) -> Result<Server, RigError> {
        let socket =
            UdpSocket::bind(listen).map_err(|e| RigError::Io(format!("bind {listen}: {e}")))?;
        let local = socket
            .local_addr()
            .map_err(|e| RigError::Io(e.to_string()))?;
        socket
            .set_read_timeout(Some(Duration::from_millis(20)))
            .map_err(|e| RigError::Io(e.to_string()))?;
        Ok(Server { socket, local })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Serve `scenario`'s controller until a stop, logging every answered sample.
    pub fn serve(
        self,
        scenario: &Scenario,
        cfg: &ServeConfig,
        log: &mut RigLog,
    ) -> Result<ServeReport, RigError> {
        let mut controller = scenario
            .measured_controller()
            .map_err(|e| RigError::Setup(e.to_string()))?;
        self.serve_with(scenario, &mut controller, cfg, log)
    }

    /// [`Server::serve`] answering with `controller` (a [`super::Player`] for an
    /// experiment) instead of the scenario's; the scenario's `[safety]` still applies.
    pub fn serve_with(
        self,
        scenario: &Scenario,
        controller: &mut dyn RigController,
        cfg: &ServeConfig,
        log: &mut RigLog,
    ) -> Result<ServeReport, RigError> {
        let receive_buffer_bytes =
            super::socket::size_receive_buffer(&self.socket, scenario.settings.step_s);
        let m = controller.measurement_len();
        let mut decoder = MeasurementDecoder::new(m)
            .ok_or_else(|| RigError::Setup(format!("{m} channels exceed {MAX_CHANNELS}")))?;
        let names: Vec<String> = match scenario.measurement_names() {
            n if !n.is_empty() => n.into_iter().map(String::from).collect(),
            _ => scenario.plant.state_names(),
        };
        // Room for the scenario's (or the given) duration, so that the loop does not
        // allocate while it runs.
        let duration = cfg.duration_s.unwrap_or(scenario.settings.duration_s);
        let samples = ((duration / scenario.settings.step_s).round() as usize + 1)
            .min(crate::sim::MAX_STEPS as usize + 1);
        *log = RigLog {
            names,
            ..RigLog::default()
        };
        log.t.reserve(samples);
        log.seq.reserve(samples);
        log.y.reserve(samples * m);
        log.estimates.reserve(samples * scenario.model.n_states());
        log.commands.reserve(samples);
        log.applied.reserve(samples);
        log.rx_ns.reserve(samples);
        log.tx_ns.reserve(samples);
        log.compute_us.reserve(samples);

        let limits = scenario.safety_limits();
        let encoder = log.names.iter().position(|n| n == "encoder");
        let watchdog = cfg.watchdog_for(scenario);
        let mut clock = PeriodWatch::new(scenario.settings.step_s, limits.period);
        // A stop under way: the trip, the command it ramps down from, and when it began.
        let mut stopping: Option<(StopReason, f64, f64)> = None;
        let start = Instant::now();
        // The log's time origin: the first valid sample's arrival.
        let mut origin: Option<Instant> = None;
        let ns =
            |origin: Instant, at: Instant| at.saturating_duration_since(origin).as_nanos() as u64;
        let mut peer = cfg.peer;
        let mut foreign = 0u64;
        let mut lost = 0u64;
        let mut last_seq: Option<u64> = None;
        let mut last_valid: Option<Instant> = None;
        let mut last_answer: Option<[u8; super::protocol::COMMAND_BYTES]> = None;
        let mut end_seq: Option<f64> = None;
        let (mut buf, mut y) = ([0u8; 8 * (MAX_CHANNELS + 3)], [0.0; MAX_CHANNELS]);
        let stop = loop {
            if interrupt::requested() {
                break StopReason::Interrupted;
            }
            if last_valid.is_some_and(|t| t.elapsed() > watchdog) {
                // A rig gone silent during a stop ramp: the stop's own reason stands.
                break stopping.take().map_or(StopReason::Watchdog, |(r, _, _)| r);
            }
            if last_valid.is_none() && cfg.first_packet.is_some_and(|d| start.elapsed() > d) {
                break StopReason::NoRig;
            }
            let (n, from) = match self.socket.recv_from(&mut buf) {
                Ok(got) => got,
                Err(e) if super::nothing_yet(&e) => {
                    continue;
                }
                Err(e) => return Err(RigError::Io(format!("receive: {e}"))),
            };
            match peer {
                Some(p) if p != from => {
                    foreign += 1;
                    continue;
                }
                None => peer = Some(from),
                _ => {}
            }
            let arrived = Instant::now();
            let (seq, t_s) = match decoder.decode(&buf[..n], &mut y[..m]) {
                Ok(Measurement::Repeat { .. }) => {
                    // The rig asks again for the sample just answered (its copy of the
                    // answer was lost): the same answer, not a second step.
                    if let Some(p) = &last_answer {
                        let _ = self.socket.send_to(p, from);
                    }
                    continue;
                }
                Err(_) => continue, // counted by the decoder
                Ok(Measurement::End { seq }) => {
                    end_seq = Some(seq);
                    break StopReason::RigEnded;
                }
                Ok(Measurement::Sample { seq, t_s }) => (seq, t_s),
            };
            last_valid = Some(arrived);
            let origin = *origin.get_or_insert(arrived);
            let rx = ns(origin, arrived);
            let wrong_rate = clock.observe(seq, t_s);
            if let Some(last) = last_seq {
                lost += seq.saturating_sub(last + 1);
            }
            last_seq = Some(seq);
            if let Some((reason, from_u, began)) = &stopping {
                // The stop ramp: answered at the rig's clock, no controller step.
                let ramp = match limits.stop {
                    SafeStop::Ramp(r) => r,
                    SafeStop::Zero => 0.0,
                };
                let left = if ramp > 0.0 {
                    1.0 - (t_s - began) / ramp
                } else {
                    0.0
                };
                if left <= 0.0 {
                    break reason.clone();
                }
                let ramped = from_u * left;
                let packet = encode_applied(seq, ramped, &Command::default(), Status::Stopping);
                let _ = self.socket.send_to(&packet, from);
                last_answer = Some(packet);
                // Logged too: nothing measured is lost.
                log.record(Answered {
                    t_s,
                    seq,
                    y: &y[..m],
                    estimate: None,
                    command: Command::default(),
                    applied: ramped,
                    rx_ns: rx,
                    tx_ns: ns(origin, Instant::now()),
                    compute_us: 0.0,
                });
                continue;
            }
            let t0 = Instant::now();
            let outcome = controller.step_measured(t_s, &y[..m]);
            let compute_us = t0.elapsed().as_secs_f64() * 1e6;
            let cmd = match outcome {
                Ok(c) if c.torque().is_finite() => c,
                Ok(c) => {
                    break StopReason::ControllerFailed(format!(
                        "non-finite command {}",
                        c.torque()
                    ));
                }
                Err(e) => break StopReason::ControllerFailed(e.to_string()),
            };
            let u = limits.clip(cmd.torque());
            // The rig's clock first, then the limits on the state the controller acted
            // on (the measurement itself when it is the full state).
            let trip: Option<Trip> = wrong_rate.or_else(|| match controller.estimate() {
                Some(x) => limits.check(x, &scenario.model),
                None if m == scenario.plant.n_states() => limits.check(&y[..m], &scenario.plant),
                // Channels and no estimate (a played experiment): the fence on the
                // encoder's angle is what can be checked.
                None => encoder.and_then(|i| limits.check_angle(y[i])),
            });
            let status = if trip.is_some() {
                Status::Stopping
            } else {
                Status::Running
            };
            let sent = if trip.is_some() && limits.stop == SafeStop::Zero {
                0.0
            } else {
                u
            };
            let packet = encode_applied(seq, sent, &cmd, status);
            self.socket
                .send_to(&packet, from)
                .map_err(|e| RigError::Io(format!("send to {from}: {e}")))?;
            last_answer = Some(packet);
            log.record(Answered {
                t_s,
                seq,
                y: &y[..m],
                estimate: controller.estimate(),
                command: cmd,
                applied: sent,
                rx_ns: rx,
                tx_ns: ns(origin, Instant::now()),
                compute_us,
            });
            if let Some(trip) = trip {
                let reason = StopReason::Safety {
                    trip,
                    t_s,
                    sample: log.t.len() - 1,
                };
                if limits.stop == SafeStop::Zero {
                    break reason;
                }
                stopping = Some((reason, u, t_s));
                continue;
            }
            if cfg
                .duration_s
                .is_some_and(|d| t_s >= d - 0.5 * scenario.settings.step_s)
            {
                break StopReason::Duration;
            }
        };
        // Say "stopped" to the peer, with the safe (zero) command: the end packet's
        // answer echoes its own seq, any other stop the last sample's.
        if let Some(p) = peer {
            let packet = match end_seq {
                Some(seq) => encode_end_answer(seq),
                None => encode_command(last_seq.unwrap_or(0), &Command::default(), Status::Stopped),
            };
            let _ = self.socket.send_to(&packet, p);
        }
        Ok(ServeReport {
            stop,
            local: self.local,
            rejected: decoder.rejected,
            foreign,
            lost,
            repeated: decoder.repeated,
            receive_buffer_bytes,
        })
    }
}
