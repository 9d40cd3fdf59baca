//! What a rig measures: the channels of the measurement vector `y` (encoder, strain
//! gauge, tip sensor, tachometer), each a linear function of the state plus an offset,
//! then noise, quantization and a delay. [`MeasurementModel`] is the channels as an
//! estimator sees them (rows, offsets, variances); [`SensorSet`] simulates them on the
//! true plant.

mod channel;
mod observability;
mod sensor_set;

pub use channel::{CHANNEL_NAMES, ChannelConfig, ChannelKind, MAX_CHANNELS, StrainUnits};
pub use observability::{MAX_RATE_PER_SAMPLE, Unobservable, check_observable};
pub use sensor_set::SensorSet;

use crate::model::{FlexibleLink, MAX_STATES};

/// The channels of a rig, in the order of `y`, and the seed of their noise.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorConfig {
    /// The channels, in the order of the measurement vector.
    pub channels: Vec<ChannelConfig>,
    /// Seed of the simulated noise (one generator for the set, drawn channel by channel
    /// in order, one draw per noisy channel per sample).
    pub seed: u64,
}

impl SensorConfig {
    /// The sensors the `[estimator]` table described before `[sensors]` existed: a
    /// continuous encoder of noise `theta_noise_rad` and a tip sensor of noise
    /// `tip_noise_m`, one generator seeded `seed`.
    pub fn encoder_and_tip(theta_noise_rad: f64, tip_noise_m: f64, seed: u64) -> SensorConfig {
        SensorConfig {
            channels: vec![
                ChannelConfig {
                    noise: theta_noise_rad,
                    ..ChannelConfig::new(ChannelKind::Encoder)
                },
                ChannelConfig {
                    noise: tip_noise_m,
                    ..ChannelConfig::new(ChannelKind::Tip)
                },
            ],
            seed,
        }
    }

    /// The channel names, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.channels.iter().map(|c| c.kind.name()).collect()
    }

    /// Check every channel: at least one, at most [`MAX_CHANNELS`], none twice.
    pub fn validate(&self) -> Result<(), SensorError> {
        if self.channels.is_empty() || self.channels.len() > MAX_CHANNELS {
            return Err(SensorError::new(
                "channels",
                format!(
                    "needs 1 to {MAX_CHANNELS} channels, got {}",
                    self.channels.len()
                ),
            ));
        }
        for (i, c) in self.channels.iter().enumerate() {
            if self.channels[..i].iter().any(|o| o.kind == c.kind) {
                return Err(SensorError::new(
                    "channels",
                    format!("\"{}\" is listed twice", c.kind.name()),
                ));
            }
            c.validate()?;
        }
        Ok(())
    }

    /// The index of the channel of `kind`, if measured.
    pub fn position(&self, kind: ChannelKind) -> Option<usize> {
        self.channels.iter().position(|c| c.kind == kind)
    }

    /// One line for people: each channel, its resolution and noise, and the seed.
    pub fn describe(&self) -> String {
        let parts: Vec<String> = self.channels.iter().map(|c| c.describe()).collect();
        format!("{}; noise seed {}", parts.join(", "), self.seed)
    }
}

/// A sensor setting is invalid: the key (relative to `[sensors]`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid sensor setting `{key}`: {reason}")]
pub struct SensorError {
    /// The key, as `channels` or `encoder.counts_per_rev`.
    pub key: String,
    /// Why.
    pub reason: String,
}

impl SensorError {
    pub(crate) fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        SensorError {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// One channel as an estimator sees it: `y = h x + offset + noise`, quantized.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelModel {
    /// The row `h` (the first `n_states` entries are used).
    pub row: [f64; MAX_STATES],
    /// The reading at zero state.
    pub offset: f64,
    /// Standard deviation of the noise, quantization included as `Delta^2 / 12` (unit
    /// of the channel).
    pub std: f64,
    /// Quantization step (0: continuous).
    pub quantum: f64,
    /// Samples between the reading and its arrival.
    pub delay_samples: usize,
}

/// The channels of a rig on one link (the plant or the controller's model).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementModel {
    /// One per channel, in the order of `y`.
    pub channels: Vec<ChannelModel>,
    /// Which channel each is.
    pub kinds: Vec<ChannelKind>,
    /// The link's state count.
    pub n_states: usize,
}

impl MeasurementModel {
    /// The channels of `cfg` on `link`.
    pub fn new(cfg: &SensorConfig, link: &FlexibleLink) -> MeasurementModel {
        MeasurementModel {
            channels: cfg.channels.iter().map(|c| c.model_on(link)).collect(),
            kinds: cfg.channels.iter().map(|c| c.kind).collect(),
            n_states: link.n_states(),
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// Whether there is no channel.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// The index of the channel of `kind`, if measured.
    pub fn position(&self, kind: ChannelKind) -> Option<usize> {
        self.kinds.iter().position(|k| *k == kind)
    }
}
