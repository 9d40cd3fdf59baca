//! Which key a refusal is about, when the check that refused names something the user did
//! not write: the observability test names `sensors.channels`, a preset's derived
//! inertia names `plant.rigid_inertia`, the AMPC's sampling names `ampc`. Such a refusal
//! is often the work of one number far out of scale (`actuator.resistance_ohm = 1e-300`);
//! the key is found by taming each number the scenario sets — its magnitude brought to 1,
//! its sign kept — and validating again: the key whose taming makes the scenario valid is
//! the one named. Only a refusal pays for this (one validation per number, at most; a
//! validation takes well under a millisecond for the shipped scenarios).

use super::{Scenario, ScenarioError};

/// `error` of validating `table`, renamed to the key it is about when that can be found
/// (the most extreme in magnitude first); otherwise `error` as it was.
pub(super) fn attribute(table: &toml::Table, error: ScenarioError) -> ScenarioError {
    let ScenarioError::Invalid { field, reason } = &error else {
        return error;
    };
    let mut numbers = Vec::new();
    numbers_in(table, "", &mut numbers);
    // A field the user wrote may still be refused for another's number (`ism.f` for a
    // hub inertia of 1e300): it is named unless its own taming is what makes the
    // scenario valid, or no other number's is.
    let (own, mut others): (Vec<Number>, Vec<Number>) = numbers
        .into_iter()
        .partition(|n| n.path == *field || n.name() == *field);
    let valid_tamed = |n: &Number| {
        let mut tamed = table.clone();
        n.set(&mut tamed, n.value.signum()) && Scenario::validate_table(tamed).is_ok()
    };
    if own.iter().any(valid_tamed) {
        return error;
    }
    others.sort_by(|a, b| extremity(b.value).total_cmp(&extremity(a.value)));
    for n in others.iter().filter(|n| extremity(n.value) > 0.0) {
        if valid_tamed(n) {
            return ScenarioError::Invalid {
                field: n.name(),
                reason: format!(
                    "{:e} is out of this scenario's scale: with it, `{field}`: {reason}",
                    n.value
                ),
            };
        }
    }
    error
}

/// How far a number's order of magnitude is from 1.
fn extremity(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        0.0
    } else {
        v.abs().log10().abs()
    }
}

/// A float the scenario sets: its dotted path, and its place in an array if it is in one.
struct Number {
    path: String,
    index: Option<usize>,
    value: f64,
}

impl Number {
    /// As a refusal names it: `initial_state[0]` for an entry of an array.
    fn name(&self) -> String {
        match self.index {
            Some(i) => format!("{}[{i}]", self.path),
            None => self.path.clone(),
        }
    }

    /// Set this number to `v` in `table`; false if the table no longer has it.
    fn set(&self, table: &mut toml::Table, v: f64) -> bool {
        let mut parts = self.path.split('.').peekable();
        let mut here = table;
        while let Some(part) = parts.next() {
            let Some(value) = here.get_mut(part) else {
                return false;
            };
            if parts.peek().is_some() {
                match value.as_table_mut() {
                    Some(t) => here = t,
                    None => return false,
                }
                continue;
            }
            let slot = match (self.index, value) {
                (None, slot) => slot,
                (Some(i), toml::Value::Array(items)) => match items.get_mut(i) {
                    Some(slot) => slot,
                    None => return false,
                },
                (Some(_), _) => return false,
            };
            *slot = toml::Value::Float(v);
            return true;
        }
        false
    }
}

/// Every float of `table` (tables of tables followed; arrays of floats by entry; the
/// arrays of tables, `[[disturbance]]`, by their index in the path's last part).
fn numbers_in(table: &toml::Table, prefix: &str, out: &mut Vec<Number>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Float(v) => out.push(Number {
                path,
                index: None,
                value: *v,
            }),
            toml::Value::Table(t) => numbers_in(t, &path, out),
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::Value::Float(v) = item {
                        out.push(Number {
                            path: path.clone(),
                            index: Some(i),
                            value: *v,
                        });
                    }
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(text: &str) -> (String, String) {
        match Scenario::from_toml_str(text) {
            Err(ScenarioError::Invalid { field, reason }) => (field, reason),
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    const RIG: &str = "step_s = 0.002\n[plant]\npreset = \"quanser-rfl\"\n\
        [actuator]\nkind = \"dc-motor\"\n[sensors]\nchannels = [\"encoder\", \"strain\"]\n\
        [sensors.strain]\nnoise = 2e-4\n[estimator]\nkind = \"ekf\"\n";

    #[test]
    fn an_extreme_key_is_named_instead_of_the_check_that_refused() {
        // Without the key named, this reads "sensors.channels": the observability test.
        for (key, value) in [
            ("resistance_ohm", "1e-12"),
            ("gear_ratio", "1e15"),
            ("resistance_ohm", "1e-300"),
        ] {
            let text = RIG.replace(
                "kind = \"dc-motor\"\n",
                &format!("kind = \"dc-motor\"\n{key} = {value}\n"),
            );
            let (field, reason) = refusal(&text);
            assert_eq!(field, format!("actuator.{key}"), "{reason}");
            assert!(reason.contains("sensors.channels"), "{reason}");
        }
    }

    #[test]
    fn a_refusal_of_a_written_key_is_left_as_it_is() {
        let (field, _) = refusal("step_s = 0.5\n");
        assert_eq!(field, "step_s");
    }

    #[test]
    fn a_refusal_no_single_number_explains_is_left_as_it_is() {
        // No encoder: a missing channel, not a number out of scale.
        let text = RIG.replace("[\"encoder\", \"strain\"]", "[\"strain\"]");
        let (field, reason) = refusal(&text);
        assert_eq!(field, "sensors.channels", "{reason}");
        assert!(reason.contains("add \"encoder\""), "{reason}");
    }
}
