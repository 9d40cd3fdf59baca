//! One measurement channel: what it reads, in which unit, how noisy and how coarse.

use std::f64::consts::TAU;

use super::{ChannelModel, SensorError};
use crate::model::{FlexibleLink, MAX_STATES};

/// Most channels of one rig (each kind at most once).
pub const MAX_CHANNELS: usize = 4;

/// The channel names, as `[sensors] channels` spells them (fixed).
pub const CHANNEL_NAMES: [&str; MAX_CHANNELS] = ["encoder", "strain", "tip", "tachometer"];

/// What a channel measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    /// The hub angle (rad), quantized to `2 pi / counts_per_rev`.
    Encoder,
    /// A strain gauge at the link's base.
    Strain,
    /// The tip deflection `w(L)` (m).
    Tip,
    /// The hub rate (rad/s).
    Tachometer,
}

impl ChannelKind {
    /// The channel's name (`encoder`, `strain`, `tip`, `tachometer`).
    pub fn name(self) -> &'static str {
        CHANNEL_NAMES[self as usize]
    }

    /// The channel named `name`, if there is one.
    pub fn from_name(name: &str) -> Option<ChannelKind> {
        [
            ChannelKind::Encoder,
            ChannelKind::Strain,
            ChannelKind::Tip,
            ChannelKind::Tachometer,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }

    /// The name of its noise key.
    pub fn noise_key(self) -> &'static str {
        match self {
            ChannelKind::Encoder => "noise_rad",
            ChannelKind::Strain => "noise",
            ChannelKind::Tip => "noise_m",
            ChannelKind::Tachometer => "noise_rad_s",
        }
    }
}

/// How a strain channel reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrainUnits {
    /// As Quanser's FLEXGAGE is calibrated: the tip's angle seen from the hub, `w(L)/L`
    /// (rad), times `gain` (1 for a calibrated gauge).
    Rad,
    /// The bending strain at the base's surface, `(thickness / 2) sum phi_i''(0) q_i`,
    /// times `gain` (V per unit strain).
    Strain,
}

/// One channel's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelConfig {
    /// What it measures.
    pub kind: ChannelKind,
    /// Encoder resolution (counts per hub revolution); `None`: continuous.
    pub counts_per_rev: Option<u32>,
    /// Strain: the unit it reads in.
    pub units: StrainUnits,
    /// Strain: gain (V per unit strain, or 1 for a calibrated angle).
    pub gain: f64,
    /// Strain: the link's thickness (m), for `units = "strain"`.
    pub thickness_m: f64,
    /// The reading at zero deflection (strain only).
    pub offset: f64,
    /// Standard deviation of the noise, in the channel's unit (0: none).
    pub noise: f64,
    /// Samples between the reading and its arrival at the controller.
    pub delay_samples: usize,
}

/// Longest delay a channel may have (samples).
pub const MAX_DELAY_SAMPLES: usize = 1000;

impl ChannelConfig {
    /// A noiseless, undelayed channel of `kind` (a continuous encoder, a calibrated
    /// strain angle).
    pub fn new(kind: ChannelKind) -> ChannelConfig {
        ChannelConfig {
            kind,
            counts_per_rev: None,
            units: StrainUnits::Rad,
            gain: 1.0,
            thickness_m: 0.8128e-3,
            offset: 0.0,
            noise: 0.0,
            delay_samples: 0,
        }
    }

    /// The unit a reading is in: `rad`, `m`, `rad/s`; a strain gauge's `rad` (a
    /// calibrated angle) or `V` (the bridge's output, `gain` V per unit strain).
    pub fn unit(&self) -> &'static str {
        match (self.kind, self.units) {
            (ChannelKind::Encoder, _) => "rad",
            (ChannelKind::Tip, _) => "m",
            (ChannelKind::Tachometer, _) => "rad/s",
            (ChannelKind::Strain, StrainUnits::Rad) => "rad",
            (ChannelKind::Strain, StrainUnits::Strain) => "V",
        }
    }

    /// The quantization step (rad for the encoder; 0 otherwise).
    pub fn quantum(&self) -> f64 {
        match self.counts_per_rev {
            Some(n) => TAU / n as f64,
            None => 0.0,
        }
    }

    /// A few words for people.
    pub fn describe(&self) -> String {
        let mut s = self.kind.name().to_string();
        if let Some(n) = self.counts_per_rev {
            s.push_str(&format!(" ({n} counts/rev)"));
        }
        if self.kind == ChannelKind::Strain {
            s.push_str(match self.units {
                StrainUnits::Rad => " (rad, w(L)/L)",
                StrainUnits::Strain => " (bending strain)",
            });
            if self.gain != 1.0 || self.offset != 0.0 {
                s.push_str(&format!(" gain {} offset {}", self.gain, self.offset));
            }
        }
        if self.noise > 0.0 {
            s.push_str(&format!(" noise {}", self.noise));
        }
        if self.delay_samples > 0 {
            s.push_str(&format!(" delayed {} sample(s)", self.delay_samples));
        }
        s
    }

    pub(super) fn validate(&self) -> Result<(), SensorError> {
        let name = self.kind.name();
        let key = |k: &str| format!("{name}.{k}");
        if self.counts_per_rev == Some(0) {
            return Err(SensorError::new(
                key("counts_per_rev"),
                "must be at least 1 count per revolution, got 0",
            ));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(SensorError::new(
                key(self.kind.noise_key()),
                format!("must be finite and not negative, got {:?}", self.noise),
            ));
        }
        if self.kind == ChannelKind::Strain {
            if !(self.gain.is_finite() && self.gain != 0.0) {
                return Err(SensorError::new(
                    key("gain"),
                    format!("must be finite and not 0, got {:?}", self.gain),
                ));
            }
            if !self.offset.is_finite() {
                return Err(SensorError::new(key("offset"), "must be finite"));
            }
            if !(self.thickness_m.is_finite() && self.thickness_m > 0.0) {
                return Err(SensorError::new(
                    key("thickness_m"),
                    format!("must be positive and finite, got {:?}", self.thickness_m),
                ));
            }
        }
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return Err(SensorError::new(
                key("delay_samples"),
                format!(
                    "at most {MAX_DELAY_SAMPLES} samples, got {}",
                    self.delay_samples
                ),
            ));
        }
        Ok(())
    }

    /// This channel on `link`: its row, offset and noise.
    pub fn model_on(&self, link: &FlexibleLink) -> ChannelModel {
        let p = link.n_coords();
        let modes = &link.coefficients().modes;
        let mut row = [0.0; MAX_STATES];
        match self.kind {
            ChannelKind::Encoder => row[0] = 1.0,
            ChannelKind::Tachometer => row[p] = 1.0,
            ChannelKind::Tip => {
                for (i, m) in modes.iter().enumerate() {
                    row[1 + i] = m.tip_shape;
                }
            }
            ChannelKind::Strain => {
                let length = link.length_m();
                for (i, m) in modes.iter().enumerate() {
                    row[1 + i] = self.gain
                        * match self.units {
                            StrainUnits::Rad => m.tip_shape / length,
                            StrainUnits::Strain => 0.5 * self.thickness_m * m.base_curvature,
                        };
                }
            }
        }
        let quantum = self.quantum();
        let std = if quantum > 0.0 {
            (self.noise * self.noise + quantum * quantum / 12.0).sqrt()
        } else {
            self.noise
        };
        ChannelModel {
            row,
            offset: if self.kind == ChannelKind::Strain {
                self.offset
            } else {
                0.0
            },
            std,
            quantum,
            delay_samples: self.delay_samples,
        }
    }
}
