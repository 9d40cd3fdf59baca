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
    StiffnessDrift {
        t_s: f64,
        duration_s: f64,
        fraction: f64,
    },
}

/// Stairs a `stiffness-drift` ramp is applied in (each a change of the true plant): at
/// 1 kHz over 10 s a stair per 10 ms, each 0.1 % of the fraction.
pub const DRIFT_STAIRS: usize = 1000;

/// What a `[[disturbance]]` table is once built.
enum Built {
    /// A torque on the hub.
    Torque(Disturbance),
    /// Changes of the true plant.
    Plant(Vec<(f64, Change)>),
}

/// One change of the true plant's coefficients, applied over those before it.
#[derive(Debug, Clone, Copy)]
enum Change {
    /// The tip mass from then on (kg).
    TipMass(f64),
    /// Every mode's stiffness, as a multiple of the scenario's.
    Stiffness(f64),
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
    let (mut torques, mut timed) = (Vec::new(), Vec::new());
    for (i, d) in specs.iter().enumerate() {
        match d.build(i, step_s, max_torque_nm)? {
            Built::Torque(d) => torques.push(d),
            Built::Plant(changes) => timed.extend(changes.into_iter().map(|(t, c)| (t, c, i))),
        }
    }
    // Stable: two changes at one time apply as written.
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Each change applies over those before it (a payload, then a drift, compose).
    let mut coefficients = plant.coefficients().clone();
    let stiffness: Vec<f64> = coefficients.modes.iter().map(|m| m.stiffness).collect();
    let mut changes = Vec::with_capacity(timed.len());
    for (t_s, change, i) in timed {
        let key = match change {
            Change::TipMass(m) => {
                coefficients.payload.mass_kg = m;
                "tip_mass_kg"
            }
            Change::Stiffness(scale) => {
                for (mode, k) in coefficients.modes.iter_mut().zip(&stiffness) {
                    mode.stiffness = k * scale;
                }
                "fraction"
            }
        };
        let plant = FlexibleLink::new(coefficients.clone())
            .map_err(|e| invalid(format!("disturbance[{i}].{key}"), e.to_string()))?;
        changes.push(PlantChange { t_s, plant });
    }
    Ok((torques, changes))
}

/// A `stiffness-drift`, checked (`field` names its keys), as its stairs.
fn drift(
    field: &dyn Fn(&str) -> String,
    t_s: f64,
    duration_s: f64,
    fraction: f64,
) -> Result<Built, ScenarioError> {
    let t_s = non_negative(&field("t_s"), t_s)?;
    let duration_s = non_negative(&field("duration_s"), duration_s)?;
    let fraction = finite(&field("fraction"), fraction)?;
    if fraction <= -1.0 {
        return Err(invalid(
            field("fraction"),
            format!("{fraction} would leave no stiffness: must be above -1"),
        ));
    }
    if !(t_s + duration_s).is_finite() {
        return Err(invalid(field("duration_s"), "the ramp's end is not finite"));
    }
    Ok(Built::Plant(drift_stairs(t_s, duration_s, fraction)))
}

/// The stairs of a stiffness ramp by `fraction` over `duration_s` from `t_s`.
fn drift_stairs(t_s: f64, duration_s: f64, fraction: f64) -> Vec<(f64, Change)> {
    (1..=DRIFT_STAIRS)
        .map(|j| {
            let share = j as f64 / DRIFT_STAIRS as f64;
            (
                t_s + duration_s * share,
                Change::Stiffness(1.0 + fraction * share),
            )
        })
        .collect()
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
                return Ok(Built::Plant(vec![(
                    non_negative(&field("t_s"), t_s)?,
                    Change::TipMass(non_negative(&field("tip_mass_kg"), tip_mass_kg)?),
                )]));
            }
            DisturbanceSpec::StiffnessDrift {
                t_s,
                duration_s,
                fraction,
            } => return drift(&field, t_s, duration_s, fraction),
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
