//! The parameters of a fit, named by the scenario's own dotted keys (`plant.stiffness`,
//! `plant.beam.ei`, `sensors.strain.gain`, `actuator.resistance_ohm`), with an index into
//! an array key (`plant.stiffness[1]`): where each one's starting value comes from, and
//! how an estimate is written back into the scenario's TOML.

use thiserror::Error;

use super::{Scenario, set_dotted};
use crate::model::{BeamParameters, COEFFICIENTS, DcMotor};
use crate::sensors::ChannelKind;

/// Most parameters one fit may take: the Jacobian has a column per parameter and per
/// estimated initial state, and a fit of more than this is a model, not an estimate.
pub const MAX_FIT_KEYS: usize = 32;

/// Why a key cannot be fitted or tuned: it does not parse, names nothing numeric, or its
/// value cannot be written back.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("fit `{key}`: {reason}")]
pub struct KeyError {
    /// The key as written.
    pub key: String,
    /// Why.
    pub reason: String,
}

/// One fitted parameter: a dotted key, and an index when the key is an array.
#[derive(Debug, Clone, PartialEq)]
pub struct FitKey {
    /// The key as written (`plant.stiffness[1]`).
    pub name: String,
    /// The dotted path without the index (`plant.stiffness`).
    pub path: String,
    /// The array index, if any.
    pub index: Option<usize>,
}

impl FitKey {
    /// Parse `path` or `path[i]`.
    pub fn parse(text: &str) -> Result<FitKey, KeyError> {
        let text = text.trim();
        let bad = |reason: &str| KeyError {
            key: text.to_string(),
            reason: reason.to_string(),
        };
        let (path, index) = match text.strip_suffix(']') {
            Some(head) => {
                let (path, i) = head
                    .split_once('[')
                    .ok_or_else(|| bad("expected KEY or KEY[INDEX]"))?;
                let i: usize = i
                    .parse()
                    .map_err(|_| bad("the index must be a non-negative integer"))?;
                (path, Some(i))
            }
            None => (text, None),
        };
        if path.is_empty() || path.split('.').any(str::is_empty) || !path.contains('.') {
            return Err(bad(
                "expected a dotted scenario key such as plant.stiffness or sensors.strain.gain",
            ));
        }
        Ok(FitKey {
            name: text.to_string(),
            path: path.to_string(),
            index,
        })
    }

    /// The value the scenario gives this key: written in its TOML, or else the default
    /// the scenario resolved it to (a preset's coefficient, the beam's preset value, the
    /// motor's SRV02 default, a channel's gain 1 and offset 0, the super-twisting
    /// gains' defaults).
    pub fn start_value(&self, table: &toml::Table, scenario: &Scenario) -> Result<f64, KeyError> {
        let bad = |reason: String| KeyError {
            key: self.name.clone(),
            reason,
        };
        if let Some(v) = lookup(table, &self.path) {
            let v = match (v, self.index) {
                (toml::Value::Array(a), Some(i)) => a.get(i).ok_or_else(|| {
                    bad(format!("the array has {} entries, no index {i}", a.len()))
                })?,
                (toml::Value::Array(_), None) => {
                    return Err(bad("is an array: name one entry, e.g. KEY[0]".to_string()));
                }
                (v, _) => v,
            };
            return match v {
                toml::Value::Float(f) => Ok(*f),
                toml::Value::Integer(i) => Ok(*i as f64),
                other => Err(bad(format!(
                    "is not a number (it is the {} {other})",
                    other.type_str()
                ))),
            };
        }
        self.resolved_default(table, scenario).ok_or_else(|| {
            bad(
                "is not in the scenario and flexlink knows no default for it: write its \
                 starting value into the scenario"
                    .to_string(),
            )
        })
    }

    fn resolved_default(&self, table: &toml::Table, scenario: &Scenario) -> Option<f64> {
        let parts: Vec<&str> = self.path.split('.').collect();
        let mode = self.index.unwrap_or(0);
        match parts.as_slice() {
            ["plant", key] => {
                let info = COEFFICIENTS.iter().find(|c| c.key == *key)?;
                if !info.per_mode && self.index.is_some() {
                    return None;
                }
                scenario.plant.coefficients().value(info.coefficient, mode)
            }
            ["plant", "beam", key] => {
                let preset = lookup(table, "plant.preset").and_then(|v| v.as_str());
                let b = match preset {
                    Some("quanser-rfl") => BeamParameters::quanser_rfl(),
                    Some("quanser-2dsfl-stage1") => BeamParameters::quanser_2dsfl_stage1(),
                    Some("beam") => BeamParameters::default(),
                    _ => return None,
                };
                Some(match *key {
                    "rho_a" => b.rho_a,
                    "length_m" => b.length_m,
                    "ei" => b.ei,
                    "rho_i" => b.rho_i,
                    "hub_inertia" => b.hub_inertia,
                    _ => return None,
                })
            }
            ["actuator", key] => {
                let m: DcMotor = scenario.motor?;
                Some(match *key {
                    "resistance_ohm" => m.resistance_ohm,
                    "torque_constant_nm_per_a" => m.torque_constant_nm_per_a,
                    "back_emf_v_s_per_rad" => m.back_emf_v_s_per_rad,
                    "gear_ratio" => m.gear_ratio,
                    "gear_efficiency" => m.gear_efficiency,
                    "motor_efficiency" => m.motor_efficiency,
                    "rotor_inertia_kg_m2" => m.rotor_inertia_kg_m2,
                    "dead_zone_v" => m.dead_zone_v,
                    _ => return None,
                })
            }
            ["ism", key] => match scenario.ism.as_ref()?.law {
                crate::control::IsmLaw::SuperTwisting { alpha, lambda, .. } => match *key {
                    "alpha" => Some(alpha),
                    "lambda" => Some(lambda),
                    _ => None,
                },
                _ => None,
            },
            ["sensors", channel, key] => {
                let kind = ChannelKind::from_name(channel)?;
                let sensors = scenario.sensors()?;
                let c = sensors.channels.iter().find(|c| c.kind == kind)?;
                Some(match *key {
                    "gain" => c.gain,
                    "offset" => c.offset,
                    "thickness_m" => c.thickness_m,
                    _ => return None,
                })
            }
            _ => None,
        }
    }

    /// Write `value` at this key into `table` (an array entry is set in place; an array
    /// key not yet in the table is first filled with the scenario's resolved values).
    pub fn write(
        &self,
        table: &mut toml::Table,
        value: f64,
        scenario: &Scenario,
    ) -> Result<(), KeyError> {
        let bad = |reason: String| KeyError {
            key: self.name.clone(),
            reason,
        };
        let v = match self.index {
            None => toml::Value::Float(value),
            Some(i) => {
                let mut array = match lookup(table, &self.path) {
                    Some(toml::Value::Array(a)) => a.clone(),
                    Some(toml::Value::Float(f)) => vec![toml::Value::Float(*f); i + 1],
                    _ => {
                        let n = scenario.plant.n_modes();
                        (0..n.max(i + 1))
                            .map(|mode| {
                                let key = FitKey {
                                    index: Some(mode),
                                    ..self.clone()
                                };
                                key.resolved_default(table, scenario)
                                    .map(toml::Value::Float)
                                    .ok_or_else(|| {
                                        bad("has no resolved value to extend".to_string())
                                    })
                            })
                            .collect::<Result<_, _>>()?
                    }
                };
                if i >= array.len() {
                    return Err(bad(format!(
                        "the array has {} entries, no index {i}",
                        array.len()
                    )));
                }
                array[i] = toml::Value::Float(value);
                toml::Value::Array(array)
            }
        };
        set_dotted(table, &self.path, v).map_err(bad)
    }
}

/// The value at a dotted path of a TOML table, if every part exists.
pub fn lookup<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut here = table.get(parts.next()?)?;
    for part in parts {
        here = here.as_table()?.get(part)?;
    }
    Some(here)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_with_and_without_an_index() {
        let k = FitKey::parse("plant.stiffness[1]").unwrap();
        assert_eq!((k.path.as_str(), k.index), ("plant.stiffness", Some(1)));
        let k = FitKey::parse("plant.rigid_inertia").unwrap();
        assert_eq!(k.index, None);
        for bad in [
            "",
            "plant",
            "plant..x",
            "plant.x[a]",
            "plant.x[-1]",
            "plant.x1]",
        ] {
            assert!(FitKey::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn start_values_come_from_the_table_or_the_resolved_scenario() {
        let text = "[plant]\nrigid_inertia = 0.2\npreset = \"paper\"\n";
        let table: toml::Table = toml::from_str(text).unwrap();
        let s = Scenario::from_toml_str(text).unwrap();
        let v = |k: &str| FitKey::parse(k).unwrap().start_value(&table, &s);
        assert_eq!(v("plant.rigid_inertia").unwrap(), 0.2);
        assert_eq!(v("plant.stiffness").unwrap(), 22.94);
        assert_eq!(v("plant.stiffness[0]").unwrap(), 22.94);
        assert!(
            v("plant.preset")
                .unwrap_err()
                .to_string()
                .contains("not a number")
        );
        assert!(v("plant.beam.ei").is_err(), "the paper preset has no beam");
        assert!(v("actuator.resistance_ohm").is_err(), "a torque actuator");
        // The super-twisting gains resolve to their defaults, as the scenario uses them.
        let text = "[ism]\nkind = \"super-twisting\"\n";
        let (table, s) = (
            toml::from_str(text).unwrap(),
            Scenario::from_toml_str(text).unwrap(),
        );
        let v = |k: &str| FitKey::parse(k).unwrap().start_value(&table, &s);
        assert_eq!(v("ism.alpha").unwrap(), 5.0);
        assert_eq!(v("ism.lambda").unwrap(), 2.0);
        assert!(v("ism.form").is_err());
    }

    #[test]
    fn writing_an_indexed_key_fills_the_array_from_the_scenario() {
        let text = "[plant]\npreset = \"beam\"\nbeam = { modes = 2 }\n";
        let mut table: toml::Table = toml::from_str(text).unwrap();
        let s = Scenario::from_toml_str(text).unwrap();
        let k = FitKey::parse("plant.stiffness[1]").unwrap();
        k.write(&mut table, 123.0, &s).unwrap();
        let edited = Scenario::from_table(table).unwrap();
        let c = edited.plant.coefficients();
        assert_eq!(c.modes[1].stiffness, 123.0);
        assert_eq!(
            c.modes[0].stiffness,
            s.plant.coefficients().modes[0].stiffness
        );
    }
}
