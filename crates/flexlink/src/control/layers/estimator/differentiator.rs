//! The estimate of the Quanser lab material: angle and deflection read from the
//! channels, rates by a filtered differentiator `omega^2 s / (s^2 + 2 zeta omega s +
//! omega^2)` (sampled exactly, zero-order hold), the hub rate from a tachometer when
//! there is one. Model-free: no prediction, so a delay or a wrong model costs nothing
//! but lag.

use nalgebra::{Matrix3, Vector2};

use crate::control::{ControlError, config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::checked_exp;
use crate::sensors::{ChannelKind, MeasurementModel};

/// A second-order filtered differentiator of one signal: state `[z, z_dot]`, `z` the
/// low-passed signal and `z_dot` its derivative estimate.
#[derive(Debug, Clone)]
struct FilteredDerivative {
    ad: nalgebra::Matrix2<f64>,
    bd: Vector2<f64>,
    z: Vector2<f64>,
}

impl FilteredDerivative {
    /// Refused (naming `damping`, the one factor without an upper bound of its own)
    /// when the filter's matrix is beyond what the exponential can sample.
    fn new(cutoff_hz: f64, damping: f64, dt: f64) -> Result<Self, ControlError> {
        let w = std::f64::consts::TAU * cutoff_hz;
        // exp([[A, B], [0, 0]] dt) holds Ad and Bd of the ZOH.
        #[rustfmt::skip]
        let aug = Matrix3::new(
            0.0, 1.0, 0.0,
            -w * w, -2.0 * damping * w, w * w,
            0.0, 0.0, 0.0,
        ) * dt;
        let e = checked_exp(&aug).map_err(|e| {
            config_error(
                "damping",
                format!(
                    "the differentiator (corner {cutoff_hz} Hz, damping {damping:e}) cannot                      be sampled every {dt} s: {e}"
                ),
            )
        })?;
        Ok(FilteredDerivative {
            ad: e.fixed_view::<2, 2>(0, 0).into_owned(),
            bd: e.fixed_view::<2, 1>(0, 2).into_owned(),
            z: Vector2::zeros(),
        })
    }

    fn start(&mut self, v: f64) {
        self.z = Vector2::new(v, 0.0);
    }

    /// The derivative estimate after reading `v` (the filter's output for this sample,
    /// then advanced under `v` held).
    fn step(&mut self, v: f64) -> f64 {
        let out = self.z[1];
        self.z = self.ad * self.z + self.bd * v;
        out
    }
}

/// Angle and deflection from the channels, rates differentiated.
#[derive(Debug, Clone)]
pub struct Differentiator {
    n_states: usize,
    encoder: usize,
    /// The deflection channel, its offset and its row's first-mode entry.
    deflection: Option<(usize, f64, f64)>,
    tachometer: Option<usize>,
    angle_rate: FilteredDerivative,
    mode_rate: FilteredDerivative,
    x: [f64; MAX_STATES],
    started: bool,
}

impl Differentiator {
    /// On `model`, reading `channels`; the differentiators' corner `cutoff_hz` and
    /// damping ratio `damping`, sampled every `dt`.
    pub fn new(
        model: &FlexibleLink,
        channels: &MeasurementModel,
        cutoff_hz: f64,
        damping: f64,
        dt: f64,
    ) -> Result<Self, ControlError> {
        let encoder = channels
            .position(ChannelKind::Encoder)
            .ok_or(ControlError::Estimator {
                reason: "the differentiator needs an encoder channel",
            })?;
        let deflection = channels
            .kinds
            .iter()
            .position(|k| matches!(k, ChannelKind::Strain | ChannelKind::Tip))
            .map(|i| (i, channels.channels[i].offset, channels.channels[i].row[1]));
        Ok(Differentiator {
            n_states: model.n_states(),
            encoder,
            deflection,
            tachometer: channels.position(ChannelKind::Tachometer),
            angle_rate: FilteredDerivative::new(cutoff_hz, damping, dt)?,
            mode_rate: FilteredDerivative::new(cutoff_hz, damping, dt)?,
            x: [0.0; MAX_STATES],
            started: false,
        })
    }

    /// Read `y`.
    pub fn step(&mut self, y: &[f64]) {
        let p = self.n_states / 2;
        let theta = y[self.encoder];
        // The first mode carries the whole measured deflection (the others stay 0).
        let q = self
            .deflection
            .map(|(i, offset, h)| (y[i] - offset) / h)
            .unwrap_or(0.0);
        if !self.started {
            self.angle_rate.start(theta);
            self.mode_rate.start(q);
            self.started = true;
        }
        self.x[0] = theta;
        self.x[1] = q;
        let theta_dot = self.angle_rate.step(theta);
        self.x[p] = match self.tachometer {
            Some(i) => y[i],
            None => theta_dot,
        };
        self.x[p + 1] = self.mode_rate.step(q);
    }

    /// The estimate, in the model's layout.
    pub fn estimate(&self) -> &[f64] {
        &self.x[..self.n_states]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_is_the_continuous_filters_at_the_samples() {
        // A step held by the ZOH is what the exact sampling assumes, so the derivative
        // estimate after a unit step is the low-pass's impulse response
        // w / sqrt(1 - z^2) e^(-z w t) sin(w sqrt(1 - z^2) t) at t = k dt, to rounding.
        let (f, zeta, dt): (f64, f64, f64) = (20.0, 0.7, 1e-3);
        let w = std::f64::consts::TAU * f;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let mut d = FilteredDerivative::new(f, zeta, dt).unwrap();
        d.start(0.0);
        for k in 0..500 {
            let t = k as f64 * dt;
            let exact = w * w / wd * (-zeta * w * t).exp() * (wd * t).sin();
            let got = d.step(1.0);
            assert!((got - exact).abs() < 1e-9 * w, "k = {k}: {got} vs {exact}");
        }
    }
}
