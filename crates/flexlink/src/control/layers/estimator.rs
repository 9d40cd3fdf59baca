//! State estimation: the paper assumes the full state is measured; a rig measures the
//! hub angle (encoder) and the tip deflection (optical or strain sensor). An extended
//! Kalman filter on the controller's model reconstructs the rest.
//!
//! Predict: `x- = Phi_RK4(x, u)` with the torque applied over the last sample,
//! `P- = Ad P Ad' + Qd`, `Ad` the ZOH discretization of the Jacobian at `(x, u)` and
//! `Qd = sigma_tau^2 Bd Bd'` (torque-channel process noise: unknown disturbances look like
//! this). Update with `y = [theta, w(L)]` (linear in the state) in Joseph form.

use nalgebra::{SMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::{Command, ControlError, Controller, config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::Rk4;
use crate::numerics::{Balancing, Discretization, discretize_balanced};

/// Number of measurements: hub angle and tip deflection.
pub const N_MEASUREMENTS: usize = 2;

/// Sensor noise and filter tuning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// Standard deviation of the encoder (rad).
    pub theta_noise_rad: f64,
    /// Standard deviation of the tip-deflection sensor (m).
    pub tip_noise_m: f64,
    /// Process noise the filter assumes on the torque channel (N m).
    pub torque_noise_nm: f64,
    /// Seed of the simulated sensor noise.
    pub seed: u64,
    /// Sample time of the filter (s).
    pub sample_time_s: f64,
}

impl EstimatorConfig {
    /// Check that every noise level and the sample time are usable.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (field, v) in [
            ("theta_noise_rad", self.theta_noise_rad),
            ("tip_noise_m", self.tip_noise_m),
            ("torque_noise_nm", self.torque_noise_nm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_error(
                    field,
                    format!("must be a positive finite number, got {v:?}"),
                ));
            }
        }
        Ok(())
    }
}

/// The rig's sensors on the true plant: `y = [theta, sum phi_i(L) q_i] + noise`.
#[derive(Debug, Clone)]
pub struct Sensors {
    tip_shape: Vec<f64>,
    std: [f64; N_MEASUREMENTS],
    rng: ChaCha8Rng,
}

impl Sensors {
    /// The sensors of `plant` with the noise of `cfg`.
    pub fn new(plant: &FlexibleLink, cfg: &EstimatorConfig) -> Self {
        Sensors {
            tip_shape: plant
                .coefficients()
                .modes
                .iter()
                .map(|m| m.tip_shape)
                .collect(),
            std: [cfg.theta_noise_rad, cfg.tip_noise_m],
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
        }
    }

    /// A noisy measurement of the plant state `x`.
    pub fn measure(&mut self, x: &[f64]) -> [f64; N_MEASUREMENTS] {
        let tip: f64 = self.tip_shape.iter().zip(&x[1..]).map(|(a, b)| a * b).sum();
        let mut noise = || -> f64 { StandardNormal.sample(&mut self.rng) };
        [x[0] + self.std[0] * noise(), tip + self.std[1] * noise()]
    }
}

#[derive(Debug, Clone)]
struct Core<const NX: usize> {
    model: FlexibleLink,
    dt: f64,
    torque_var: f64,
    x: SVector<f64, NX>,
    p: SMatrix<f64, NX, NX>,
    h: SMatrix<f64, N_MEASUREMENTS, NX>,
    r: SMatrix<f64, N_MEASUREMENTS, N_MEASUREMENTS>,
    rk: Rk4,
    /// The ZOH's scaling, found once on the model at rest.
    balancing: Balancing<NX>,
    jac_a: [f64; MAX_STATES * MAX_STATES],
    jac_b: [f64; MAX_STATES],
    started: bool,
}

impl<const NX: usize> Core<NX> {
    fn new(model: FlexibleLink, cfg: &EstimatorConfig) -> Result<Self, ControlError> {
        // Choose the kernel now (it may read the environment), not in the first step.
        crate::numerics::kernel::Kernel::active();
        let p_coords = model.n_coords();
        let mut h = SMatrix::<f64, N_MEASUREMENTS, NX>::zeros();
        h[(0, 0)] = 1.0;
        for (i, m) in model.coefficients().modes.iter().enumerate() {
            h[(1, 1 + i)] = m.tip_shape;
        }
        let r = SMatrix::<f64, N_MEASUREMENTS, N_MEASUREMENTS>::from_diagonal(&SVector::<
            f64,
            N_MEASUREMENTS,
        >::new(
            cfg.theta_noise_rad.powi(2),
            cfg.tip_noise_m.powi(2),
        ));
        // The arm starts at rest (as every scenario's default initial state): the
        // filter starts at the first measured angle with zero deflection and rates, and
        // an uncertainty of the sensors' size. A loose start (large rate variance) makes
        // the first estimates jump, and the incremental MPC, which acts on
        // x(k) - x(k-1), answers a jump with a torque spike.
        let mut p = SMatrix::<f64, NX, NX>::zeros();
        for i in 0..NX {
            p[(i, i)] = if i == 0 {
                cfg.theta_noise_rad.powi(2)
            } else if i < p_coords {
                (cfg.tip_noise_m / model.coefficients().modes[i - 1].tip_shape.abs()).powi(2)
            } else {
                (cfg.theta_noise_rad / cfg.sample_time_s).powi(2).min(1e-4)
            };
        }
        Ok(Core {
            balancing: crate::control::linear::at_rest_balancing(&model),
            rk: Rk4::new(NX),
            model,
            dt: cfg.sample_time_s,
            torque_var: cfg.torque_noise_nm.powi(2),
            x: SVector::zeros(),
            p,
            h,
            r,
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
            + bd * bd.transpose() * self.torque_var;
        Ok(())
    }

    fn update(&mut self, y: [f64; N_MEASUREMENTS]) -> Result<(), ControlError> {
        let innovation = SVector::<f64, N_MEASUREMENTS>::from(y) - self.h * self.x;
        let s = self.h * self.p * self.h.transpose() + self.r;
        let s_inv = s.try_inverse().ok_or(ControlError::Estimator {
            reason: "the innovation covariance is singular",
        })?;
        let gain = self.p * self.h.transpose() * s_inv;
        self.x += gain * innovation;
        // Joseph form (I - KH) P (I - KH)' + K R K', each side applied through the
        // rank-2 structure of KH: (I - KH) X = X - K (H X), O(n^2) instead of O(n^3).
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

    /// One filter step: predict with the torque applied since the last call (none on
    /// the first), then correct with `y`.
    fn step(&mut self, y: [f64; N_MEASUREMENTS], applied: Option<f64>) -> Result<(), ControlError> {
        if !self.started {
            // Start at the measured angle, at rest, deflection on the first mode.
            self.x = SVector::zeros();
            self.x[0] = y[0];
            self.started = true;
        } else if let Some(u) = applied {
            self.predict(u)?;
        }
        self.update(y)
    }
}

// One variant per mode count, as for the AMPC; built once, so sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Dim {
    M1(Core<4>),
    M2(Core<6>),
    M3(Core<8>),
    M4(Core<10>),
    M5(Core<12>),
}

/// An extended Kalman filter on the controller's model.
#[derive(Debug, Clone)]
pub struct Ekf {
    dim: Dim,
}

impl Ekf {
    /// A filter on `model`, started at rest.
    pub fn new(model: FlexibleLink, cfg: &EstimatorConfig) -> Result<Self, ControlError> {
        cfg.validate()?;
        let dim = new_core!(model.n_modes(), model, cfg);
        Ok(Ekf { dim })
    }

    /// Correct with the measurement `y`, after predicting with the torque `applied`
    /// over the last sample.
    pub fn step(
        &mut self,
        y: [f64; N_MEASUREMENTS],
        applied: Option<f64>,
    ) -> Result<(), ControlError> {
        with_core!(&mut self.dim, c => c.step(y, applied))
    }

    /// The current estimate, in the model's state layout.
    pub fn estimate(&self) -> &[f64] {
        with_core!(&self.dim, c => c.x.as_slice())
    }

    /// Standard deviations of the estimate (square roots of the diagonal of `P`).
    pub fn std_dev(&self, out: &mut [f64]) {
        with_core!(&self.dim, c => {
            for (o, i) in out.iter_mut().zip(0..c.p.nrows()) {
                *o = c.p[(i, i)].max(0.0).sqrt();
            }
        })
    }
}

/// A controller fed by the EKF's estimate instead of the true state.
pub struct Observed<C> {
    inner: C,
    ekf: Ekf,
    sensors: Sensors,
    applied: Option<f64>,
}

impl<C: Controller> Observed<C> {
    /// `model` is the controller's model (the filter's), `plant` the true plant (the
    /// sensors').
    pub fn new(
        inner: C,
        model: FlexibleLink,
        plant: &FlexibleLink,
        cfg: &EstimatorConfig,
    ) -> Result<Self, ControlError> {
        Ok(Observed {
            inner,
            ekf: Ekf::new(model, cfg)?,
            sensors: Sensors::new(plant, cfg),
            applied: None,
        })
    }
}

impl<C: Controller> Controller for Observed<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let y = self.sensors.measure(x);
        self.ekf.step(y, self.applied)?;
        let cmd = self.inner.control(t_s, self.ekf.estimate())?;
        self.applied = Some(cmd.torque());
        Ok(cmd)
    }

    fn estimate(&self) -> Option<&[f64]> {
        Some(self.ekf.estimate())
    }
}
