//! Layers that wrap a nominal controller: the integral sliding-mode correction (and the
//! analysis of its gains), the state estimator, the actuator's saturation.

mod estimator;
mod gains;
mod ism;
mod saturation;

pub use estimator::{Ekf, EstimatorConfig, N_MEASUREMENTS, Observed, Sensors};
pub use gains::{GainCheck, PerturbationBounds, SuperTwistingGains, levant_k1_squared};
pub use ism::{IsmConfig, IsmLaw, MIN_INPUT_GAIN, SlidingModeLayer, SuperTwistingForm, input_gain};
pub use saturation::Saturated;
