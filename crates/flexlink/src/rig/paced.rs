//! `flexlink emulate` in real time: the scenario's plant as a rig on the wall clock.
//! Every `step_s`, at an absolute deadline, it reads its sensors and sends the sample;
//! the command that answers it is applied from the instant it arrives (the plant is
//! integrated in two pieces over that sample); one that misses the sample is counted
//! late and the previous command is held. After `[safety] hold_samples` samples in a
//! row with no answer at all (a late one still shows the link alive), the rig ramps the
//! command to zero itself and keeps it there (a rig's own watchdog: a silent link must
//! not leave the last command on the motor), then ends the experiment. Faults are
//! injected on purpose: packet loss both ways (seeded), a one-way latency, a NaN
//! sensor, silence, a stuck encoder.

use std::io::ErrorKind;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::clock::sleep_until;
use super::emulate::{EmulateConfig, EmulatedRig};
use super::faults::Fault;
use super::protocol::{Status, decode_command};
use super::{RigError, RigField};
use crate::control::Command;
use crate::scenario::{SafeStop, Scenario};
use crate::sim::{Trajectory, interrupt};

/// What a paced emulation adds to the lockstep one.
#[derive(Debug, Clone, Default)]
pub struct PacedConfig {
    /// Probability that a datagram is lost, each way.
    pub loss: f64,
    /// Delay before each measurement leaves (µs).
    pub latency_us: u64,
    /// Faults to inject.
    pub faults: Vec<Fault>,
    /// Seed of the losses.
    pub seed: u64,
}

/// The most latency a door may add (µs): a second.
pub const MAX_LATENCY_US: u64 = 1_000_000;

impl PacedConfig {
    /// A loss probability in [0, 1] and a latency of at most [`MAX_LATENCY_US`].
    pub fn validate(&self) -> Result<(), RigError> {
        if !(0.0..=1.0).contains(&self.loss) {
            return Err(RigError::field(
                RigField::Loss,
                format!("must be a probability in [0, 1], got {}", self.loss),
            ));
        }
        if self.latency_us > MAX_LATENCY_US {
            return Err(RigError::field(
                RigField::Latency,
                format!(
                    "must be at most {MAX_LATENCY_US} µs, got {}",
                    self.latency_us
                ),
            ));
        }
        Ok(())
    }
}

/// What the paced emulator measured.
#[derive(Debug, Clone, Default)]
pub struct PacedTiming {
    /// Samples run.
    pub samples: usize,
    /// Commands that missed their sample (the previous one was held).
    pub late: u64,
    /// The rig time (s) at which the rig began its own stop: more than `hold_samples`
    /// samples in a row without an answer.
    pub rig_stop_s: Option<f64>,
    /// Measurements lost on purpose (`--loss`, `silence`).
    pub dropped: u64,
    /// Round trip of each answered sample (µs), from sending to the answer.
    pub round_trip_us: Vec<f64>,
    /// The actual period between sends (µs).
    pub period_us: Vec<f64>,
}

/// Run the rig of `scenario` on the wall clock against the controller of `cfg`.
pub fn emulate_paced(
    scenario: &Scenario,
    cfg: &EmulateConfig,
    paced: &PacedConfig,
    log: &mut Trajectory,
    timing: &mut PacedTiming,
) -> Result<(), RigError> {
    paced.validate()?;
    let mut rig = EmulatedRig::new(scenario, cfg, Duration::from_micros(100), log)?;
    let (steps, dt) = (rig.steps, rig.dt);
    let period = Duration::from_secs_f64(dt);
    let mut rng = ChaCha8Rng::seed_from_u64(paced.seed);
    let mut held = (0.0, Command::default());
    let safety = scenario.safety_limits();
    // Samples in a row without an answer, and the rig's own stop once there are too
    // many: the command it ramps down from and when it began.
    let mut missing = 0usize;
    let mut rig_stop: Option<(f64, f64)> = None;
    let mut stuck: Option<f64> = None;
    let mut last_send: Option<Instant> = None;
    *timing = PacedTiming::default();
    let start = Instant::now() + Duration::from_millis(1);
    for k in 0..=steps {
        let t = k as f64 * dt;
        if interrupt::requested() {
            return Err(RigError::Interrupted { t_s: t });
        }
        let tick = start + period * k as u32;
        sleep_until(tick);
        rig.measure();
        for f in &paced.faults {
            match *f {
                Fault::SensorNan { .. } if f.active(t) => rig.y[0] = f64::NAN,
                Fault::StuckEncoder { .. } if f.active(t) => {
                    let v = *stuck.get_or_insert(rig.y[0]);
                    rig.y[0] = v;
                }
                _ => {}
            }
        }
        let silent = paced
            .faults
            .iter()
            .any(|f| matches!(f, Fault::Silence { .. }) && f.active(t));
        let n = rig.encode(k as f64, t);
        if paced.latency_us > 0 {
            sleep_until(Instant::now() + Duration::from_micros(paced.latency_us));
        }
        let sent_at = Instant::now();
        if silent || rng.random::<f64>() < paced.loss {
            timing.dropped += 1;
        } else {
            let _ = rig.socket.send(&rig.packet[..n]);
        }
        if let Some(prev) = last_send {
            timing.period_us.push((sent_at - prev).as_secs_f64() * 1e6);
        }
        last_send = Some(sent_at);
        // Wait for the answer until the next tick; apply it from its arrival.
        let next = tick + period;
        let d = rig.disturbance.sample(k);
        let mut arrived: Option<(f64, f64, Command)> = None; // (fraction of the sample, u, parts)
        // A late answer (to an earlier sample) is not applied, but it shows the link is
        // alive: it feeds the rig's watchdog, as any packet feeds a real rig's.
        let mut alive = false;
        while arrived.is_none() && Instant::now() < next && k < steps {
            // Block until the answer or the next tick (no busy wait: under SCHED_FIFO a
            // spinning rig would starve a controller sharing its CPU).
            let left = next.saturating_duration_since(Instant::now());
            let _ = rig
                .socket
                .set_read_timeout(Some(left.max(Duration::from_micros(10))));
            let mut buf = rig.answer;
            match rig.socket.recv(&mut buf) {
                Ok(len) => {
                    let Some((seq, [u, u_nom, u_ism, s], status)) = decode_command(&buf[..len])
                    else {
                        continue;
                    };
                    if status == Status::Stopped {
                        // The safe command from now on, and the log shows it.
                        rig.log(log, t, &Command::default(), 0.0, d);
                        timing.samples += 1;
                        return Err(RigError::Stopped { t_s: t });
                    }
                    if rng.random::<f64>() < paced.loss {
                        continue; // lost on the way back
                    }
                    if seq != k as u64 {
                        alive |= seq < k as u64;
                        continue; // an old answer
                    }
                    let now = Instant::now();
                    timing
                        .round_trip_us
                        .push((now - sent_at).as_secs_f64() * 1e6);
                    let frac = ((now - tick).as_secs_f64() / dt).clamp(0.0, 1.0);
                    let cmd = Command {
                        u_nom,
                        u_ism,
                        s,
                        ..Command::default()
                    };
                    arrived = Some((frac, u, cmd));
                }
                Err(e) if super::nothing_yet(&e) => {}
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    let e = rig.gone(t);
                    if matches!(e, RigError::Stopped { .. }) {
                        rig.log(log, t, &Command::default(), 0.0, d);
                        timing.samples += 1;
                    }
                    return Err(e);
                }
                Err(e) => return Err(RigError::Io(format!("receive: {e}"))),
            }
        }
        if arrived.is_none() && k < steps {
            timing.late += 1;
        }
        if arrived.is_some() || alive {
            missing = 0;
        } else if k < steps {
            missing += 1;
        }
        if rig_stop.is_none() && missing > safety.hold_samples {
            rig_stop = Some((held.0, t));
            timing.rig_stop_s = Some(t);
        }
        let (frac, u_new, cmd) = match (rig_stop, arrived) {
            // The rig's own stop holds whatever arrives after it: it does not resume.
            (Some((from, began)), _) => {
                let left = match safety.stop {
                    SafeStop::Ramp(r) => (1.0 - (t - began) / r).max(0.0),
                    SafeStop::Zero => 0.0,
                };
                (0.0, from * left, Command::default())
            }
            (None, Some(a)) => a,
            (None, None) => (1.0, held.0, held.1),
        };
        rig.log(log, t, &cmd, u_new, d);
        timing.samples += 1;
        // Once the ramp is done the stopped rig ends the experiment: a controller still
        // answering would otherwise integrate against an arm that no longer follows.
        if let Some((_, began)) = rig_stop
            && u_new == 0.0
        {
            rig.end();
            return Err(RigError::RigStopped {
                t_s: began,
                hold_samples: safety.hold_samples,
            });
        }
        if k == steps {
            break;
        }
        // The held command until the new one arrived, the new one after.
        let (u_old, t_split) = (held.0, t + frac * dt);
        let t_next = (k + 1) as f64 * dt;
        let plant_step = |rig: &mut EmulatedRig, u: f64, from: f64, to: f64| {
            if to > from {
                rig.stepper
                    .step(u + d / rig.k_u, to - from, from, to)
                    .map_err(|e| RigError::Plant(e.to_string()))
            } else {
                Ok(())
            }
        };
        plant_step(&mut rig, u_old, t, t_split)?;
        plant_step(&mut rig, u_new, t_split, t_next)?;
        held = (u_new, cmd);
    }
    rig.end();
    Ok(())
}
