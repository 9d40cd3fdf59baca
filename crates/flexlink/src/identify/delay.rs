//! An integer input delay, profiled rather than fitted: the other keys fitted at every
//! delay, the cheapest kept.

use super::error::IdentifyError;
use super::fit::identify_continuous;
use super::log::ExperimentLog;
use super::result::Identification;
use super::spec::{DELAY_KEY, IdentifySpec, MAX_FIT_DELAY};
use crate::scenario::set_dotted;

/// Fit `spec.fit` to `log`: the grey-box output-error fit. The scenario's `[controller]
/// delay_samples` delays the logged commands on their way to the plant; an integer
/// input delay ([`DELAY_KEY`]) among the keys is profiled: the other keys are fitted at
/// every delay from 0 to [`MAX_FIT_DELAY`] samples and the delay with the smallest cost
/// kept (the standard errors are then those given that delay).
pub fn identify(
    table: &toml::Table,
    log: &ExperimentLog,
    spec: &IdentifySpec,
) -> Result<Identification, IdentifyError> {
    if !spec.fit.iter().any(|k| k == DELAY_KEY) {
        return identify_continuous(table, log, spec);
    }
    let rest: Vec<String> = spec
        .fit
        .iter()
        .filter(|k| *k != DELAY_KEY)
        .cloned()
        .collect();
    if rest.is_empty() {
        return Err(IdentifyError::Key {
            key: DELAY_KEY.to_string(),
            reason: format!(
                "is profiled over 0..={MAX_FIT_DELAY} samples with the other keys fitted at \
                 each: name at least one other key"
            ),
        });
    }
    let sub = IdentifySpec {
        fit: rest,
        ..spec.clone()
    };
    let mut profile = Vec::with_capacity(MAX_FIT_DELAY + 1);
    let mut best: Option<(usize, Identification)> = None;
    for d in 0..=MAX_FIT_DELAY {
        let mut at = table.clone();
        set_dotted(&mut at, DELAY_KEY, toml::Value::Integer(d as i64)).map_err(|reason| {
            IdentifyError::Key {
                key: DELAY_KEY.to_string(),
                reason,
            }
        })?;
        let id = identify_continuous(&at, log, &sub)?;
        profile.push((d, id.cost));
        if best.as_ref().is_none_or(|(_, b)| id.cost < b.cost) {
            best = Some((d, id));
        }
    }
    let Some((d, mut id)) = best else {
        unreachable!("at least one delay is tried")
    };
    id.delay = Some((d, profile));
    Ok(id)
}
