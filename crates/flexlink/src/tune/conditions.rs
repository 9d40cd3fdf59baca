//! `[conditions]`: where a candidate is judged (built-in compare conditions, scenario
//! fragments, Monte Carlo draws of the plant), resolved into one scenario table each.

use std::collections::BTreeMap;

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::error::{TuneError, spec_error};
use crate::scenario::{Scenario, set_dotted};
use crate::studies::compare::{CONDITIONS, Entry, merge};
use crate::studies::sweep::RandomAxis;

/// Most conditions (files, built in and Monte Carlo draws together).
pub const MAX_CONDITIONS: usize = 256;

/// One condition resolved: its label, its scenario table, and the names a constraint
/// may call it by (built-in or file name, file, label).
pub(super) struct Resolved {
    pub(super) label: String,
    pub(super) table: toml::Table,
    pub(super) names: Vec<String>,
}

/// `[conditions] montecarlo`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// Plant keys and their ranges (`"0.13+-20%"` or `"0.1..0.2"`).
    pub vary: BTreeMap<String, String>,
    /// Draws.
    pub samples: usize,
    /// Seed of the draws.
    #[serde(default = "seed_one")]
    pub seed: u64,
}

fn seed_one() -> u64 {
    1
}

/// `[conditions]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Conditions {
    /// Built-in compare conditions by file name (`nominal`, `sine-disturbance`, ...).
    #[serde(default)]
    pub builtin: Vec<String>,
    /// Scenario fragments, as `compare --condition` takes them (their text).
    #[serde(skip)]
    pub file_texts: Vec<(String, String)>,
    /// Their paths as written (read by the caller, relative to TUNE.toml).
    #[serde(default)]
    pub files: Vec<String>,
    /// Monte Carlo draws of the plant.
    pub montecarlo: Option<MonteCarlo>,
    /// The spec has no `[conditions]` table (then the nominal condition alone).
    #[serde(skip)]
    pub absent: bool,
}

impl Conditions {
    pub(super) fn absent() -> Conditions {
        Conditions {
            absent: true,
            ..Conditions::default()
        }
    }

    /// Every condition's scenario table on `base` (`scenario` is `base` resolved), each
    /// checked valid, at most [`MAX_CONDITIONS`].
    pub(super) fn resolve(
        &self,
        base: &toml::Table,
        scenario: &Scenario,
    ) -> Result<Vec<Resolved>, TuneError> {
        let none_given =
            self.builtin.is_empty() && self.file_texts.is_empty() && self.montecarlo.is_none();
        if none_given && !self.absent {
            return Err(spec_error(
                "conditions",
                "no condition to judge candidates under: give builtin, files or montecarlo \
                 (or leave [conditions] out for the nominal one)",
            ));
        }
        let builtin = if none_given {
            vec!["nominal".to_string()]
        } else {
            self.builtin.clone()
        };
        let mut resolved = Vec::new();
        for name in &builtin {
            resolved.push(built_in(name, base)?);
        }
        for (file, text) in &self.file_texts {
            let entry = Entry::parse(file, text)
                .map_err(|e| spec_error("conditions.files", e.to_string()))?;
            let stem = file.trim_end_matches(".toml").to_string();
            resolved.push(fragment(base, &entry, vec![stem, file.clone()]));
        }
        if let Some(mc) = &self.montecarlo {
            resolved.extend(mc.draws(base, scenario)?);
        }
        if resolved.len() > MAX_CONDITIONS {
            return Err(spec_error(
                "conditions",
                format!("{} conditions, at most {MAX_CONDITIONS}", resolved.len()),
            ));
        }
        for r in &resolved {
            Scenario::from_table(r.table.clone()).map_err(|source| TuneError::Scenario {
                condition: r.label.clone(),
                source,
            })?;
        }
        Ok(resolved)
    }
}

/// The built-in compare condition `name` on `base`.
fn built_in(name: &str, base: &toml::Table) -> Result<Resolved, TuneError> {
    let file = format!("{}.toml", name.trim_end_matches(".toml"));
    let (_, text) = CONDITIONS.iter().find(|(f, _)| *f == file).ok_or_else(|| {
        spec_error(
            "conditions.builtin",
            format!(
                "`{name}` is not a built-in condition ({})",
                CONDITIONS
                    .iter()
                    .map(|(f, _)| f.trim_end_matches(".toml"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    let entry =
        Entry::parse(&file, text).map_err(|e| spec_error("conditions.builtin", e.to_string()))?;
    Ok(fragment(base, &entry, vec![name.to_string(), file]))
}

/// A compare entry merged onto `base`, called by `names` and its label.
fn fragment(base: &toml::Table, entry: &Entry, mut names: Vec<String>) -> Resolved {
    let mut table = base.clone();
    merge(&mut table, entry.table());
    names.push(entry.label.clone());
    Resolved {
        label: entry.label.clone(),
        table,
        names,
    }
}

impl MonteCarlo {
    /// The draws on `base`: the plant's keys drawn, the controller's model held at the
    /// nominal (`scenario`'s) — the uncertainty is the plant's.
    fn draws(&self, base: &toml::Table, scenario: &Scenario) -> Result<Vec<Resolved>, TuneError> {
        if self.samples == 0 || self.samples > MAX_CONDITIONS {
            return Err(spec_error(
                "conditions.montecarlo.samples",
                format!("must be 1 to {MAX_CONDITIONS}"),
            ));
        }
        let axes = self
            .vary
            .iter()
            .map(|(k, r)| format!("{k}={r}").parse::<RandomAxis>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| spec_error("conditions.montecarlo.vary", e))?;
        let mut frozen = base.clone();
        frozen.insert(
            "model".into(),
            toml::Value::Table(scenario.frozen_model_table(base)),
        );
        (0..self.samples)
            .map(|d| {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
                rng.set_stream(d as u64);
                let mut table = frozen.clone();
                for a in &axes {
                    set_dotted(
                        &mut table,
                        &a.key,
                        toml::Value::Float(a.at(rng.random::<f64>())),
                    )
                    .map_err(|e| spec_error("conditions.montecarlo.vary", e))?;
                }
                let label = format!("montecarlo #{d}");
                Ok(Resolved {
                    label: label.clone(),
                    table,
                    names: vec!["montecarlo".into(), label],
                })
            })
            .collect()
    }
}
