//! Parameters the EKF estimates beside the state (`[estimator] adapt`, issue 37): each
//! adapted key is a random walk joined to the state, and what a change of it does to
//! the filter's world is written as slopes, found once when the scenario is read — on
//! the model's coefficients, on the channels' rows and offsets, and on the input (an
//! input bias). The filter then re-derives its model at the estimate every sample
//! without allocating.

use crate::model::{MAX_COEFFICIENT_NUMBERS, MAX_STATES};
use crate::sensors::MAX_CHANNELS;

/// Most keys one filter adapts: each adds a state (and a column to every product).
pub const MAX_ADAPTED_KEYS: usize = 4;

/// The adapted key that is a constant disturbance at the input, in the input's unit.
pub const INPUT_BIAS_KEY: &str = "disturbance.input_bias";

/// What a unit change of an adapted key does to what the filter models.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyEffect {
    /// Slope of each of the model's coefficient numbers (in the order
    /// `LinkCoefficients::for_each_number` visits them).
    pub coefficients: [f64; MAX_COEFFICIENT_NUMBERS],
    /// Slope of each channel's row.
    pub rows: [[f64; MAX_STATES]; MAX_CHANNELS],
    /// Slope of each channel's offset.
    pub offsets: [f64; MAX_CHANNELS],
    /// Slope of the input the model feels (1 for [`INPUT_BIAS_KEY`]).
    pub input: f64,
}

impl KeyEffect {
    /// A key that changes nothing (yet).
    pub fn none() -> KeyEffect {
        KeyEffect {
            coefficients: [0.0; MAX_COEFFICIENT_NUMBERS],
            rows: [[0.0; MAX_STATES]; MAX_CHANNELS],
            offsets: [0.0; MAX_CHANNELS],
            input: 0.0,
        }
    }

    /// Whether the key changes the model's coefficients (its transition column is then
    /// found by differencing the discrete model; otherwise it is exact).
    pub fn moves_model(&self) -> bool {
        self.coefficients.iter().any(|v| *v != 0.0)
    }

    /// Whether the key changes nothing the filter models: it cannot be observed.
    pub fn is_none(&self) -> bool {
        !self.moves_model()
            && self.input == 0.0
            && self.offsets.iter().all(|v| *v == 0.0)
            && self.rows.iter().flatten().all(|v| *v == 0.0)
    }
}

/// One adapted key: where its estimate starts, how it may wander, where it must stay.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptedKey {
    /// The key as written (`plant.tip_mass_kg`).
    pub name: String,
    /// Its unit (`""` when the scenario's key has none).
    pub unit: &'static str,
    /// The scenario's value, where the slopes were taken (0 for the input bias).
    pub nominal: f64,
    /// The estimate's start (the scenario's value).
    pub initial: f64,
    /// Its initial standard deviation (`[estimator.adapt_std]`).
    pub initial_std: f64,
    /// The random walk's standard deviation per square root of a second
    /// (`[estimator.adapt_noise]`).
    pub noise_per_sqrt_s: f64,
    /// The estimate is projected into `[lo, hi]` after every update
    /// (`[estimator.adapt_bounds]`).
    pub bounds: (f64, f64),
    /// What a unit change does.
    pub effect: KeyEffect,
    /// `[estimator] adapt_freeze` (0: never): the estimate is held (no update, no
    /// random-walk growth) at a sample where a change of its initial standard deviation
    /// would move the next measurement by less than this many of its noise's standard
    /// deviations, `sigma0_k sqrt(sum_c (dy_c/dp_k)^2 / R_c)`.
    pub freeze_below: f64,
}

/// Move the model's coefficient `numbers` (at the keys' nominal values) along each
/// model key's slopes by `dp(k)`, key `k`'s distance from its nominal value: the model
/// at an estimate, for the filter and for whoever checks what it did.
pub fn move_numbers(keys: &[AdaptedKey], dp: impl Fn(usize) -> f64, numbers: &mut [f64]) {
    for (k, key) in keys.iter().enumerate() {
        if !key.effect.moves_model() {
            continue;
        }
        let d = dp(k);
        for (v, s) in numbers.iter_mut().zip(&key.effect.coefficients) {
            *v += s * d;
        }
    }
}

impl AdaptedKey {
    /// The key's trajectory column (`p_<key>`).
    pub fn column(&self) -> String {
        format!("p_{}", self.name)
    }
}
