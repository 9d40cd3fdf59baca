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
    let mut hold = Hold {
        missing: 0,
        stop: None,
        hold_samples: safety.hold_samples,
    };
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
        apply_faults(&mut rig.y, &paced.faults, t, &mut stuck);
        let sent_at = send(&mut rig, paced, (k, t), &mut rng, timing);
        if let Some(prev) = last_send {
            timing.period_us.push((sent_at - prev).as_secs_f64() * 1e6);
        }
        last_send = Some(sent_at);
        // Wait for the answer until the next tick; apply it from its arrival.
        let next = tick + period;
        let d = rig.disturbance.sample(k);
        let Waited { arrived, alive } = if k < steps {
            let mut wait = Wait {
                rng: &mut rng,
                loss: paced.loss,
                timing: &mut *timing,
                log: &mut *log,
            };
            wait.answer(&mut rig, k, t, d, (tick, next, sent_at))?
        } else {
            Waited {
                arrived: None,
                alive: false,
            }
        };
        if k < steps {
            if arrived.is_none() {
                timing.late += 1;
            }
            hold.observe(arrived.is_some() || alive, held.0, t, timing);
        }
        let rig_stop = hold.stop;
        let (frac, u_new, cmd) = applied(rig_stop, arrived, held, t, safety.stop);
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
        step_sample(&mut rig, (held.0, u_new), frac, k, d)?;
        held = (u_new, cmd);
    }
    rig.end();
    Ok(())
}

/// The rig's watchdog: samples in a row without an answer, and its own stop once there
/// are more than `hold_samples` — the command it ramps down from and when it began.
struct Hold {
    missing: usize,
    stop: Option<(f64, f64)>,
    hold_samples: usize,
}

impl Hold {
    /// A sample at `t` answered or not (`heard`: its answer, or a late one, arrived);
    /// `held` is the command the rig holds.
    fn observe(&mut self, heard: bool, held: f64, t: f64, timing: &mut PacedTiming) {
        self.missing = if heard { 0 } else { self.missing + 1 };
        if self.stop.is_none() && self.missing > self.hold_samples {
            self.stop = Some((held, t));
            timing.rig_stop_s = Some(t);
        }
    }
}

/// Measurement `k` (at `t`) sent, after the latency asked for, unless a silence or a
/// drawn loss drops it; when it left.
fn send(
    rig: &mut EmulatedRig,
    paced: &PacedConfig,
    (k, t): (usize, f64),
    rng: &mut ChaCha8Rng,
    timing: &mut PacedTiming,
) -> Instant {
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
    sent_at
}

/// What the rig applies over the sample at `t`: the fraction of the sample from which,
/// the input and its parts. Its own stop (`rig_stop`: the input it ramps down from and
/// when it began) holds whatever arrives after it — it does not resume; else the
/// answer that arrived, else the `held` command all sample long.
fn applied(
    rig_stop: Option<(f64, f64)>,
    arrived: Option<(f64, f64, Command)>,
    held: (f64, Command),
    t: f64,
    stop: SafeStop,
) -> (f64, f64, Command) {
    match (rig_stop, arrived) {
        (Some((from, began)), _) => {
            let left = match stop {
                SafeStop::Ramp(r) => (1.0 - (t - began) / r).max(0.0),
                SafeStop::Zero => 0.0,
            };
            (0.0, from * left, Command::default())
        }
        (None, Some(a)) => a,
        (None, None) => (1.0, held.0, held.1),
    }
}

/// The faults active at `t` applied to the measurement `y` (a stuck encoder keeps the
/// reading it had when it stuck, in `stuck`).
fn apply_faults(y: &mut [f64], faults: &[Fault], t: f64, stuck: &mut Option<f64>) {
    for f in faults {
        match *f {
            Fault::SensorNan { .. } if f.active(t) => y[0] = f64::NAN,
            Fault::StuckEncoder { .. } if f.active(t) => y[0] = *stuck.get_or_insert(y[0]),
            _ => {}
        }
    }
}

/// Sample `k` of the plant under the disturbance `d`: the held command `u.0` until the
/// new one arrived (at `frac` of the sample), the new one `u.1` after.
fn step_sample(
    rig: &mut EmulatedRig,
    (u_old, u_new): (f64, f64),
    frac: f64,
    k: usize,
    d: f64,
) -> Result<(), RigError> {
    let dt = rig.dt;
    let t = k as f64 * dt;
    let t_split = t + frac * dt;
    let t_next = (k + 1) as f64 * dt;
    let v = d / rig.k_u;
    plant_step(rig, u_old + v, t, t_split)?;
    plant_step(rig, u_new + v, t_split, t_next)
}

/// The plant from `from` to `to` under the input `u` (nothing for an empty span).
fn plant_step(rig: &mut EmulatedRig, u: f64, from: f64, to: f64) -> Result<(), RigError> {
    if to > from {
        rig.stepper
            .step(u, to - from, from, to)
            .map_err(|e| RigError::Plant(e.to_string()))
    } else {
        Ok(())
    }
}

/// What waiting for a sample's answer found: the answer (the fraction of the sample at
/// which it arrived, the input and its parts), and whether a late answer to an earlier
/// sample showed the link alive.
struct Waited {
    arrived: Option<(f64, f64, Command)>,
    alive: bool,
}

/// Waiting for answers, with the losses on the way back drawn and the round trips timed.
struct Wait<'a> {
    rng: &'a mut ChaCha8Rng,
    loss: f64,
    timing: &'a mut PacedTiming,
    log: &'a mut Trajectory,
}

impl Wait<'_> {
    /// Wait until sample `k`'s answer or the next tick (`times`: this tick, the next,
    /// when the measurement left); a "stopped" answer or a vanished controller ends the
    /// emulation with the sample logged.
    fn answer(
        &mut self,
        rig: &mut EmulatedRig,
        k: usize,
        t: f64,
        d: f64,
        (tick, next, sent_at): (Instant, Instant, Instant),
    ) -> Result<Waited, RigError> {
        let dt = rig.dt;
        let mut arrived: Option<(f64, f64, Command)> = None;
        // A late answer (to an earlier sample) is not applied, but it shows the link is
        // alive: it feeds the rig's watchdog, as any packet feeds a real rig's.
        let mut alive = false;
        while arrived.is_none() && Instant::now() < next {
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
                        rig.log(self.log, t, &Command::default(), 0.0, d);
                        self.timing.samples += 1;
                        return Err(RigError::Stopped { t_s: t });
                    }
                    if self.rng.random::<f64>() < self.loss {
                        continue; // lost on the way back
                    }
                    if seq != k as u64 {
                        alive |= seq < k as u64;
                        continue; // an old answer
                    }
                    let now = Instant::now();
                    self.timing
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
                        rig.log(self.log, t, &Command::default(), 0.0, d);
                        self.timing.samples += 1;
                    }
                    return Err(e);
                }
                Err(e) => return Err(RigError::Io(format!("receive: {e}"))),
            }
        }
        Ok(Waited { arrived, alive })
    }
}
