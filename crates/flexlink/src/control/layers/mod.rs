//! Layers that wrap a nominal controller: the integral sliding-mode correction (and the
//! analysis of its gains), the actuator's saturation, a command delay, a schedule of
//! setpoints, and the state estimator between the rig's channels and the controller.

mod delayed;
mod estimator;
mod gains;
mod ism;
mod measured;
mod reference_steps;
mod sample_clock;
mod saturation;
mod told;

pub use delayed::{Delayed, MAX_DELAY_SAMPLES};
pub use estimator::{
    AdaptedKey, AdaptiveEkf, DEFAULT_TORQUE_NOISE_NM, Differentiator, Ekf, Estimator,
    EstimatorConfig, EstimatorKind, INPUT_BIAS_KEY, KeyEffect, MAX_ADAPTED_KEYS, move_numbers,
};
pub use gains::{GainCheck, PerturbationBounds, SuperTwistingGains, levant_k1_squared};
pub use ism::{IsmConfig, IsmLaw, MIN_INPUT_GAIN, SlidingModeLayer, SuperTwistingForm, input_gain};
pub use measured::{Measured, Observed};
pub use reference_steps::{MAX_REFERENCE_STEPS, ReferenceStep, ReferenceSteps};
pub use sample_clock::SampleClock;
pub use saturation::Saturated;
pub use told::ToldChanges;
