//! `flexlink rig`: the scenario's controller served over the rig protocol. The rig is
//! the clock: each measurement packet from the peer is answered with the command for
//! it. The first sender becomes the peer (or only the one named); anyone else's
//! datagrams are dropped and counted, rejected packets never reach the controller, and
//! the loop stops when the rig ends the experiment, the duration is reached, the
//! watchdog sees no valid measurement for too long, the controller fails, or an
//! interrupt is requested — answering "stopped" each time.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use super::super::protocol::{
    MAX_CHANNELS, Measurement, MeasurementDecoder, Status, encode_applied,
};
use super::super::safety::SafetyMonitor;
use super::super::{RigController, RigError};
use super::ServeConfig;
use super::log::{Answered, RigLog};
use super::session::Session;
use super::stop::StopReason;
use crate::control::Command;
use crate::scenario::{SafeStop, Scenario};
use crate::sim::MAX_STEPS;

/// What the loop counted.
#[derive(Debug, Clone, PartialEq)]
pub struct ServeReport {
    /// Why it stopped.
    pub stop: StopReason,
    /// The address it listened on (with the port the system chose for port 0).
    pub local: SocketAddr,
    /// Rejected packets, by reason.
    pub rejected: super::super::protocol::Rejections,
    /// Datagrams from a sender other than the peer.
    pub foreign: u64,
    /// Samples missing from the peer's sequence (gaps).
    pub lost: u64,
    /// Repeats of the last sample (answered again, not stepped: not rejections).
    pub repeated: u64,
    /// The socket's receive buffer as the kernel granted it (bytes; `None` where it
    /// cannot be asked), sized for [`RECEIVE_BUFFER_S`](crate::rig::socket::RECEIVE_BUFFER_S) of the rig's samples.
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

    /// [`Server::serve`] answering with `controller` (a [`super::super::Player`] for an
    /// experiment) instead of the scenario's; the scenario's `[safety]` still applies.
    pub fn serve_with(
        self,
        scenario: &Scenario,
        controller: &mut dyn RigController,
        cfg: &ServeConfig,
        log: &mut RigLog,
    ) -> Result<ServeReport, RigError> {
        cfg.validate()?;
        let receive_buffer_bytes =
            super::super::socket::size_receive_buffer(&self.socket, scenario.settings.step_s);
        let m = controller.measurement_len();
        let mut decoder = MeasurementDecoder::new(m)
            .ok_or_else(|| RigError::Setup(format!("{m} channels exceed {MAX_CHANNELS}")))?;
        *log = room_for(scenario, cfg, m);
        let mut serving = Serving {
            socket: &self.socket,
            session: Session::new(cfg, cfg.watchdog_for(scenario)),
            monitor: SafetyMonitor::new(scenario, &log.names),
            controller,
            log,
            end_of_run: cfg.duration_s.map(|d| d - 0.5 * scenario.settings.step_s),
        };
        let (mut buf, mut y) = ([0u8; 8 * (MAX_CHANNELS + 3)], [0.0; MAX_CHANNELS]);
        let mut mode = Mode::Running;
        let stop = loop {
            if let Some(expired) = serving.session.expired() {
                break match (expired, mode) {
                    // A rig gone silent during a stop ramp: the stop's own reason stands.
                    (StopReason::Watchdog, Mode::Stopping { reason, .. }) => reason,
                    (expired, _) => expired,
                };
            }
            let Some((n, from)) = self.receive(&mut serving.session, &mut buf)? else {
                continue;
            };
            let arrived = Instant::now();
            let (seq, t_s) = match decoder.decode(&buf[..n], &mut y[..m]) {
                Ok(Measurement::Sample { seq, t_s }) => (seq, t_s),
                Ok(Measurement::Repeat { .. }) => {
                    serving.session.resend(&self.socket, from);
                    continue;
                }
                Ok(Measurement::End { seq }) => {
                    serving.session.end_seq = Some(seq);
                    break StopReason::RigEnded;
                }
                Err(_) => continue, // counted by the decoder
            };
            let rx_ns = serving.session.arrived(seq, arrived);
            let sample = Sample {
                seq,
                t_s,
                y: &y[..m],
                rx_ns,
                from,
            };
            let next = match mode {
                Mode::Stopping {
                    reason,
                    from_u,
                    began,
                } => serving.ramp(&sample, reason, from_u, began),
                Mode::Running => serving.step(&sample)?,
            };
            mode = match next {
                Next::Go(mode) => mode,
                Next::Stop(reason) => break reason,
            };
        };
        serving.session.say_stopped(&self.socket);
        Ok(ServeReport {
            stop,
            local: self.local,
            rejected: decoder.rejected,
            foreign: serving.session.foreign,
            lost: serving.session.lost,
            repeated: decoder.repeated,
            receive_buffer_bytes,
        })
    }

    /// The next datagram from the peer, or why to go round again (`Ok(None)`: nothing in
    /// time, or someone else's).
    fn receive(
        &self,
        session: &mut Session,
        buf: &mut [u8],
    ) -> Result<Option<(usize, SocketAddr)>, RigError> {
        match self.socket.recv_from(buf) {
            Ok((n, from)) => Ok(session.accept(from).then_some((n, from))),
            Err(e) if super::super::nothing_yet(&e) => Ok(None),
            Err(e) => Err(RigError::Io(format!("receive: {e}"))),
        }
    }
}

/// The log of a serving, its channels named, with room for the scenario's (or the given)
/// duration, so that the loop does not allocate while it runs.
fn room_for(scenario: &Scenario, cfg: &ServeConfig, m: usize) -> RigLog {
    let names: Vec<String> = match scenario.measurement_names() {
        n if !n.is_empty() => n.into_iter().map(String::from).collect(),
        _ => scenario.plant.state_names(),
    };
    let duration = cfg.duration_s.unwrap_or(scenario.settings.duration_s);
    let samples =
        ((duration / scenario.settings.step_s).round() as usize + 1).min(MAX_STEPS as usize + 1);
    let adapted = scenario.estimator.as_ref().map(|e| e.adapt.as_slice());
    let parameter_names = adapted
        .unwrap_or_default()
        .iter()
        .map(|k| (k.name.clone(), k.unit))
        .collect();
    RigLog::with_room(
        names,
        samples,
        m,
        scenario.model.n_states(),
        parameter_names,
    )
}

/// Whether the controller answers, or a stop ramps the command down.
enum Mode {
    Running,
    /// A limit was crossed: the command `from_u` ramps down from rig time `began`, and
    /// the loop ends with `reason` at zero.
    Stopping {
        reason: StopReason,
        from_u: f64,
        began: f64,
    },
}

/// What a sample leads to.
enum Next {
    Go(Mode),
    Stop(StopReason),
}

/// A valid sample from the peer.
struct Sample<'y> {
    seq: u64,
    t_s: f64,
    y: &'y [f64],
    rx_ns: u64,
    from: SocketAddr,
}

/// One serving under way: the socket, the peer, the limits, the controller, the log.
struct Serving<'a> {
    socket: &'a UdpSocket,
    session: Session,
    monitor: SafetyMonitor<'a>,
    controller: &'a mut dyn RigController,
    log: &'a mut RigLog,
    /// The rig time of the last sample a given duration answers.
    end_of_run: Option<f64>,
}

impl Serving<'_> {
    /// Answer `s` with the controller's command within the limits; a crossing starts
    /// the stop (or ends the loop with a zero stop).
    fn step(&mut self, s: &Sample) -> Result<Next, RigError> {
        let wrong_rate = self.monitor.observe_clock(s.seq, s.t_s);
        let t0 = Instant::now();
        let outcome = self.controller.step_measured(s.t_s, s.y);
        let compute_us = t0.elapsed().as_secs_f64() * 1e6;
        let cmd = match outcome {
            Ok(c) if c.torque().is_finite() => c,
            Ok(c) => {
                return Ok(Next::Stop(StopReason::ControllerFailed(format!(
                    "non-finite command {}",
                    c.torque()
                ))));
            }
            Err(e) => return Ok(Next::Stop(StopReason::ControllerFailed(e.to_string()))),
        };
        let u = self.monitor.clip(cmd.torque());
        let trip = self
            .monitor
            .check(wrong_rate, self.controller.estimate(), s.y);
        let zero = self.monitor.stop() == SafeStop::Zero;
        let (status, sent) = match (&trip, zero) {
            (None, _) => (Status::Running, u),
            (Some(_), true) => (Status::Stopping, 0.0),
            (Some(_), false) => (Status::Stopping, u),
        };
        let packet = encode_applied(s.seq, sent, &cmd, status);
        self.session
            .answer(self.socket, s.from, packet)
            .map_err(|e| RigError::Io(format!("send to {}: {e}", s.from)))?;
        self.log.record(Answered {
            t_s: s.t_s,
            seq: s.seq,
            y: s.y,
            estimate: self.controller.estimate(),
            parameters: self.controller.parameters(),
            command: cmd,
            applied: sent,
            rx_ns: s.rx_ns,
            tx_ns: self.session.now_ns(),
            compute_us,
        });
        if let Some(trip) = trip {
            let reason = StopReason::Safety {
                trip,
                t_s: s.t_s,
                sample: self.log.t.len() - 1,
            };
            return Ok(if zero {
                Next::Stop(reason)
            } else {
                Next::Go(Mode::Stopping {
                    reason,
                    from_u: u,
                    began: s.t_s,
                })
            });
        }
        if self.end_of_run.is_some_and(|end| s.t_s >= end) {
            return Ok(Next::Stop(StopReason::Duration));
        }
        Ok(Next::Go(Mode::Running))
    }

    /// Answer `s` on the stop ramp, at the rig's clock, without a controller step; the
    /// loop ends with `reason` once the ramp reaches zero.
    fn ramp(&mut self, s: &Sample, reason: StopReason, from_u: f64, began: f64) -> Next {
        // The rig's clock is watched during the ramp too (its trip cannot add to a stop).
        let _ = self.monitor.observe_clock(s.seq, s.t_s);
        let Some(left) = self.monitor.ramp_left(s.t_s, began) else {
            return Next::Stop(reason);
        };
        let ramped = from_u * left;
        let packet = encode_applied(s.seq, ramped, &Command::default(), Status::Stopping);
        let _ = self.session.answer(self.socket, s.from, packet);
        // Logged too: nothing measured is lost.
        self.log.record(Answered {
            t_s: s.t_s,
            seq: s.seq,
            y: s.y,
            estimate: None,
            parameters: None,
            command: Command::default(),
            applied: ramped,
            rx_ns: s.rx_ns,
            tx_ns: self.session.now_ns(),
            compute_us: 0.0,
        });
        Next::Go(Mode::Stopping {
            reason,
            from_u,
            began,
        })
    }
}
