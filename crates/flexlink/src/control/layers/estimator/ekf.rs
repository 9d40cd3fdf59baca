//! An extended Kalman filter on the controller's model, on any set of channels.
//!
//! Predict: `x- = Phi_RK4(x, u)` with the input applied over the last sample,
//! `P- = Ad P Ad' + Qd`, `Ad` the ZOH discretization of the Jacobian at `(x, u)` and
//! `Qd = (sigma_tau / k_u)^2 Bd Bd'` (process noise on the hub torque, `k_u` the torque
//! per unit input: unknown disturbances look like this). Update with
//! `y = H x + offset` (every channel is linear in the state) in Joseph form, `R` the
//! channels' variances with an encoder's quantization as noise of variance
//! `Delta^2 / 12`.

use nalgebra::{SMatrix, SVector};

use crate::control::ControlError;
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::Rk4;
use crate::numerics::{Balancing, Discretization, discretize_balanced};
use crate::sensors::{ChannelKind, MeasurementModel};

#[derive(Debug, Clone)]
struct Core<const NX: usize, const NY: usize> {
    model: FlexibleLink,
    dt: f64,
    input_var: f64,
    x: SVector<f64, NX>,
    p: SMatrix<f64, NX, NX>,
    h: SMatrix<f64, NY, NX>,
    offset: SVector<f64, NY>,
    r: SMatrix<f64, NY, NY>,
    encoder: usize,
    rk: Rk4,
    /// The ZOH's scaling, found once on the model at rest.
    balancing: Balancing<NX>,
    jac_a: [f64; MAX_STATES * MAX_STATES],
    jac_b: [f64; MAX_STATES],
    started: bool,
}

impl<const NX: usize, const NY: usize> Core<NX, NY> {
    fn new(
        model: FlexibleLink,
        channels: &MeasurementModel,
        torque_noise_nm: f64,
        dt: f64,
    ) -> Result<Self, ControlError> {
        // Choose the kernel now (it may read the environment), not in the first step.
        crate::numerics::kernel::Kernel::active();
        let mut h = SMatrix::<f64, NY, NX>::zeros();
        let mut offset = SVector::<f64, NY>::zeros();
        let mut r = SMatrix::<f64, NY, NY>::zeros();
        for (c, ch) in channels.channels.iter().enumerate() {
            for j in 0..NX {
                h[(c, j)] = ch.row[j];
            }
            offset[c] = ch.offset;
            r[(c, c)] = ch.std.powi(2);
        }
        let encoder = channels
            .position(ChannelKind::Encoder)
            .ok_or(ControlError::Estimator {
                reason: "the EKF needs an encoder channel (the hub angle is unobservable)",
            })?;
        let angle_std = channels.channels[encoder].std;
        // The arm starts at rest (as every scenario's default initial state): the
        // filter starts at the first measured angle with zero deflection and rates, and
        // an uncertainty of the sensors' size. A loose start (large rate variance) makes
        // the first estimates jump, and the incremental MPC, which acts on
        // x(k) - x(k-1), answers a jump with a torque spike.
        let mut p = SMatrix::<f64, NX, NX>::zeros();
        for i in 0..NX {
            p[(i, i)] = start_variance(channels, &model, angle_std, dt, i);
        }
        let k_u = model.coefficients().actuator.torque_per_input;
        Ok(Core {
            balancing: crate::control::linear::at_rest_balancing(&model),
            rk: Rk4::new(NX),
            model,
            dt,
            input_var: (torque_noise_nm / k_u).powi(2),
            x: SVector::zeros(),
            p,
            h,
            offset,
            r,
            encoder,
            jac_a: [0.0; MAX_STATES * MAX_STATES],
            jac_b: [0.0; MAX_STATES],
            started: false,
        })
    }

    fn predict(&mut self, u: f64) -> Result<(), ControlError> {
        self.model
            .jacobian(self.x.as_slice(), u, &mut self.jac_a, &mut self.jac_b)?;
        let a = SMatrix::<f64, NX, NX>::from_row_slice(&self.jac_a[..NX * NX]);
        let b = SVector::<f64, NX>::from_column_slice(&self.jac_b[..NX]);
        let (ad, bd) = discretize_balanced(&a, &b, self.dt, Discretization::Zoh, &self.balancing)?;
        let model = &self.model;
        self.rk.step(self.x.as_mut_slice(), self.dt, |s, d| {
            model.dynamics(s, u, d)
        })?;
        self.p = crate::numerics::kernel::symmetric_sandwich_active(&ad.transpose(), &self.p)
            + bd * bd.transpose() * self.input_var;
        Ok(())
    }

    fn update(&mut self, y: &[f64]) -> Result<(), ControlError> {
        let innovation = SVector::<f64, NY>::from_column_slice(y) - self.offset - self.h * self.x;
        let s = self.h * self.p * self.h.transpose() + self.r;
        let s_inv = s.try_inverse().ok_or(ControlError::Estimator {
            reason: "the innovation covariance is singular",
        })?;
        let gain = self.p * self.h.transpose() * s_inv;
        self.x += gain * innovation;
        // Joseph form (I - KH) P (I - KH)' + K R K', each side applied through the
        // low-rank structure of KH: (I - KH) X = X - K (H X), O(n^2 m) instead of O(n^3).
        let left = self.p - gain * (self.h * self.p);
        let both = left - (left * self.h.transpose()) * gain.transpose();
        self.p = both + gain * self.r * gain.transpose();
        if !(self.x.iter().all(|v| v.is_finite()) && self.p.iter().all(|v| v.is_finite())) {
            return Err(ControlError::Estimator {
                reason: "the estimate or its covariance went non-finite",
            });
        }
        Ok(())
    }

    /// One filter step: predict with the input applied since the last call (none on
    /// the first), then correct with `y`.
    fn step(&mut self, y: &[f64], applied: Option<f64>) -> Result<(), ControlError> {
        if !self.started {
            // Start at the measured angle, at rest.
            self.x = SVector::zeros();
            self.x[0] = y[self.encoder];
            self.started = true;
        } else if let Some(u) = applied {
            self.predict(u)?;
        }
        self.update(y)
    }
}

/// The start's variance of state `i`: the angle's channel noise, each coordinate's
/// deflection channel mapped through its row, and rates small (see `Core::new`).
pub(super) fn start_variance(
    channels: &MeasurementModel,
    model: &FlexibleLink,
    angle_std: f64,
    dt: f64,
    i: usize,
) -> f64 {
    if i == 0 {
        angle_std.powi(2)
    } else if i < model.n_coords() {
        deflection_std(channels, model, i).powi(2)
    } else {
        (angle_std / dt).powi(2).min(1e-4)
    }
}

/// The start's uncertainty of modal coordinate `i` (1-based state index): the first
/// deflection channel's noise mapped through its row; a millimetre at the tip when no
/// channel sees the mode.
fn deflection_std(channels: &MeasurementModel, model: &FlexibleLink, i: usize) -> f64 {
    channels
        .channels
        .iter()
        .zip(&channels.kinds)
        .find(|(ch, k)| matches!(k, ChannelKind::Tip | ChannelKind::Strain) && ch.row[i] != 0.0)
        .map(|(ch, _)| ch.std / ch.row[i].abs())
        .unwrap_or_else(|| 1e-3 / model.coefficients().modes[i - 1].tip_shape.abs())
}

/// One variant per (mode count, channel count); built once, so sizes do not matter.
macro_rules! ekf_dims {
    ($($name:ident($nx:literal, $ny:literal)),* $(,)?) => {
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone)]
        enum Dim { $($name(Core<$nx, $ny>)),* }

        macro_rules! with_ekf {
            ($dim:expr, $core:ident => $body:expr) => {
                match $dim { $(Dim::$name($core) => $body),* }
            };
        }

        fn new_dim(
            model: FlexibleLink,
            channels: &MeasurementModel,
            torque_noise_nm: f64,
            dt: f64,
        ) -> Result<Dim, ControlError> {
            match (model.n_states(), channels.len()) {
                $(($nx, $ny) => Ok(Dim::$name(Core::new(model, channels, torque_noise_nm, dt)?)),)*
                _ => Err(ControlError::Estimator {
                    reason: "unsupported number of modes or channels",
                }),
            }
        }
    };
}

ekf_dims!(
    M1Y1(4, 1),
    M1Y2(4, 2),
    M1Y3(4, 3),
    M1Y4(4, 4),
    M2Y1(6, 1),
    M2Y2(6, 2),
    M2Y3(6, 3),
    M2Y4(6, 4),
    M3Y1(8, 1),
    M3Y2(8, 2),
    M3Y3(8, 3),
    M3Y4(8, 4),
    M4Y1(10, 1),
    M4Y2(10, 2),
    M4Y3(10, 3),
    M4Y4(10, 4),
    M5Y1(12, 1),
    M5Y2(12, 2),
    M5Y3(12, 3),
    M5Y4(12, 4),
);

/// An extended Kalman filter on the controller's model.
#[derive(Debug, Clone)]
pub struct Ekf {
    dim: Dim,
}

impl Ekf {
    /// A filter on `model` reading `channels` (as seen on the model), with process
    /// noise `torque_noise_nm` on the hub torque, sampled every `dt` seconds.
    pub fn new(
        model: FlexibleLink,
        channels: &MeasurementModel,
        torque_noise_nm: f64,
        dt: f64,
    ) -> Result<Self, ControlError> {
        Ok(Ekf {
            dim: new_dim(model, channels, torque_noise_nm, dt)?,
        })
    }

    /// Correct with the measurement `y`, after predicting with the input `applied`
    /// over the last sample.
    pub fn step(&mut self, y: &[f64], applied: Option<f64>) -> Result<(), ControlError> {
        with_ekf!(&mut self.dim, c => c.step(y, applied))
    }

    /// Filter on `model` from the next prediction on (same modes; no allocation).
    pub fn follow(&mut self, model: &FlexibleLink) {
        with_ekf!(&mut self.dim, c => c.model.assign(model))
    }

    /// The current estimate, in the model's state layout.
    pub fn estimate(&self) -> &[f64] {
        with_ekf!(&self.dim, c => c.x.as_slice())
    }

    /// Standard deviations of the estimate (square roots of the diagonal of `P`).
    pub fn std_dev(&self, out: &mut [f64]) {
        with_ekf!(&self.dim, c => {
            for (o, i) in out.iter_mut().zip(0..c.p.nrows()) {
                *o = c.p[(i, i)].max(0.0).sqrt();
            }
        })
    }
}
