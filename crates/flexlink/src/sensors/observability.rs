//! Whether a set of channels can observe a model's state: the hub angle is an
//! integrator that only an angle channel sees; the rest by the rank of the sampled
//! observability matrix.
//!
//! Every step ends: the model is checked finite and within the scale the rank test can
//! judge before anything iterates, and the exponential and the singular values are the
//! bounded ones of [`crate::numerics`].

use nalgebra::DMatrix;

use super::{ChannelKind, MeasurementModel};
use crate::model::{FlexibleLink, ModelError};
use crate::numerics::{DiscretizeError, checked_exp, eigenvalues, singular_values};

/// Relative size below which a singular value of the observability matrix counts as 0.
const RANK_TOLERANCE: f64 = 1e-9;

/// Largest `rho(A) T` (the model's fastest rate in samples) the rank test judges: a state
/// that moves `r` times per sample reaches the next sample through entries of order
/// `1 / r` or `e^-r`, so beyond `1 / RANK_TOLERANCE` it is below the test's tolerance by
/// construction, whatever the channels.
pub const MAX_RATE_PER_SAMPLE: f64 = 1e9; // 1 / RANK_TOLERANCE

/// Why a set of channels cannot observe a model, or why that cannot be judged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unobservable {
    /// No channel measures the hub angle.
    #[error(
        "the hub angle is unobservable: no channel measures it (the hub angle is the \
         integral of its rate, which no other channel pins down); add \"encoder\""
    )]
    NoAngle,
    /// The model cannot be linearized at rest.
    #[error("the model's Jacobian at rest cannot be evaluated: {0}")]
    Jacobian(ModelError),
    /// The linearized model has a NaN or an infinity.
    #[error(
        "the model linearized at rest is not finite (an entry of its Jacobian is NaN or \
         infinite): a coefficient, or a product of them, overflows"
    )]
    NonFiniteModel,
    /// A channel's row has a NaN or an infinity.
    #[error(
        "channel \"{channel}\" is not finite on this model (its gain times the link's \
         geometry overflows)"
    )]
    NonFiniteChannel {
        /// The channel.
        channel: &'static str,
    },
    /// The model's fastest rate is beyond what the test can judge at this sample time.
    #[error(
        "the model's fastest rate, {rate_per_s:.3e} 1/s (linearized at rest), is \
         {per_sample:.3e} per sample of {step_s} s, beyond the {max:e} the observability \
         test can judge: a state that fast has vanished before the next sample"
    )]
    BeyondScale {
        /// The spectral radius of the linearized model (1/s).
        rate_per_s: f64,
        /// The sample time (s).
        step_s: f64,
        /// `rate_per_s * step_s`.
        per_sample: f64,
        /// [`MAX_RATE_PER_SAMPLE`].
        max: f64,
    },
    /// The model could not be sampled.
    #[error("the model sampled at rest: {0}")]
    Sampling(DiscretizeError),
    /// An iteration (eigenvalues, singular values) did not converge.
    #[error(
        "the observability test did not converge ({what}): the model is numerically pathological"
    )]
    NotConverged {
        /// Which iteration.
        what: &'static str,
    },
    /// The channels see fewer states than the model has.
    #[error("{}", rank_message(.channels, *.observed, *.states, *.per_sample, *.smallest))]
    Rank {
        /// The channels' names.
        channels: Vec<&'static str>,
        /// How many states they observe.
        observed: usize,
        /// How many the model has.
        states: usize,
        /// The model's fastest rate times the sample time.
        per_sample: f64,
        /// The smallest singular value over the largest.
        smallest: f64,
    },
}

fn rank_message(
    channels: &[&'static str],
    observed: usize,
    states: usize,
    per_sample: f64,
    smallest: f64,
) -> String {
    let head = format!(
        "the channels {channels:?} observe only {observed} of the model's {states} states \
         (linearized at rest)"
    );
    let deflection = channels.iter().any(|c| *c == "strain" || *c == "tip");
    if deflection {
        format!(
            "{head}, although a deflection channel is listed: the cause is numerical, the \
             model's scale — its fastest rate is {per_sample:.3e} per sample, and the \
             observability matrix's smallest singular value {smallest:.1e} of its largest \
             (tolerance {RANK_TOLERANCE:e})"
        )
    } else {
        format!("{head}: add a deflection channel (\"strain\" or \"tip\")")
    }
}

/// `Ok` when `channels` observe `model` (linearized at rest, sampled every `step_s`);
/// otherwise why not.
pub fn check_observable(
    channels: &MeasurementModel,
    model: &FlexibleLink,
    step_s: f64,
) -> Result<(), Unobservable> {
    if channels.position(ChannelKind::Encoder).is_none() {
        return Err(Unobservable::NoAngle);
    }
    let n = model.n_states();
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    model
        .jacobian(&vec![0.0; n], 0.0, &mut a, &mut b)
        .map_err(Unobservable::Jacobian)?;
    if !a.iter().all(|v| v.is_finite()) {
        return Err(Unobservable::NonFiniteModel);
    }
    let a = DMatrix::from_row_slice(n, n, &a);
    // The spectral radius; where the eigenvalues cannot be found (an overflow inside
    // the iteration), the infinity norm, which bounds it from above.
    let rate_per_s = eigenvalues(&a)
        .map(|zs| zs.iter().fold(0.0f64, |r, z| r.max(z.norm())))
        .filter(|r| r.is_finite())
        .unwrap_or_else(|| {
            (0..n)
                .map(|r| a.row(r).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        });
    let per_sample = rate_per_s * step_s;
    if per_sample.is_nan() || per_sample > MAX_RATE_PER_SAMPLE {
        return Err(Unobservable::BeyondScale {
            rate_per_s,
            step_s,
            per_sample,
            max: MAX_RATE_PER_SAMPLE,
        });
    }
    // Sampled, so that the powers of the transition stay of order one.
    let ad = checked_exp(&(a * step_s)).map_err(Unobservable::Sampling)?;
    // Each channel's row scaled to unit size: the rank does not depend on a channel's
    // gain, and a gain of 1e-300 must not read as a missing channel.
    let mut rows = Vec::with_capacity(channels.len());
    for (ch, kind) in channels.channels.iter().zip(&channels.kinds) {
        let row = &ch.row[..n];
        if !row.iter().all(|v| v.is_finite()) {
            return Err(Unobservable::NonFiniteChannel {
                channel: kind.name(),
            });
        }
        let size = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scale = if size > 0.0 { 1.0 / size } else { 1.0 };
        rows.push(row.iter().map(|v| v * scale).collect::<Vec<f64>>());
    }
    let m = rows.len();
    let mut obs = DMatrix::<f64>::zeros(m * n, n);
    let mut power = DMatrix::<f64>::identity(n, n);
    for k in 0..n {
        for (c, row) in rows.iter().enumerate() {
            for j in 0..n {
                obs[(k * m + c, j)] = (0..n).map(|i| row[i] * power[(i, j)]).sum();
            }
        }
        power = &ad * &power;
    }
    let sv = singular_values(&obs).ok_or(Unobservable::NotConverged {
        what: "singular values",
    })?;
    let largest = sv.max();
    let rank = sv.iter().filter(|s| **s > RANK_TOLERANCE * largest).count();
    if rank < n {
        return Err(Unobservable::Rank {
            channels: channels.kinds.iter().map(|k| k.name()).collect(),
            observed: rank,
            states: n,
            per_sample,
            smallest: sv.min() / largest,
        });
    }
    Ok(())
}
