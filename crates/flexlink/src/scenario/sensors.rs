//! The `[sensors]` table: what the rig measures, in the order of `y`.

use serde::Deserialize;

use super::error::{ScenarioError, invalid};
use crate::sensors::{CHANNEL_NAMES, ChannelConfig, ChannelKind, SensorConfig, StrainUnits};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SensorsSpec {
    channels: Vec<String>,
    #[serde(default)]
    seed: u64,
    encoder: Option<EncoderSpec>,
    strain: Option<StrainSpec>,
    tip: Option<TipSpec>,
    tachometer: Option<TachometerSpec>,
}

fn default_counts() -> u32 {
    4096
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct EncoderSpec {
    #[serde(default = "default_counts")]
    counts_per_rev: u32,
    #[serde(default)]
    noise_rad: f64,
    #[serde(default)]
    delay_samples: usize,
}

#[derive(Debug, Clone, Copy, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
enum UnitsSpec {
    #[default]
    Rad,
    Strain,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StrainSpec {
    #[serde(default)]
    units: UnitsSpec,
    gain: Option<f64>,
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    noise: f64,
    thickness_m: Option<f64>,
    #[serde(default)]
    delay_samples: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TipSpec {
    #[serde(default)]
    noise_m: f64,
    #[serde(default)]
    delay_samples: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TachometerSpec {
    #[serde(default)]
    noise_rad_s: f64,
    #[serde(default)]
    delay_samples: usize,
}

impl SensorsSpec {
    /// The channels, validated; errors name `sensors.<key>`.
    pub(super) fn build(&self) -> Result<SensorConfig, ScenarioError> {
        let mut channels = Vec::new();
        for (i, name) in self.channels.iter().enumerate() {
            let kind = ChannelKind::from_name(name).ok_or_else(|| {
                invalid(
                    format!("sensors.channels[{i}]"),
                    format!(
                        "unknown channel {name:?}: expected one of {}",
                        CHANNEL_NAMES.map(|n| format!("\"{n}\"")).join(", ")
                    ),
                )
            })?;
            channels.push(self.channel(kind));
        }
        for (kind, given) in [
            (ChannelKind::Encoder, self.encoder.is_some()),
            (ChannelKind::Strain, self.strain.is_some()),
            (ChannelKind::Tip, self.tip.is_some()),
            (ChannelKind::Tachometer, self.tachometer.is_some()),
        ] {
            if given && !channels.iter().any(|c| c.kind == kind) {
                return Err(invalid(
                    format!("sensors.{}", kind.name()),
                    format!(
                        "describes a channel that `sensors.channels` does not list: add \"{}\" \
                         there, or remove the table",
                        kind.name()
                    ),
                ));
            }
        }
        let cfg = SensorConfig {
            channels,
            seed: self.seed,
        };
        cfg.validate()
            .map_err(|e| invalid(format!("sensors.{}", e.key), e.reason))?;
        Ok(cfg)
    }

    fn channel(&self, kind: ChannelKind) -> ChannelConfig {
        let base = ChannelConfig::new(kind);
        match kind {
            ChannelKind::Encoder => {
                let e = self.encoder.clone().unwrap_or(EncoderSpec {
                    counts_per_rev: default_counts(),
                    noise_rad: 0.0,
                    delay_samples: 0,
                });
                ChannelConfig {
                    counts_per_rev: Some(e.counts_per_rev),
                    noise: e.noise_rad,
                    delay_samples: e.delay_samples,
                    ..base
                }
            }
            ChannelKind::Strain => match &self.strain {
                None => base,
                Some(s) => ChannelConfig {
                    units: match s.units {
                        UnitsSpec::Rad => StrainUnits::Rad,
                        UnitsSpec::Strain => StrainUnits::Strain,
                    },
                    gain: s.gain.unwrap_or(1.0),
                    offset: s.offset,
                    noise: s.noise,
                    thickness_m: s.thickness_m.unwrap_or(base.thickness_m),
                    delay_samples: s.delay_samples,
                    ..base
                },
            },
            ChannelKind::Tip => match &self.tip {
                None => base,
                Some(t) => ChannelConfig {
                    noise: t.noise_m,
                    delay_samples: t.delay_samples,
                    ..base
                },
            },
            ChannelKind::Tachometer => match &self.tachometer {
                None => base,
                Some(t) => ChannelConfig {
                    noise: t.noise_rad_s,
                    delay_samples: t.delay_samples,
                    ..base
                },
            },
        }
    }
}
