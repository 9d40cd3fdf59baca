//! State estimation: the paper assumes the full state is measured; a rig measures an
//! encoder, a strain gauge or a tip sensor, a tachometer (the channels of
//! [`crate::sensors`]). An estimator turns those channels into the state the controller
//! acts on: the [`Ekf`] on the controller's model, the model-free [`Differentiator`],
//! or nothing when the measurement is the full state.

mod adapt;
mod adaptive_ekf;
mod differentiator;
mod ekf;

pub use adapt::{AdaptedKey, INPUT_BIAS_KEY, KeyEffect, MAX_ADAPTED_KEYS, move_numbers};
pub use adaptive_ekf::AdaptiveEkf;
pub use differentiator::Differentiator;
pub use ekf::Ekf;

use crate::control::{ControlError, config_error, scenario_config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::sensors::{ChannelKind, MeasurementModel, SensorConfig, check_observable};

/// Which estimator, with its own settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EstimatorKind {
    /// The extended Kalman filter, with the process noise it assumes on the hub torque.
    Ekf {
        /// Process noise on the torque channel (N m).
        torque_noise_nm: f64,
    },
    /// Angle and deflection read directly, rates by filtered differentiation.
    Differentiator {
        /// Corner frequency of the differentiators (Hz).
        cutoff_hz: f64,
        /// Their damping ratio.
        damping: f64,
    },
    /// The measurement is the full state (the paper's assumption).
    FullState,
}

/// The EKF's process noise on the hub torque when a scenario gives none (N m).
pub const DEFAULT_TORQUE_NOISE_NM: f64 = 0.1;

/// An estimator and the channels it reads.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorConfig {
    /// Which estimator.
    pub kind: EstimatorKind,
    /// The channels (ignored by [`EstimatorKind::FullState`]).
    pub sensors: SensorConfig,
    /// Sample time of the estimator (s).
    pub sample_time_s: f64,
    /// The keys the EKF estimates beside the state (`[estimator] adapt`; empty: none).
    pub adapt: Vec<AdaptedKey>,
    /// When the keys' covariance returns to its start (`[estimator] adapt_reset_s`,
    /// increasing): the arm is known to have changed then.
    pub adapt_reset_s: Vec<f64>,
}

impl EstimatorConfig {
    /// Check the estimator's own settings and that its channels can observe `model`.
    pub fn validate(&self, model: &FlexibleLink) -> Result<(), ControlError> {
        match self.kind {
            EstimatorKind::Ekf { torque_noise_nm } => {
                positive("torque_noise_nm", torque_noise_nm)?;
                let channels = MeasurementModel::new(&self.sensors, model);
                for (ch, kind) in channels.channels.iter().zip(&channels.kinds) {
                    if ch.std.is_nan() || ch.std <= 0.0 {
                        return Err(scenario_config_error(
                            format!("sensors.{}.{}", kind.name(), kind.noise_key()),
                            "the EKF needs every channel's noise (its variance is the \
                             filter's R): give a positive value",
                        ));
                    }
                    if ch.delay_samples > 0 {
                        return Err(scenario_config_error(
                            format!("sensors.{}.delay_samples", kind.name()),
                            "the EKF does not model a delayed channel yet: use \
                             kind = \"differentiator\", or 0",
                        ));
                    }
                }
                check_observable(&channels, model, self.sample_time_s)
                    .map_err(|e| scenario_config_error("sensors.channels", e.to_string()))?;
            }
            EstimatorKind::Differentiator { cutoff_hz, damping } => {
                positive("cutoff_hz", cutoff_hz)?;
                positive("damping", damping)?;
                let nyquist = 0.5 / self.sample_time_s;
                if cutoff_hz >= nyquist {
                    return Err(config_error(
                        "cutoff_hz",
                        format!(
                            "must be below the Nyquist frequency {nyquist} Hz, got {cutoff_hz}"
                        ),
                    ));
                }
                let has = |k| self.sensors.position(k).is_some();
                if !has(ChannelKind::Encoder) {
                    return Err(scenario_config_error(
                        "sensors.channels",
                        "the hub angle is unobservable: the differentiator reads it from \
                         an \"encoder\" channel",
                    ));
                }
                if !(has(ChannelKind::Strain) || has(ChannelKind::Tip)) {
                    return Err(scenario_config_error(
                        "sensors.channels",
                        "the deflection is unobservable to the differentiator: it reads it \
                         from a \"strain\" or \"tip\" channel",
                    ));
                }
                // The filters are sampled here once: a refusal then comes at validation.
                let channels = MeasurementModel::new(&self.sensors, model);
                Differentiator::new(model, &channels, cutoff_hz, damping, self.sample_time_s)?;
            }
            EstimatorKind::FullState => {}
        }
        Ok(())
    }
}

impl EstimatorConfig {
    /// How fast the EKF follows the hub (Hz): a hub of inertia `J` driven by a torque
    /// noise `σ_τ` and read by an encoder of noise `σ_θ` (its quantization `Δ/√12`
    /// included) is a double integrator whose steady Kalman filter has the bandwidth
    /// `ω_f = sqrt(σ_τ / (J σ_θ))`. Above the first flexible mode it passes the
    /// encoder's counts on to the command; far below it lags the ringing it must damp.
    /// `None` for another estimator, or without an encoder.
    pub fn ekf_bandwidth_hz(&self, model: &FlexibleLink) -> Option<f64> {
        let EstimatorKind::Ekf { torque_noise_nm } = self.kind else {
            return None;
        };
        let channels = MeasurementModel::new(&self.sensors, model);
        let encoder = channels
            .kinds
            .iter()
            .position(|k| *k == ChannelKind::Encoder)?;
        let angle_std = channels.channels[encoder].std;
        let j = model.coefficients().rigid_inertia;
        let w = (torque_noise_nm / (j * angle_std)).sqrt();
        (w.is_finite() && w > 0.0).then(|| w / std::f64::consts::TAU)
    }

    /// One line for people.
    pub fn describe(&self) -> String {
        let adapted: Vec<String> = (self.adapt.iter())
            .map(|k| format!("{} (from {}, ±{})", k.name, k.initial, k.initial_std))
            .collect();
        let mut line = self.describe_kind();
        if !adapted.is_empty() {
            line += &format!("; adapting {}", adapted.join(", "));
            let resets: Vec<String> = (self.adapt_reset_s.iter())
                .map(|t| format!("{t} s"))
                .collect();
            if !resets.is_empty() {
                line += &format!(", their covariance reset at {}", resets.join(", "));
            }
        }
        line
    }

    fn describe_kind(&self) -> String {
        match self.kind {
            EstimatorKind::Ekf { torque_noise_nm } => {
                format!("EKF, torque process noise {torque_noise_nm} N m")
            }
            EstimatorKind::Differentiator { cutoff_hz, damping } => {
                format!("filtered differentiator, corner {cutoff_hz} Hz, damping {damping}")
            }
            EstimatorKind::FullState => "none (full state measured)".into(),
        }
    }
}

fn positive(field: &str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(config_error(
            field,
            format!("must be a positive finite number, got {v:?}"),
        ))
    }
}

/// A running estimator (built once; the filter's size does not matter).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Estimator {
    /// The EKF.
    Ekf(Ekf),
    /// The EKF with adapted keys.
    Adaptive(Box<AdaptiveEkf>),
    /// The filtered differentiator.
    Differentiator(Differentiator),
    /// The full state, measured (a plant of more modes than the model is projected).
    FullState {
        /// Modes of the measured state.
        plant_modes: usize,
        /// Modes of the model.
        model_modes: usize,
        /// The projected state.
        x: [f64; MAX_STATES],
    },
}

impl Estimator {
    /// The estimator of `cfg` on the controller's `model`; a full-state one measures a
    /// plant of `plant_modes` modes.
    pub fn new(
        cfg: &EstimatorConfig,
        model: &FlexibleLink,
        plant_modes: usize,
    ) -> Result<Estimator, ControlError> {
        cfg.validate(model)?;
        let channels = MeasurementModel::new(&cfg.sensors, model);
        Ok(match cfg.kind {
            EstimatorKind::Ekf { torque_noise_nm } if !cfg.adapt.is_empty() => {
                Estimator::Adaptive(Box::new(
                    AdaptiveEkf::new(
                        model.clone(),
                        &channels,
                        torque_noise_nm,
                        cfg.sample_time_s,
                        &cfg.adapt,
                    )?
                    .with_resets(&cfg.adapt_reset_s),
                ))
            }
            EstimatorKind::Ekf { torque_noise_nm } => Estimator::Ekf(Ekf::new(
                model.clone(),
                &channels,
                torque_noise_nm,
                cfg.sample_time_s,
            )?),
            EstimatorKind::Differentiator { cutoff_hz, damping } => Estimator::Differentiator(
                Differentiator::new(model, &channels, cutoff_hz, damping, cfg.sample_time_s)?,
            ),
            EstimatorKind::FullState => Estimator::full_state(plant_modes, model.n_modes()),
        })
    }

    /// The full state of a plant of `plant_modes` modes, seen by a model of
    /// `model_modes`: `theta`, the first modes, and their rates.
    pub fn full_state(plant_modes: usize, model_modes: usize) -> Estimator {
        Estimator::FullState {
            plant_modes,
            model_modes,
            x: [0.0; MAX_STATES],
        }
    }

    /// How many values `y` has.
    pub fn measurement_len(&self, channels: usize) -> usize {
        match self {
            Estimator::FullState { plant_modes, .. } => 2 * (plant_modes + 1),
            _ => channels,
        }
    }

    /// Read `y`, after the input `applied` over the last sample (none before the first).
    pub fn step(&mut self, y: &[f64], applied: Option<f64>) -> Result<(), ControlError> {
        match self {
            Estimator::Ekf(ekf) => ekf.step(y, applied),
            Estimator::Adaptive(ekf) => ekf.step(y, applied),
            Estimator::Differentiator(d) => {
                d.step(y);
                Ok(())
            }
            Estimator::FullState {
                plant_modes,
                model_modes,
                x,
            } => {
                let (pp, pm) = (*plant_modes + 1, *model_modes + 1);
                x[..pm].copy_from_slice(&y[..pm]);
                x[pm..2 * pm].copy_from_slice(&y[pp..pp + pm]);
                Ok(())
            }
        }
    }

    /// The state the controller acts on.
    pub fn estimate(&self) -> &[f64] {
        match self {
            Estimator::Ekf(ekf) => ekf.estimate(),
            Estimator::Adaptive(ekf) => ekf.estimate(),
            Estimator::Differentiator(d) => d.estimate(),
            Estimator::FullState { model_modes, x, .. } => &x[..2 * (model_modes + 1)],
        }
    }

    /// Filter on `model` from now on (an oracle's knowledge of the arm); the adaptive
    /// filter keeps its own estimate, and the model-free ones have no model.
    pub fn follow(&mut self, model: &FlexibleLink) {
        if let Estimator::Ekf(ekf) = self {
            ekf.follow(model);
        }
    }

    /// Return the adapted keys' covariance to its start (the estimates stay); `false`
    /// when no key is adapted.
    pub fn reset_adaptation(&mut self) -> bool {
        match self {
            Estimator::Adaptive(ekf) => {
                ekf.reset_covariance();
                true
            }
            _ => false,
        }
    }

    /// The resets scheduled at or before `t_s` that have not happened yet, done.
    pub fn reset_due(&mut self, t_s: f64) {
        if let Estimator::Adaptive(ekf) = self {
            ekf.reset_due(t_s);
        }
    }

    /// The filter with adapted keys, if this is one.
    pub fn adaptive(&self) -> Option<&AdaptiveEkf> {
        match self {
            Estimator::Adaptive(ekf) => Some(ekf),
            _ => None,
        }
    }

    /// Whether the estimate is more than the measurement passed through.
    pub fn estimates(&self) -> bool {
        !matches!(self, Estimator::FullState { .. })
    }
}
