//! The rig's sensors simulated on the true plant: each sample, every channel reads its
//! linear function of the state, adds its noise, is quantized, and arrives
//! `delay_samples` later (until then the channel repeats its first reading, the value
//! the rig read at rest before the run).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{ChannelKind, MAX_CHANNELS, MeasurementModel, SensorConfig};
use crate::model::FlexibleLink;

/// Simulated sensors: noise generator and delay lines, allocated once.
#[derive(Debug, Clone)]
pub struct SensorSet {
    model: MeasurementModel,
    noise: [f64; MAX_CHANNELS],
    rng: ChaCha8Rng,
    /// Per channel, the last `delay + 1` readings (a ring).
    history: Vec<Vec<f64>>,
    /// Samples read so far.
    count: usize,
}

impl SensorSet {
    /// The sensors of `cfg` on the true `plant`.
    pub fn new(cfg: &SensorConfig, plant: &FlexibleLink) -> SensorSet {
        let mut noise = [0.0; MAX_CHANNELS];
        for (n, c) in noise.iter_mut().zip(&cfg.channels) {
            *n = c.noise;
        }
        SensorSet {
            model: MeasurementModel::new(cfg, plant),
            noise,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            history: cfg
                .channels
                .iter()
                .map(|c| vec![0.0; c.delay_samples + 1])
                .collect(),
            count: 0,
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.model.len()
    }

    /// Whether there is no channel.
    pub fn is_empty(&self) -> bool {
        self.model.is_empty()
    }

    /// The channels as seen on the plant.
    pub fn model(&self) -> &MeasurementModel {
        &self.model
    }

    /// Read the plant's state `x`: `y[..len()]` is what arrives at the controller now.
    pub fn measure(&mut self, x: &[f64], y: &mut [f64]) {
        let n = self.model.n_states;
        for (i, ch) in self.model.channels.iter().enumerate() {
            // Exactly the value itself for the angle and the rate (a single 1 in the row).
            let clean = match self.model.kinds[i] {
                ChannelKind::Encoder => x[0],
                ChannelKind::Tachometer => x[n / 2],
                _ => ch.offset + dot(&ch.row[1..n / 2], &x[1..n / 2]),
            };
            let mut v = clean;
            if self.noise[i] > 0.0 {
                let e: f64 = StandardNormal.sample(&mut self.rng);
                v += self.noise[i] * e;
            }
            if ch.quantum > 0.0 {
                v = ch.quantum * (v / ch.quantum).round();
            }
            let ring = &mut self.history[i];
            let len = ring.len();
            if self.count == 0 {
                ring.fill(v);
            }
            ring[self.count % len] = v;
            // The reading `delay` samples ago; the ring holds delay + 1 of them.
            y[i] = ring[(self.count + 1) % len];
        }
        self.count += 1;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}
