//! Whether a set of channels can observe a model's state: the hub angle is an
//! integrator that only an angle channel sees; the rest by the rank of the sampled
//! observability matrix.

use nalgebra::DMatrix;

use super::{ChannelKind, MeasurementModel};
use crate::model::FlexibleLink;

/// Relative size below which a singular value of the observability matrix counts as 0.
const RANK_TOLERANCE: f64 = 1e-9;

/// `None` when `channels` observe `model` (linearized at rest, sampled every `step_s`);
/// otherwise why not, in words.
pub fn unobservable_reason(
    channels: &MeasurementModel,
    model: &FlexibleLink,
    step_s: f64,
) -> Option<String> {
    if channels.position(ChannelKind::Encoder).is_none() {
        return Some(
            "the hub angle is unobservable: no channel measures it (the hub angle is the \
             integral of its rate, which no other channel pins down); add \"encoder\""
                .into(),
        );
    }
    let n = model.n_states();
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    if model.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b).is_err() {
        return Some("the model's Jacobian at rest cannot be evaluated".into());
    }
    // Sampled, so that the powers of the transition stay of order one.
    let ad = (DMatrix::from_row_slice(n, n, &a) * step_s).exp();
    let m = channels.len();
    let mut obs = DMatrix::<f64>::zeros(m * n, n);
    let mut power = DMatrix::<f64>::identity(n, n);
    for k in 0..n {
        for (c, ch) in channels.channels.iter().enumerate() {
            for j in 0..n {
                obs[(k * m + c, j)] = (0..n).map(|i| ch.row[i] * power[(i, j)]).sum();
            }
        }
        power = &ad * &power;
    }
    let sv = obs.singular_values();
    let largest = sv.max();
    let rank = sv.iter().filter(|s| **s > RANK_TOLERANCE * largest).count();
    (rank < n).then(|| {
        format!(
            "the channels {:?} observe only {rank} of the model's {n} states (linearized at \
             rest): add a deflection channel (\"strain\" or \"tip\")",
            channels.kinds.iter().map(|k| k.name()).collect::<Vec<_>>()
        )
    })
}
