//! `flexlink emulate`: the scenario's true plant as a rig. Every sample it reads its
//! sensors, sends the measurement packet to the controller, and applies the command
//! that answers it over the sample. In lockstep there is no wall clock: it waits for
//! each answer, so its log equals `flexlink run`'s bit for bit (the loop is
//! `simulate`'s, with the controller across a socket).

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use super::field::{check_duration, check_wait};
use super::protocol::{COMMAND_BYTES, MAX_CHANNELS, Status, decode_command, encode_measurement};
use super::{RigError, RigField};
use crate::control::Command;
use crate::scenario::Scenario;
use crate::sensors::SensorSet;
use crate::sim::{DisturbanceSignal, PlantStepper, Trajectory, interrupt};

/// How long the lockstep emulator waits for an answer before sending the sample again.
const RESEND: Duration = Duration::from_millis(20);

/// How the emulator runs.
#[derive(Debug, Clone)]
pub struct EmulateConfig {
    /// Where the controller listens.
    pub controller: SocketAddr,
    /// Simulated time (s); the scenario's `duration_s` when `None`.
    pub duration_s: Option<f64>,
    /// How long to wait for one answer before giving up (lockstep).
    pub answer_timeout: Duration,
    /// The rig's own address; an ephemeral port when `None`.
    pub bind: Option<SocketAddr>,
}

/// The longest answer timeout a door may ask for.
pub const MAX_ANSWER_TIMEOUT: Duration = Duration::from_secs(600);

impl EmulateConfig {
    /// A duration that is a positive finite time, and an answer timeout of 1 ms to
    /// [`MAX_ANSWER_TIMEOUT`].
    pub fn validate(&self) -> Result<(), RigError> {
        check_duration(self.duration_s)?;
        check_wait(
            RigField::AnswerTimeout,
            self.answer_timeout,
            MAX_ANSWER_TIMEOUT,
        )
    }
}

/// The scenario's plant as a rig: its socket to the controller, the plant, its sensors
/// and disturbances, and the buffers of one sample (shared by the lockstep and the
/// paced emulators).
pub(super) struct EmulatedRig {
    pub(super) socket: UdpSocket,
    pub(super) stepper: PlantStepper,
    sensors: Option<SensorSet>,
    pub(super) disturbance: DisturbanceSignal,
    pub(super) k_u: f64,
    /// Values per measurement.
    pub(super) m: usize,
    pub(super) steps: usize,
    pub(super) dt: f64,
    pub(super) y: [f64; MAX_CHANNELS],
    pub(super) packet: [u8; 8 * (MAX_CHANNELS + 2)],
    pub(super) answer: [u8; 2 * COMMAND_BYTES],
}

impl EmulatedRig {
    /// Bind, connect to the controller, set the plant at its initial state, and start
    /// `log` for it.
    pub(super) fn new(
        scenario: &Scenario,
        cfg: &EmulateConfig,
        read_timeout: Duration,
        log: &mut Trajectory,
    ) -> Result<Self, RigError> {
        cfg.validate()?;
        let settings = crate::sim::SimSettings {
            duration_s: cfg.duration_s.unwrap_or(scenario.settings.duration_s),
            ..scenario.settings
        };
        settings
            .validate()
            .map_err(|e| RigError::Setup(e.to_string()))?;
        let bind: SocketAddr = match cfg.bind {
            Some(b) => b,
            None if cfg.controller.ip().is_loopback() => "127.0.0.1:0".parse().expect("an address"),
            None => "0.0.0.0:0".parse().expect("an address"),
        };
        let socket =
            UdpSocket::bind(bind).map_err(|e| RigError::Io(format!("bind {bind}: {e}")))?;
        socket
            .connect(cfg.controller)
            .map_err(|e| RigError::Io(format!("connect {}: {e}", cfg.controller)))?;
        socket
            .set_read_timeout(Some(read_timeout))
            .map_err(|e| RigError::Io(e.to_string()))?;
        let plant = &scenario.plant;
        let stepper = PlantStepper::new(
            plant.clone(),
            &scenario.initial_state,
            settings.divergence_bound,
        )
        .and_then(|s| s.with_changes(&scenario.plant_changes))
        .map_err(|e| RigError::Setup(e.to_string()))?;
        let names = scenario.measurement_names();
        let m = if names.is_empty() {
            plant.n_states()
        } else {
            names.len()
        };
        *log = Trajectory {
            n_states: plant.n_states(),
            measurement_names: names,
            ..Trajectory::default()
        };
        Ok(EmulatedRig {
            socket,
            stepper,
            sensors: scenario
                .sensors()
                .filter(|_| scenario.sensors_declared)
                .map(|cfg| SensorSet::new(cfg, plant)),
            disturbance: scenario.disturbance_signal(),
            k_u: plant.coefficients().actuator.torque_per_input,
            m,
            steps: settings.n_steps(),
            dt: settings.step_s,
            y: [0.0; MAX_CHANNELS],
            packet: [0u8; 8 * (MAX_CHANNELS + 2)],
            answer: [0u8; 2 * COMMAND_BYTES],
        })
    }

    /// Read the sensors at the current state into `y`.
    pub(super) fn measure(&mut self) {
        let x = self.stepper.state();
        match &mut self.sensors {
            Some(s) => s.measure(x, &mut self.y),
            None => self.y[..self.m].copy_from_slice(x),
        }
    }

    /// The measurement packet of sample `seq` at `t_s` (its length in `packet`).
    pub(super) fn encode(&mut self, seq: f64, t_s: f64) -> usize {
        encode_measurement(seq, t_s, &self.y[..self.m], &mut self.packet)
            .expect("room for the channels")
    }

    /// Log sample `k`: the state, the command's parts, the input `u` applied, `y`.
    pub(super) fn log(&self, log: &mut Trajectory, t: f64, cmd: &Command, u: f64, d: f64) {
        log.push(t, self.stepper.state(), cmd, d, self.stepper.plant());
        // What the rig applies is the packet's `u` (the controller's safety layer may
        // have changed it from u_nom + u_ism).
        if let Some(last) = log.u.last_mut() {
            *last = u;
        }
        if !log.measurement_names.is_empty() {
            log.measurements.extend_from_slice(&self.y[..self.m]);
        }
    }

    /// The controller's socket refused (it is gone, or it stopped and closed): the
    /// stopped answer it sent before closing, if one is still queued, else the refusal.
    pub(super) fn gone(&mut self, t_s: f64) -> RigError {
        gone(&self.socket, &mut self.answer, t_s)
    }

    /// Tell the controller the experiment is over (a negative `seq`).
    pub(super) fn end(&mut self) {
        let t = self.steps as f64 * self.dt;
        let n = self.encode(-1.0, t);
        let _ = self.socket.send(&self.packet[..n]);
    }
}

/// Emulate the rig of `scenario` against the controller at `cfg.controller`, logging
/// into `log` (every sample up to a failure stays there).
pub fn emulate(
    scenario: &Scenario,
    cfg: &EmulateConfig,
    log: &mut Trajectory,
) -> Result<(), RigError> {
    let mut rig = EmulatedRig::new(scenario, cfg, Duration::from_millis(5), log)?;
    let (steps, dt) = (rig.steps, rig.dt);
    for k in 0..=steps {
        let t = k as f64 * dt;
        if interrupt::requested() {
            return Err(RigError::Interrupted { t_s: t });
        }
        rig.measure();
        let n = rig.encode(k as f64, t);
        let mut answer = rig.answer;
        let d = rig.disturbance.sample(k);
        let (u, cmd) = match ask(
            &rig.socket,
            &rig.packet[..n],
            k as u64,
            cfg.answer_timeout,
            &mut answer,
            t,
        ) {
            Ok(answered) => answered,
            Err(e @ RigError::Stopped { .. }) => {
                // Stopped means the safe command from now on: the log shows it.
                rig.log(log, t, &Command::default(), 0.0, d);
                return Err(e);
            }
            Err(e) => return Err(e),
        };
        rig.log(log, t, &cmd, u, d);
        if k == steps {
            break;
        }
        rig.stepper
            .step(u + d / rig.k_u, dt, t, (k + 1) as f64 * dt)
            .map_err(|e| RigError::Plant(e.to_string()))?;
    }
    rig.end();
    Ok(())
}

/// Send the measurement `packet` of sample `seq` and wait for its answer: the input to
/// apply and the command's parts. UDP may lose either datagram, so the packet is sent
/// again every [`RESEND`] without an answer (the controller answers a repeat with the
/// same command, not a second step); older answers are skipped; a stopped controller
/// or no answer within `timeout` is an error.
fn ask(
    socket: &UdpSocket,
    packet: &[u8],
    seq: u64,
    timeout: Duration,
    buf: &mut [u8],
    t_s: f64,
) -> Result<(f64, Command), RigError> {
    let mut spare = [0u8; 2 * COMMAND_BYTES];
    let mut send = || match socket.send(packet) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == ErrorKind::ConnectionRefused => Err(gone(socket, &mut spare, t_s)),
        Err(e) => Err(RigError::Io(format!("send to the controller: {e}"))),
    };
    send()?;
    let start = std::time::Instant::now();
    let mut last_sent = start;
    loop {
        if last_sent.elapsed() > RESEND {
            send()?;
            last_sent = std::time::Instant::now();
        }
        if interrupt::requested() {
            return Err(RigError::Interrupted { t_s });
        }
        match socket.recv(buf) {
            Ok(n) => {
                let Some((got, parts, status)) = decode_command(&buf[..n]) else {
                    continue; // not a command packet: ignored
                };
                if status == Status::Stopped {
                    return Err(RigError::Stopped { t_s });
                }
                if got == seq {
                    let [u, u_nom, u_ism, s] = parts;
                    let cmd = Command {
                        u_nom,
                        u_ism,
                        s,
                        ..Command::default()
                    };
                    return Ok((u, cmd));
                }
            }
            Err(e) if super::nothing_yet(&e) => {}
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                return Err(gone(socket, buf, t_s));
            }
            Err(e) => return Err(RigError::Io(format!("receive from the controller: {e}"))),
        }
        if start.elapsed() > timeout {
            return Err(RigError::NoAnswer { seq, t_s });
        }
    }
}

/// After a refusal (the kernel's answer to a datagram sent to a closed port): the
/// stopped answer the controller sent before it closed, if it is still queued (Linux
/// reports the refusal before queued datagrams), else the refusal as an error.
fn gone(socket: &UdpSocket, buf: &mut [u8], t_s: f64) -> RigError {
    // A few reads: each returns a queued datagram, another refusal, or times out.
    for _ in 0..8 {
        match socket.recv(buf) {
            Ok(n) => {
                if let Some((_, _, Status::Stopped)) = decode_command(&buf[..n]) {
                    return RigError::Stopped { t_s };
                }
            }
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
            Err(_) => break,
        }
    }
    RigError::Io("the controller is not listening (connection refused)".into())
}
