//! Identification experiments: an input profile (PRBS, chirp or multisine) designed
//! within the scenario's input and `[safety]` limits, and its simulation on the
//! scenario's plant and sensors — optionally under a proportional hub-angle loop, since
//! the rigid mode is an integrator and an open-loop arm drifts off.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{ExperimentLog, Field, IdentifyError};
use crate::model::MAX_STATES;
use crate::scenario::Scenario;
use crate::sensors::{ChannelKind, SensorSet};
use crate::sim::{MAX_STEPS, PlantStepper};

/// The shape of the excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// A maximum-length pseudo-random binary sequence (±A), clocked at `2.5 f_hi`
    /// (its spectrum is flat within 3 dB up to about `0.44` of the clock).
    Prbs,
    /// A linear sine sweep from `f_lo` to `f_hi`.
    Chirp,
    /// Sines on the experiment's frequency grid in the band, Schroeder-phased for a low
    /// crest factor, scaled to peak ±A.
    Multisine,
}

impl crate::names::Named for Signal {
    const WHAT: &'static str = "signal";
    const NAMES: &'static [(Self, &'static str)] = &[
        (Signal::Prbs, "prbs"),
        (Signal::Chirp, "chirp"),
        (Signal::Multisine, "multisine"),
    ];
}

impl std::str::FromStr for Signal {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::names::parse(s)
    }
}

/// An experiment's design.
#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationSpec {
    /// The signal.
    pub signal: Signal,
    /// Length (s).
    pub duration_s: f64,
    /// Peak of the excitation, in the plant's input unit.
    pub amplitude: f64,
    /// Band `(f_lo, f_hi)` (Hz).
    pub band_hz: (f64, f64),
    /// Gain of the stabilizing loop `u = excitation - kp theta_measured` (input unit per
    /// rad); `None`: open loop.
    pub closed_loop_kp: Option<f64>,
    /// Seed of the PRBS register and of the multisine's (none: Schroeder) phases.
    pub seed: u64,
}

/// Most sines a multisine sums.
const MAX_SINES: usize = 2000;

impl ExcitationSpec {
    /// The defaults for `scenario`: 20 s, a fifth of the input limit (2 V on the SRV02's
    /// 10 V, about what Quanser's own records use; 0.2 in the input unit without a
    /// limit), the band from 0.1 Hz to three times the first clamped mode's
    /// frequency (capped at a fifth of the sample rate), open loop.
    pub fn defaults_for(scenario: &Scenario, signal: Signal) -> ExcitationSpec {
        let f1 = scenario
            .plant
            .clamped_frequencies_rad_s()
            .first()
            .copied()
            .unwrap_or(1.0)
            / std::f64::consts::TAU;
        let nyquist_fifth = 0.2 / scenario.settings.step_s;
        ExcitationSpec {
            signal,
            duration_s: 20.0,
            amplitude: limit_of(scenario).map_or(0.2, |l| 0.2 * l),
            band_hz: (0.1, (3.0 * f1).min(nyquist_fifth)),
            closed_loop_kp: None,
            seed: 1,
        }
    }

    /// The profile `u(t_k)` on the scenario's sample grid, checked against its limits.
    pub fn profile(&self, scenario: &Scenario) -> Result<(Vec<f64>, Vec<f64>), IdentifyError> {
        let bad = |field: Field, reason: String| IdentifyError::Field { field, reason };
        let dt = scenario.settings.step_s;
        if !(self.duration_s.is_finite() && self.duration_s >= 2.0 * dt) {
            return Err(bad(
                Field::Duration,
                format!("must be at least two samples, got {}", self.duration_s),
            ));
        }
        let steps = (self.duration_s / dt).round();
        if steps > MAX_STEPS {
            return Err(bad(
                Field::Duration,
                format!("{steps:e} samples exceed the limit {MAX_STEPS:e}"),
            ));
        }
        if !(self.amplitude.is_finite() && self.amplitude > 0.0) {
            return Err(bad(
                Field::Amplitude,
                format!("must be positive, got {}", self.amplitude),
            ));
        }
        if let Some(l) = limit_of(scenario)
            && self.amplitude > l
        {
            return Err(bad(
                Field::Amplitude,
                format!(
                    "{} {} exceeds the scenario's input limit {l} (the actuator's limit or [safety])",
                    self.amplitude,
                    scenario.input_unit()
                ),
            ));
        }
        let (lo, hi) = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(bad(
                Field::Band,
                format!("expected 0 < LO < HI, got {lo}..{hi}"),
            ));
        }
        if hi > 0.5 / dt {
            return Err(bad(
                Field::Band,
                format!("{hi} Hz is above the Nyquist frequency {} Hz", 0.5 / dt),
            ));
        }
        if let Some(kp) = self.closed_loop_kp
            && !(kp.is_finite() && kp >= 0.0)
        {
            return Err(bad(
                Field::ClosedLoopKp,
                format!("must be finite and not negative, got {kp}"),
            ));
        }
        let n = steps as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let a = self.amplitude;
        let u = match self.signal {
            Signal::Chirp => {
                let rate = (hi - lo) / self.duration_s;
                t.iter()
                    .map(|t| a * (std::f64::consts::TAU * (lo * t + 0.5 * rate * t * t)).sin())
                    .collect()
            }
            Signal::Prbs => prbs(&t, 2.5 * hi, self.seed, a),
            Signal::Multisine => self.multisine(&t)?,
        };
        Ok((t, u))
    }

    /// A Schroeder-phased multisine on the multiples of `1 / duration` in the band (at
    /// most `MAX_SINES` of them), scaled to the amplitude's peak; a seed other than 1
    /// adds a random phase to each line.
    fn multisine(&self, t: &[f64]) -> Result<Vec<f64>, IdentifyError> {
        let bad = |field: Field, reason: String| IdentifyError::Field { field, reason };
        let (lo, hi) = self.band_hz;
        let a = self.amplitude;
        let df = 1.0 / self.duration_s;
        let first = (lo / df).ceil().max(1.0) as usize;
        let last = (hi / df).floor() as usize;
        if last < first {
            return Err(bad(
                Field::Band,
                format!("holds no multiple of 1/duration = {df} Hz"),
            ));
        }
        let step = (last - first + 1).div_ceil(MAX_SINES);
        let lines: Vec<usize> = (first..=last).step_by(step).collect();
        let count = lines.len() as f64;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let phases: Vec<f64> = (0..lines.len())
            .map(|k| {
                let schroeder = -std::f64::consts::PI * (k * (k + 1)) as f64 / count;
                // A seed other than 1 adds a random phase to each line.
                schroeder
                    + if self.seed == 1 {
                        0.0
                    } else {
                        rng.random::<f64>() * std::f64::consts::TAU
                    }
            })
            .collect();
        let raw: Vec<f64> = t
            .iter()
            .map(|t| {
                lines
                    .iter()
                    .zip(&phases)
                    .map(|(l, p)| (std::f64::consts::TAU * *l as f64 * df * t + p).cos())
                    .sum()
            })
            .collect();
        let peak = raw
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        Ok(raw.iter().map(|v| a * v / peak).collect())
    }
}

/// The smaller of the actuator's and `[safety]`'s input limits.
pub fn limit_of(scenario: &Scenario) -> Option<f64> {
    let safety = scenario.safety.as_ref().and_then(|s| s.input_limit);
    match (scenario.input_limit, safety) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// A maximum-length sequence of ±`a` clocked at `clock_hz`: a Fibonacci LFSR whose
/// order is the smallest whose period covers the experiment, started from a state drawn
/// from `seed` (never zero).
fn prbs(t: &[f64], clock_hz: f64, seed: u64, a: f64) -> Vec<f64> {
    // Taps of maximal-length LFSRs (Xilinx XAPP 052), orders 3..=24.
    const TAPS: [(u32, u32); 22] = [
        (3, 2),
        (4, 3),
        (5, 3),
        (6, 5),
        (7, 6),
        (8, 6),
        (9, 5),
        (10, 7),
        (11, 9),
        (12, 11),
        (13, 12),
        (14, 13),
        (15, 14),
        (16, 15),
        (17, 14),
        (18, 11),
        (19, 18),
        (20, 17),
        (21, 19),
        (22, 21),
        (23, 18),
        (24, 23),
    ];
    let duration = t.last().copied().unwrap_or(0.0);
    let bits = (duration * clock_hz).ceil() as u64 + 1;
    let &(order, tap) = TAPS
        .iter()
        .find(|(o, _)| (1u64 << o) > bits)
        .unwrap_or(&TAPS[TAPS.len() - 1]);
    let mask = (1u64 << order) - 1;
    let mut state = (ChaCha8Rng::seed_from_u64(seed).random::<u64>() & mask).max(1);
    let mut out = Vec::with_capacity(t.len());
    let mut clocked = 0u64;
    let mut bit = state & 1;
    for &tk in t {
        while (tk * clock_hz) as u64 >= clocked {
            let fb = ((state >> (order - 1)) ^ (state >> (tap - 1))) & 1;
            state = ((state << 1) | fb) & mask;
            bit = state & 1;
            clocked += 1;
        }
        out.push(if bit == 1 { a } else { -a });
    }
    out
}

/// The experiment simulated on the scenario's true plant and sensors (noise,
/// quantization, delay): the log a rig would record. With `kp`, `u = e - kp y_encoder`,
/// clipped to the limits like the rig's safety layer clips.
pub fn simulate_experiment(
    scenario: &Scenario,
    t: &[f64],
    excitation: &[f64],
    kp: Option<f64>,
) -> Result<ExperimentLog, IdentifyError> {
    let sensors = scenario.sensors().ok_or_else(|| IdentifyError::Spec {
        reason: "the scenario needs [sensors]: the experiment's log records its channels"
            .to_string(),
    })?;
    let mut set = SensorSet::new(sensors, &scenario.plant);
    let encoder = set.model().position(ChannelKind::Encoder);
    if kp.is_some() && encoder.is_none() {
        return Err(IdentifyError::Field {
            field: Field::ClosedLoopKp,
            reason: "closes the loop on the encoder, which the scenario's [sensors] do not \
                     list"
                .to_string(),
        });
    }
    let mut plant = PlantStepper::new(
        scenario.plant.clone(),
        &scenario.initial_state,
        scenario.settings.divergence_bound,
    )
    .map_err(|e| IdentifyError::Model {
        reason: e.to_string(),
    })?;
    let m = set.len();
    let limit = limit_of(scenario);
    let mut y = [0.0; MAX_STATES];
    let mut log = ExperimentLog {
        t: t.to_vec(),
        u: Vec::with_capacity(t.len()),
        names: sensors.names().iter().map(|s| s.to_string()).collect(),
        channels: vec![Vec::with_capacity(t.len()); m],
    };
    for k in 0..t.len() {
        set.measure(plant.state(), &mut y[..m]);
        for (channel, value) in log.channels.iter_mut().zip(&y[..m]) {
            channel.push(*value);
        }
        let mut u = excitation[k];
        if let (Some(kp), Some(e)) = (kp, encoder) {
            u -= kp * (y[e] - scenario.initial_state[0]);
        }
        if let Some(l) = limit {
            u = u.clamp(-l, l);
        }
        log.u.push(u);
        if k + 1 < t.len() {
            // The scenario's step, as `run` and the rig emulator take it (not the
            // difference of two grid times, which rounds differently).
            plant
                .step(u, scenario.settings.step_s, t[k], t[k + 1])
                .map_err(|e| IdentifyError::Model {
                    reason: e.to_string(),
                })?;
        }
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prbs_is_balanced_and_binary() {
        let t: Vec<f64> = (0..20_000).map(|k| k as f64 * 1e-3).collect();
        let u = prbs(&t, 50.0, 3, 0.5);
        assert!(u.iter().all(|v| v.abs() == 0.5));
        let mean = u.iter().sum::<f64>() / u.len() as f64;
        // An m-sequence has one more 1 than 0 per period: the mean is near 0.
        assert!(mean.abs() < 0.05, "{mean}");
    }

    #[test]
    fn profiles_respect_the_limits_and_the_band() {
        let s = Scenario::from_toml_str(include_str!("../../../../scenarios/quanser_rfl.toml"))
            .unwrap();
        for signal in [Signal::Prbs, Signal::Chirp, Signal::Multisine] {
            let spec = ExcitationSpec::defaults_for(&s, signal);
            let (_, u) = spec.profile(&s).unwrap();
            let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(peak <= spec.amplitude * (1.0 + 1e-12), "{signal:?}");
            let too_big = ExcitationSpec {
                amplitude: 11.0,
                ..spec.clone()
            };
            let err = too_big.profile(&s).unwrap_err();
            assert!(matches!(
                err,
                IdentifyError::Field {
                    field: Field::Amplitude,
                    ..
                }
            ));
            assert!(
                err.spelled(crate::identify::Door::Cli)
                    .starts_with("--amplitude:")
            );
        }
    }
}
