//! `[estimator] adapt`: the keys the EKF estimates while it runs, resolved against the
//! scenario once. A key's effect is measured by building the scenario at its value and
//! at one and two steps above it: the slopes of the controller's model coefficients and
//! of the channels' rows and offsets. The filter follows keys on which these depend
//! affinely (tip mass, stiffness, EI, friction, inertia, a gauge's gain and offset); a
//! key that bends them (the beam's length, a motor's resistance) is refused, and so is one
//! the channels cannot tell from the state.

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::error::{ScenarioError, invalid};
use super::estimator::EstimatorSpec;
use super::{FitKey, Scenario};
use crate::control::{AdaptedKey, INPUT_BIAS_KEY, KeyEffect, MAX_ADAPTED_KEYS};
use crate::model::{FlexibleLink, MAX_COEFFICIENT_NUMBERS};
use crate::numerics::singular_values;
use crate::sensors::{MAX_CHANNELS, MeasurementModel};

/// The `adapt` keys of `[estimator]`, as written.
#[derive(Debug, Clone, Default)]
pub(super) struct AdaptSpec {
    /// The keys.
    pub(super) adapt: Vec<String>,
    /// Random-walk standard deviation per √s, per key.
    pub(super) adapt_noise: BTreeMap<String, f64>,
    /// `[lo, hi]` per key.
    pub(super) adapt_bounds: BTreeMap<String, [f64; 2]>,
    /// Initial standard deviation per key.
    pub(super) adapt_std: BTreeMap<String, f64>,
    /// `adapt_freeze` (0: never).
    pub(super) adapt_freeze: f64,
    /// `adapt_reset_s`: when the keys' covariance returns to its start, in order.
    pub(super) adapt_reset_s: Vec<f64>,
}

/// The random walk covers the initial uncertainty in this time when no noise is given (s).
const DEFAULT_WANDER_S: f64 = 10.0;
/// Relative second difference over two steps above which a key's effect is not affine.
const AFFINE_TOLERANCE: f64 = 1e-9;
/// The most covariance resets a scenario may schedule.
pub const MAX_ADAPT_RESETS: usize = 64;
/// Relative singular value below which the at-rest test counts a direction as unseen.
const RANK_TOLERANCE: f64 = 1e-9;

impl AdaptSpec {
    /// The keys `[estimator]` adapts, as written (empty: none). A per-key table may
    /// quote a key (`"plant.tip_mass_kg" = 0.05`) or nest it (`plant.tip_mass_kg =
    /// 0.05`, TOML's dotted key, which `--set estimator.adapt_std.plant.tip_mass_kg=…`
    /// also writes): both name the same key.
    pub(super) fn of(e: &EstimatorSpec) -> Result<AdaptSpec, ScenarioError> {
        let numbers =
            |name: &str, t: &Option<toml::Table>| -> Result<BTreeMap<String, f64>, ScenarioError> {
                let mut out = BTreeMap::new();
                for (key, v) in flatten(t.as_ref()) {
                    let n = number(&v).ok_or_else(|| {
                        invalid(format!("estimator.{name}.{key}"), "must be a number")
                    })?;
                    if out.insert(key.clone(), n).is_some() {
                        return Err(twice(name, &key));
                    }
                }
                Ok(out)
            };
        let mut bounds = BTreeMap::new();
        for (key, v) in flatten(e.adapt_bounds.as_ref()) {
            let pair = v
                .as_array()
                .filter(|a| a.len() == 2)
                .and_then(|a| Some([number(&a[0])?, number(&a[1])?]));
            let pair = pair.ok_or_else(|| {
                invalid(
                    format!("estimator.adapt_bounds.{key}"),
                    "must be [lo, hi], two numbers",
                )
            })?;
            if bounds.insert(key.clone(), pair).is_some() {
                return Err(twice("adapt_bounds", &key));
            }
        }
        Ok(AdaptSpec {
            adapt_reset_s: reset_times(e.adapt_reset_s.as_deref().unwrap_or_default())?,
            adapt: e.adapt.clone().unwrap_or_default(),
            adapt_noise: numbers("adapt_noise", &e.adapt_noise)?,
            adapt_bounds: bounds,
            adapt_std: numbers("adapt_std", &e.adapt_std)?,
            adapt_freeze: match e.adapt_freeze {
                None => 0.0,
                Some(v) if v.is_finite() && v >= 0.0 => v,
                Some(v) => {
                    return Err(invalid(
                        "estimator.adapt_freeze",
                        format!("must be a non-negative number of noise deviations, got {v}"),
                    ));
                }
            },
        })
    }

    /// Whether any key is adapted.
    pub(super) fn is_empty(&self) -> bool {
        self.adapt.is_empty()
    }

    /// Resolve every key against `scenario`, built from `table`.
    pub(super) fn resolve(
        &self,
        table: &toml::Table,
        scenario: &Scenario,
    ) -> Result<Vec<AdaptedKey>, ScenarioError> {
        if self.adapt.len() > MAX_ADAPTED_KEYS {
            return Err(invalid(
                "estimator.adapt",
                format!(
                    "{} keys: the filter adapts at most {MAX_ADAPTED_KEYS}",
                    self.adapt.len()
                ),
            ));
        }
        for (i, key) in self.adapt.iter().enumerate() {
            if self.adapt[..i].contains(key) {
                return Err(invalid(
                    "estimator.adapt",
                    format!("`{key}` is listed twice"),
                ));
            }
        }
        for (table_name, keys) in [
            ("adapt_noise", self.adapt_noise.keys().collect::<Vec<_>>()),
            ("adapt_bounds", self.adapt_bounds.keys().collect()),
            ("adapt_std", self.adapt_std.keys().collect()),
        ] {
            if let Some(k) = keys.into_iter().find(|k| !self.adapt.contains(k)) {
                return Err(invalid(
                    format!("estimator.{table_name}.{k}"),
                    "names a key that `estimator.adapt` does not list",
                ));
            }
        }
        let base = without_adaptation(table);
        let keys = self
            .adapt
            .iter()
            .map(|name| self.resolve_key(name, &base, scenario))
            .collect::<Result<Vec<_>, _>>()?;
        check_distinguishable(&keys, scenario)?;
        Ok(keys)
    }

    /// The key's value in the scenario, its effect, and its default initial std.
    fn effect_of(
        &self,
        name: &str,
        base: &toml::Table,
        scenario: &Scenario,
    ) -> Result<(f64, KeyEffect, f64), ScenarioError> {
        let field = |table: &str| format!("estimator.{table}.{name}");
        if name == INPUT_BIAS_KEY {
            let mut effect = KeyEffect::none();
            effect.input = 1.0;
            return Ok((0.0, effect, 0.05 * scenario.input_limit.unwrap_or(1.0)));
        }
        let key = FitKey::parse(name).map_err(|e| invalid("estimator.adapt", e.to_string()))?;
        if let ["sensors", channel, _] = key.path.split('.').collect::<Vec<_>>()[..] {
            let read = scenario
                .sensors()
                .is_some_and(|s| s.names().contains(&channel));
            if !read {
                return Err(invalid(
                    "estimator.adapt",
                    format!("`{name}` is unobservable: the filter reads no \"{channel}\" channel"),
                ));
            }
        }
        let nominal = key
            .start_value(base, scenario)
            .map_err(|e| invalid("estimator.adapt", e.to_string()))?;
        let std = self.adapt_std.get(name).copied();
        let default_std = 0.2 * nominal.abs();
        let step = if nominal != 0.0 {
            0.1 * nominal.abs()
        } else {
            std.ok_or_else(|| {
                invalid(
                    field("adapt_std"),
                    "the scenario's value is 0, so the filter needs its initial \
                     uncertainty: give a positive standard deviation",
                )
            })?
        };
        if !step.is_normal() {
            return Err(invalid(
                "estimator.adapt",
                format!(
                    "`{name}` = {nominal:e} is too close to 0 to measure what a change of it \
                     does (a step of {step:e}): set it to 0, or to a value of its scale"
                ),
            ));
        }
        let effect = measure_effect(&key, nominal, step, base, scenario)?;
        Ok((nominal, effect, default_std))
    }

    fn resolve_key(
        &self,
        name: &str,
        base: &toml::Table,
        scenario: &Scenario,
    ) -> Result<AdaptedKey, ScenarioError> {
        let field = |table: &str| format!("estimator.{table}.{name}");
        let (nominal, effect, default_std) = self.effect_of(name, base, scenario)?;
        if effect.is_none() {
            return Err(invalid(
                "estimator.adapt",
                format!(
                    "`{name}` is unobservable: changing it changes neither the controller's \
                     model nor any channel the filter reads"
                ),
            ));
        }
        let initial_std = self.adapt_std.get(name).copied().unwrap_or(default_std);
        if !(initial_std.is_finite() && initial_std > 0.0) {
            return Err(invalid(
                field("adapt_std"),
                format!("must be a positive standard deviation, got {initial_std}"),
            ));
        }
        let noise =
            (self.adapt_noise.get(name).copied()).unwrap_or(initial_std / DEFAULT_WANDER_S.sqrt());
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(invalid(
                field("adapt_noise"),
                format!("must be a non-negative standard deviation per √s, got {noise}"),
            ));
        }
        let bounds = match self.adapt_bounds.get(name) {
            Some(&[lo, hi]) => (lo, hi),
            None if name.starts_with("plant.") || name.starts_with("actuator.") => {
                if nominal > 0.0 {
                    (0.1 * nominal, 10.0 * nominal)
                } else {
                    (0.0, f64::INFINITY)
                }
            }
            None => (f64::NEG_INFINITY, f64::INFINITY),
        };
        if bounds.0.is_nan() || bounds.1.is_nan() || bounds.0 >= bounds.1 {
            return Err(invalid(
                field("adapt_bounds"),
                format!("must be [lo, hi] with lo < hi, got {bounds:?}"),
            ));
        }
        if !(bounds.0..=bounds.1).contains(&nominal) {
            return Err(invalid(
                field("adapt_bounds"),
                format!(
                    "{bounds:?} does not hold the scenario's value {nominal}, where the \
                     estimate starts"
                ),
            ));
        }
        let unit = if name == INPUT_BIAS_KEY {
            scenario.input_unit()
        } else {
            super::unit_of_key(name).unwrap_or("")
        };
        Ok(AdaptedKey {
            name: name.to_string(),
            unit,
            nominal,
            initial: nominal,
            initial_std,
            noise_per_sqrt_s: noise,
            bounds,
            effect,
            freeze_below: self.adapt_freeze,
        })
    }
}

/// Every leaf of a per-key table under its dotted path (nested tables joined by dots).
fn flatten(table: Option<&toml::Table>) -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    if let Some(t) = table {
        walk("", t, &mut out);
    }
    out
}

fn twice(table: &str, key: &str) -> ScenarioError {
    invalid(
        format!("estimator.{table}.{key}"),
        "is given twice (quoted and as a dotted key): keep one",
    )
}

/// `adapt_reset_s`: at most [`MAX_ADAPT_RESETS`] finite, non-negative times, increasing.
fn reset_times(times: &[f64]) -> Result<Vec<f64>, ScenarioError> {
    const FIELD: &str = "estimator.adapt_reset_s";
    if times.len() > MAX_ADAPT_RESETS {
        return Err(invalid(
            FIELD,
            format!("{} times: at most {MAX_ADAPT_RESETS}", times.len()),
        ));
    }
    for (i, t) in times.iter().enumerate() {
        if !(t.is_finite() && *t >= 0.0) {
            return Err(invalid(
                FIELD,
                format!("time {i} must be a finite number of seconds >= 0, got {t}"),
            ));
        }
        if i > 0 && *t <= times[i - 1] {
            return Err(invalid(
                FIELD,
                format!("times must increase: {t} s follows {} s", times[i - 1]),
            ));
        }
    }
    Ok(times.to_vec())
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `table` without the adaptation keys, so that a perturbed build does not recurse.
fn without_adaptation(table: &toml::Table) -> toml::Table {
    let mut t = table.clone();
    if let Some(toml::Value::Table(e)) = t.get_mut("estimator") {
        for k in [
            "adapt",
            "adapt_noise",
            "adapt_bounds",
            "adapt_std",
            "adapt_freeze",
            "adapt_reset_s",
        ] {
            e.remove(k);
        }
    }
    t
}

/// What the filter models, as numbers: the controller model's coefficients, then each
/// channel's row and offset.
struct Seen {
    numbers: [f64; MAX_COEFFICIENT_NUMBERS],
    len: usize,
    channels: MeasurementModel,
}

fn seen_at(
    key: &FitKey,
    value: f64,
    base: &toml::Table,
    scenario: &Scenario,
) -> Result<Seen, ScenarioError> {
    let mut t = base.clone();
    key.write(&mut t, value, scenario)
        .map_err(|e| invalid("estimator.adapt", e.to_string()))?;
    let s = Scenario::validate_only(t).map_err(|e| {
        invalid(
            "estimator.adapt",
            format!(
                "`{}` at {value:e} does not make a valid scenario: {e}",
                key.name
            ),
        )
    })?;
    let mut numbers = [0.0; MAX_COEFFICIENT_NUMBERS];
    let len = s.model.numbers(&mut numbers);
    let sensors = s
        .sensors()
        .ok_or_else(|| invalid("estimator", "has no channels"))?;
    Ok(Seen {
        numbers,
        len,
        channels: MeasurementModel::new(sensors, &s.model),
    })
}

/// The slopes of what the filter models in `key`, from its value and one and two
/// `step`s above; refused if they bend.
fn measure_effect(
    key: &FitKey,
    nominal: f64,
    step: f64,
    base: &toml::Table,
    scenario: &Scenario,
) -> Result<KeyEffect, ScenarioError> {
    let at = |k: f64| seen_at(key, nominal + k * step, base, scenario);
    let (s0, s1, s2) = (at(0.0)?, at(1.0)?, at(2.0)?);
    let mut effect = KeyEffect::none();
    let mut worst: f64 = 0.0;
    let mut bend = |a: f64, b: f64, c: f64| {
        let scale = a.abs().max(b.abs()).max(c.abs());
        if scale > 0.0 {
            worst = worst.max((c - 2.0 * b + a).abs() / scale);
        }
        (b - a) / step
    };
    for i in 0..s0.len {
        effect.coefficients[i] = bend(s0.numbers[i], s1.numbers[i], s2.numbers[i]);
    }
    let n = scenario.model.n_states();
    for c in 0..s0.channels.len().min(MAX_CHANNELS) {
        let (c0, c1, c2) = (
            &s0.channels.channels[c],
            &s1.channels.channels[c],
            &s2.channels.channels[c],
        );
        for j in 0..n {
            effect.rows[c][j] = bend(c0.row[j], c1.row[j], c2.row[j]);
        }
        effect.offsets[c] = bend(c0.offset, c1.offset, c2.offset);
    }
    let finite = effect
        .coefficients
        .iter()
        .chain(effect.rows.iter().flatten())
        .chain(&effect.offsets)
        .all(|v| v.is_finite());
    if !finite || !worst.is_finite() {
        return Err(invalid(
            "estimator.adapt",
            format!(
                "`{}`: what a change of it does is not finite at {nominal:e}",
                key.name
            ),
        ));
    }
    if worst > AFFINE_TOLERANCE {
        return Err(invalid(
            "estimator.adapt",
            format!(
                "`{}` moves the controller's model or its channels nonlinearly (over two \
                 steps of {step:e} their slope bends by {:.2e} of their size): the filter \
                 follows keys on which they depend affinely — plant.tip_mass_kg, \
                 plant.beam.ei, plant.stiffness, frictions, inertias, a channel's gain or \
                 offset, disturbance.input_bias",
                key.name, worst
            ),
        ));
    }
    Ok(effect)
}

/// Refuse keys the channels cannot tell from the state at rest: the augmented
/// linearization `[[A, B input_k], [H, offset_k]]` (the PBH test at the eigenvalue 0,
/// where a constant key lives) must have full column rank. Keys that change only the
/// model are seen only in motion and are not judged here.
fn check_distinguishable(keys: &[AdaptedKey], scenario: &Scenario) -> Result<(), ScenarioError> {
    let model: &FlexibleLink = &scenario.model;
    let Some(sensors) = scenario.sensors() else {
        return Ok(());
    };
    let channels = MeasurementModel::new(sensors, model);
    let n = model.n_states();
    let (mut a, mut b) = ([0.0; 144], [0.0; 12]);
    if model.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b).is_err() {
        return Ok(());
    }
    let ny = channels.len();
    let mut columns: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            let mut col: Vec<f64> = (0..n).map(|i| a[i * n + j]).collect();
            col.extend(channels.channels.iter().map(|ch| ch.row[j]));
            col
        })
        .collect();
    for key in keys.iter().filter(|k| !k.effect.moves_model()) {
        let e = &key.effect;
        let mut col: Vec<f64> = (0..n).map(|i| b[i] * e.input).collect();
        col.extend((0..ny).map(|c| e.offsets[c]));
        columns.push(col);
        if !full_column_rank(&columns) {
            return Err(invalid(
                "estimator.adapt",
                format!(
                    "`{}` is unobservable with these channels: at rest it looks exactly like \
                     a change of the state (or of a key listed before it), e.g. an \
                     encoder's offset like the hub angle; drop it or add a channel that \
                     tells them apart",
                    key.name
                ),
            ));
        }
    }
    Ok(())
}

fn full_column_rank(columns: &[Vec<f64>]) -> bool {
    let rows = columns[0].len();
    let m = DMatrix::from_fn(rows, columns.len(), |i, j| {
        let norm = columns[j].iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            columns[j][i] / norm
        } else {
            0.0
        }
    });
    match singular_values(&m) {
        Some(s) => {
            let max = s.iter().copied().fold(0.0, f64::max);
            rows >= columns.len() && s.iter().all(|v| *v > RANK_TOLERANCE * max)
        }
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rank_test_tells_a_repeated_direction_from_a_new_one() {
        let a = vec![1.0, 0.0, 2.0];
        let b = vec![0.0, 1.0, 0.0];
        assert!(full_column_rank(&[a.clone(), b.clone()]));
        // A scaled copy (an offset that reads like the angle) is no new direction.
        assert!(!full_column_rank(&[a.clone(), b, vec![-3.0, 0.0, -6.0]]));
        assert!(!full_column_rank(&[a.clone(), vec![0.0; 3]]));
        // More keys than rows can never all be told apart.
        assert!(!full_column_rank(&[vec![1.0], vec![2.0]]));
    }
}
