//! The problem, resolved: the spec checked, its keys parsed, its conditions' scenario
//! tables built, and the map between the unit cube and the parameters' values.

use super::conditions::Resolved;
use super::error::{TuneError, spec_error};
use super::spec::{Constraint, MAX_PARAMS, Scale, TuneSpec};
use crate::metrics::Metric;
use crate::scenario::{FitKey, Scenario, lookup, set_dotted};

/// The problem, resolved: parameters, conditions' tables, objective.
pub struct Problem {
    pub(super) spec: TuneSpec,
    /// The scenario as given, for the keys' resolved values.
    scenario: Scenario,
    pub(super) keys: Vec<FitKey>,
    integer: Vec<bool>,
    conditions: Vec<(String, toml::Table)>,
    /// Per constraint, per condition: whether it applies there.
    pub(super) applies: Vec<Vec<bool>>,
}

impl Problem {
    /// The objective's unit: its metric's (`metrics::unit_of`, in the scenario's input
    /// unit), or each term's when a weighted sum mixes units. A penalty for a crossed
    /// constraint is added in the same unit (`docs/tune.md`).
    pub fn objective_unit(&self) -> String {
        let input = self.scenario.input_unit();
        let mut units: Vec<String> = self
            .spec
            .objective
            .iter()
            .map(|o| crate::metrics::unit_of(&o.metric, input).unwrap_or_else(|| "-".into()))
            .collect();
        units.dedup();
        match units.as_slice() {
            [one] => one.clone(),
            _ => format!("a weighted sum of {}", units.join(", ")),
        }
    }

    /// Check `spec` and resolve its conditions.
    pub fn new(spec: TuneSpec) -> Result<Problem, TuneError> {
        check_terms(&spec)?;
        let scenario = Scenario::from_table(spec.scenario_table.clone()).map_err(|source| {
            TuneError::Scenario {
                condition: "none".into(),
                source,
            }
        })?;
        let (keys, integer) = parse_keys(&spec)?;
        let resolved = spec.conditions.resolve(&spec.scenario_table, &scenario)?;
        let applies = spec
            .constraint
            .iter()
            .enumerate()
            .map(|(i, c)| applies(i, c, &resolved))
            .collect::<Result<_, _>>()?;
        Ok(Problem {
            spec,
            scenario,
            keys,
            integer,
            conditions: resolved.into_iter().map(|c| (c.label, c.table)).collect(),
            applies,
        })
    }

    /// The conditions' labels.
    pub fn labels(&self) -> Vec<String> {
        self.conditions.iter().map(|(l, _)| l.clone()).collect()
    }

    /// Condition `i`'s scenario at parameter values `v` (`None` if it is invalid).
    pub fn scenario_at(&self, i: usize, v: &[f64]) -> Option<Scenario> {
        let (_, base) = self.conditions.get(i)?;
        Scenario::from_table(self.table_with(base, v).ok()?).ok()
    }

    /// Number of conditions.
    pub fn n_conditions(&self) -> usize {
        self.conditions.len()
    }

    /// The spec.
    pub fn spec(&self) -> &TuneSpec {
        &self.spec
    }

    /// Parameter values at unit-cube point `u` (clamped into the cube).
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.spec
            .param
            .iter()
            .zip(u)
            .zip(&self.integer)
            .map(|((p, u), int)| {
                let u = u.clamp(0.0, 1.0);
                let [lo, hi] = p.range;
                let v = match p.scale {
                    Scale::Linear => lo + u * (hi - lo),
                    Scale::Log => lo * (hi / lo).powf(u),
                };
                if *int {
                    v.round().clamp(lo.ceil(), hi.floor())
                } else {
                    v
                }
            })
            .collect()
    }

    /// The unit-cube point of the scenario's own values (clamped into the ranges).
    pub fn start(&self) -> Result<Vec<f64>, TuneError> {
        self.keys
            .iter()
            .zip(&self.spec.param)
            .enumerate()
            .map(|(i, (k, p))| {
                let v = k
                    .start_value(&self.spec.scenario_table, &self.scenario)
                    .map_err(|e| spec_error(format!("param[{i}].key"), e.to_string()))?;
                let [lo, hi] = p.range;
                let v = v.clamp(lo, hi);
                Ok(match p.scale {
                    Scale::Linear => (v - lo) / (hi - lo),
                    Scale::Log => (v / lo).ln() / (hi / lo).ln(),
                })
            })
            .collect()
    }

    /// The scenario table with parameter values `v`.
    pub fn table_with(&self, base: &toml::Table, v: &[f64]) -> Result<toml::Table, String> {
        let mut t = base.clone();
        for ((k, v), int) in self.keys.iter().zip(v).zip(&self.integer) {
            if *int && k.index.is_none() {
                set_dotted(&mut t, &k.path, toml::Value::Integer(*v as i64))?;
            } else {
                k.write(&mut t, *v, &self.scenario)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(t)
    }

    /// The conditions' scenario tables at unit-cube point `u` (or why the parameters
    /// cannot be written into one).
    pub fn tables(&self, u: &[f64]) -> Vec<Result<toml::Table, String>> {
        let v = self.values(u);
        self.conditions
            .iter()
            .map(|(_, base)| self.table_with(base, &v))
            .collect()
    }
}

fn integer_key(path: &str) -> bool {
    matches!(path, "ampc.np" | "ampc.nc" | "controller.delay_samples")
}

/// The parameters' count, the objective's and constraints' metrics and weights.
fn check_terms(spec: &TuneSpec) -> Result<(), TuneError> {
    if spec.param.is_empty() || spec.param.len() > MAX_PARAMS {
        return Err(spec_error(
            "param",
            format!(
                "give 1 to {MAX_PARAMS} [[param]] tables, got {}",
                spec.param.len()
            ),
        ));
    }
    if spec.objective.is_empty() {
        return Err(spec_error("objective", "give at least one [[objective]]"));
    }
    for (i, o) in spec.objective.iter().enumerate() {
        if Metric::named(&o.metric).is_none() {
            return Err(spec_error(
                format!("objective[{i}].metric"),
                format!(
                    "`{}` is not a metric of metrics.json ({})",
                    o.metric,
                    Metric::keys_sorted().join(", ")
                ),
            ));
        }
        if !o.weight.is_finite() {
            return Err(spec_error(
                format!("objective[{i}].weight"),
                "must be finite",
            ));
        }
    }
    for (i, c) in spec.constraint.iter().enumerate() {
        if Metric::named(&c.metric).is_none() {
            return Err(spec_error(
                format!("constraint[{i}].metric"),
                format!("`{}` is not a metric of metrics.json", c.metric),
            ));
        }
        if c.max.is_none() && c.min.is_none() {
            return Err(spec_error(
                format!("constraint[{i}]"),
                "give max, min or both",
            ));
        }
    }
    Ok(())
}

/// The `[[param]]` keys parsed, their ranges checked, and which are integers.
fn parse_keys(spec: &TuneSpec) -> Result<(Vec<FitKey>, Vec<bool>), TuneError> {
    let mut keys = Vec::new();
    let mut integer = Vec::new();
    for (i, p) in spec.param.iter().enumerate() {
        let field = format!("param[{i}]");
        let key =
            FitKey::parse(&p.key).map_err(|e| spec_error(format!("{field}.key"), e.to_string()))?;
        let [lo, hi] = p.range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(spec_error(
                format!("{field}.range"),
                format!("expected [lo, hi] with lo < hi, got [{lo}, {hi}]"),
            ));
        }
        if p.scale == Scale::Log && lo <= 0.0 {
            return Err(spec_error(
                format!("{field}.range"),
                "a log scale needs lo > 0",
            ));
        }
        let is_int = matches!(
            lookup(&spec.scenario_table, &key.path),
            Some(toml::Value::Integer(_))
        ) || integer_key(&key.path);
        integer.push(is_int);
        keys.push(key);
    }
    Ok((keys, integer))
}

/// Constraint `i`'s conditions checked against the resolved ones' names: per condition,
/// whether it applies there (everywhere when it names none).
fn applies(i: usize, c: &Constraint, resolved: &[Resolved]) -> Result<Vec<bool>, TuneError> {
    for want in &c.conditions {
        if !resolved.iter().any(|r| r.names.contains(want)) {
            return Err(spec_error(
                format!("constraint[{i}].conditions"),
                format!(
                    "`{want}` is none of the conditions ({})",
                    resolved
                        .iter()
                        .filter_map(|r| r.names.first().cloned())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    }
    Ok(resolved
        .iter()
        .map(|r| c.conditions.is_empty() || c.conditions.iter().any(|w| r.names.contains(w)))
        .collect())
}
