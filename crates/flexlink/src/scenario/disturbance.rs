//! The `[[disturbance]]` tables: sines, steps and band-limited noise on the torque, and
//! payload steps of the true plant.

use serde::Deserialize;

use super::error::{ScenarioError, finite, invalid, non_negative};
use crate::model::FlexibleLink;
use crate::sim::{Disturbance, PlantChange};

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum DisturbanceSpec {
    Sine {
        amplitude_nm: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_rad: f64,
    },
    Step {
        time_s: f64,
        size_nm: f64,
    },
    Noise {
        std_nm: f64,
        bandwidth_hz: f64,
        #[serde(default)]
        seed: u64,
    },
    PayloadStep {
        t_s: f64,
        tip_mass_kg: f64,
    },
}

/// What a `[[disturbance]]` table is once built.
enum Built {
    /// A torque on the hub.
    Torque(Disturbance),
    /// The plant's tip mass from `t_s` on.
    Payload {
        /// When (s).
        t_s: f64,
        /// The tip mass from then on (kg).
        tip_mass_kg: f64,
    },
}

/// The `[[disturbance]]` tables of a scenario on `plant` sampled every `step_s`: the
/// torques, and the plant's changes in time order (a stable sort: two changes at one
/// time apply as written).
pub(super) fn build_all(
    specs: &[DisturbanceSpec],
    plant: &FlexibleLink,
    step_s: f64,
    max_torque_nm: f64,
) -> Result<(Vec<Disturbance>, Vec<PlantChange>), ScenarioError> {
    let (mut torques, mut changes) = (Vec::new(), Vec::new());
    for (i, d) in specs.iter().enumerate() {
        match d.build(i, step_s, max_torque_nm)? {
            Built::Torque(d) => torques.push(d),
            Built::Payload { t_s, tip_mass_kg } => changes.push(PlantChange {
                t_s,
                plant: with_payload(plant, tip_mass_kg, i)?,
            }),
        }
    }
    changes.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok((torques, changes))
}

/// The true plant with its tip mass set to `tip_mass_kg`, for disturbance `i`.
fn with_payload(
    plant: &FlexibleLink,
    tip_mass_kg: f64,
    i: usize,
) -> Result<FlexibleLink, ScenarioError> {
    let mut c = plant.coefficients().clone();
    c.payload.mass_kg = tip_mass_kg;
    FlexibleLink::new(c)
        .map_err(|e| invalid(format!("disturbance[{i}].tip_mass_kg"), e.to_string()))
}

impl DisturbanceSpec {
    /// Disturbance `i` of a scenario sampled every `step_s`. `max_torque_nm` is the
    /// torque that in one sample turns the hub faster than the divergence bound: a
    /// disturbance of that size (its amplitude, size, or one standard deviation) could
    /// only make the run fail at its first samples, so it is refused here.
    fn build(&self, i: usize, step_s: f64, max_torque_nm: f64) -> Result<Built, ScenarioError> {
        let field = |k: &str| format!("disturbance[{i}].{k}");
        let bounded = |key: &str, v: f64| {
            if v.abs() > max_torque_nm {
                Err(invalid(
                    field(key),
                    format!(
                        "{v:e} N m would turn the hub faster than divergence_bound within one \
                         sample (at most {max_torque_nm:e} N m: divergence_bound x hub inertia \
                         / step_s): the run could only fail"
                    ),
                ))
            } else {
                Ok(v)
            }
        };
        // Above the Nyquist frequency of the sample step a sine or a noise band is only
        // aliasing (and at absurd frequencies its phase overflows).
        let nyquist_hz = 0.5 / step_s;
        let below_nyquist = |key: &str, f: f64| {
            if f > nyquist_hz {
                Err(invalid(
                    field(key),
                    format!("{f:?} Hz is above the Nyquist frequency {nyquist_hz:?} Hz of step_s"),
                ))
            } else {
                Ok(f)
            }
        };
        Ok(Built::Torque(match *self {
            DisturbanceSpec::PayloadStep { t_s, tip_mass_kg } => {
                return Ok(Built::Payload {
                    t_s: non_negative(&field("t_s"), t_s)?,
                    tip_mass_kg: non_negative(&field("tip_mass_kg"), tip_mass_kg)?,
                });
            }
            DisturbanceSpec::Sine {
                amplitude_nm,
                frequency_hz,
                phase_rad,
            } => Disturbance::Sine {
                amplitude_nm: bounded(
                    "amplitude_nm",
                    finite(&field("amplitude_nm"), amplitude_nm)?,
                )?,
                frequency_hz: below_nyquist(
                    "frequency_hz",
                    non_negative(&field("frequency_hz"), frequency_hz)?,
                )?,
                phase_rad: finite(&field("phase_rad"), phase_rad)?,
            },
            DisturbanceSpec::Step { time_s, size_nm } => Disturbance::Step {
                time_s: non_negative(&field("time_s"), time_s)?,
                size_nm: bounded("size_nm", finite(&field("size_nm"), size_nm)?)?,
            },
            DisturbanceSpec::Noise {
                std_nm,
                bandwidth_hz,
                seed,
            } => {
                if non_negative(&field("bandwidth_hz"), bandwidth_hz)? == 0.0 {
                    return Err(invalid(field("bandwidth_hz"), "must be positive"));
                }
                below_nyquist("bandwidth_hz", bandwidth_hz)?;
                Disturbance::Noise {
                    std_nm: bounded("std_nm", non_negative(&field("std_nm"), std_nm)?)?,
                    bandwidth_hz,
                    seed,
                }
            }
        }))
    }
}
