//! The least-squares problem Levenberg–Marquardt solves: parameters (scaled to order
//! one) and the windows' initial states in, weighted residuals `(y_hat - y) / sigma` out;
//! the model's measurements and their Jacobian are the criterion's (`criterion/`).

use std::cell::Cell;

use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use super::IdentifyError;
use super::log::ExperimentLog;
use super::sensitivity::SensedPlant;
use super::spec::Criterion;
use crate::scenario::FitKey;
use crate::scenario::Scenario;
use crate::sensors::MeasurementModel;

/// A residual a model that cannot be built or simulated gets: far beyond any real one,
/// so that the step to it is rejected and the trust region shrinks.
const REJECTED_RESIDUAL: f64 = 1e10;

/// The process noise the prediction-error filter assumes: the scenario's EKF's, or the
/// `[estimator]` default when the scenario's estimator is not an EKF.
fn torque_noise_nm(s: &Scenario) -> f64 {
    match s.estimator.as_ref().map(|e| &e.kind) {
        Some(crate::control::EstimatorKind::Ekf { torque_noise_nm }) => *torque_noise_nm,
        _ => crate::control::DEFAULT_TORQUE_NOISE_NM,
    }
}

/// One window of the log: its rows, and its initial state (fixed or estimated).
#[derive(Debug, Clone)]
pub struct Segment {
    /// First row.
    pub first: usize,
    /// One past the last row.
    pub last: usize,
    /// The initial state: the scenario's, or the estimate's start.
    pub x0: Vec<f64>,
    /// Whether the initial state is a parameter of the fit.
    pub estimated: bool,
}

/// Everything fixed during a fit.
pub struct Setup<'a> {
    /// The scenario's TOML, into which the parameters are written.
    pub table: &'a toml::Table,
    /// The scenario as given (for resolved defaults).
    pub scenario: &'a Scenario,
    /// The fitted keys.
    pub keys: &'a [FitKey],
    /// Their scales: a parameter is `z * scale`.
    pub scales: Vec<f64>,
    /// The log.
    pub log: &'a ExperimentLog,
    /// The windows.
    pub segments: Vec<Segment>,
    /// Per channel, the residual's weight `1 / sigma`.
    pub weights: Vec<f64>,
    /// The state dimension.
    pub n: usize,
    /// What is minimized.
    pub criterion: Criterion,
}

impl Setup<'_> {
    /// Number of unknowns: parameters, then each estimated window's initial state.
    pub fn n_unknowns(&self) -> usize {
        self.keys.len() + self.n * self.segments.iter().filter(|s| s.estimated).count()
    }

    /// Number of residuals.
    pub fn n_residuals(&self) -> usize {
        let m = self.weights.len();
        self.segments.iter().map(|s| (s.last - s.first) * m).sum()
    }

    /// The arm at parameter values `theta` (in the keys' units).
    pub fn arm(&self, theta: &[f64]) -> Result<SensedPlant, IdentifyError> {
        let mut table = self.table.clone();
        for (k, v) in self.keys.iter().zip(theta) {
            k.write(&mut table, *v, self.scenario)?;
        }
        let s = Scenario::from_table(table).map_err(IdentifyError::Scenario)?;
        let sensors = s.sensors().ok_or_else(|| IdentifyError::Spec {
            reason: "the scenario has no [sensors] channels".to_string(),
        })?;
        let channels = MeasurementModel::new(sensors, &s.plant);
        Ok(SensedPlant {
            torque_noise_nm: torque_noise_nm(&s),
            plant: s.plant,
            channels,
        })
    }

    /// Parameters (keys' units) and each segment's initial state from the unknowns `z`.
    pub fn unpack(&self, z: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let p = self.keys.len();
        let theta = (0..p).map(|j| z[j] * self.scales[j]).collect();
        let mut at = p;
        let x0 = self
            .segments
            .iter()
            .map(|s| {
                if s.estimated {
                    at += self.n;
                    z[at - self.n..at].to_vec()
                } else {
                    s.x0.clone()
                }
            })
            .collect();
        (theta, x0)
    }

    /// The unknowns at the start.
    pub fn start(&self, theta: &[f64]) -> Vec<f64> {
        let mut z: Vec<f64> = theta.iter().zip(&self.scales).map(|(t, s)| t / s).collect();
        for s in self.segments.iter().filter(|s| s.estimated) {
            z.extend_from_slice(&s.x0);
        }
        z
    }

    /// Weighted residuals of predictions `y_hat`.
    pub fn residuals_of(&self, y_hat: &[f64]) -> Vec<f64> {
        let m = self.weights.len();
        let mut r = Vec::with_capacity(y_hat.len());
        let mut at = 0;
        for s in &self.segments {
            for k in s.first..s.last {
                for c in 0..m {
                    r.push((y_hat[at] - self.log.channels[c][k]) * self.weights[c]);
                    at += 1;
                }
            }
        }
        r
    }
}

/// One window's share of the least-squares problem.
pub struct Block {
    /// Weighted residuals.
    pub r: DVector<f64>,
    /// Their derivatives by the (scaled) parameters.
    pub jt: DMatrix<f64>,
    /// By the window's initial state, when it is estimated.
    pub jx: Option<DMatrix<f64>>,
}

pub(super) fn model_failed(e: crate::model::ModelError) -> IdentifyError {
    IdentifyError::Model {
        reason: e.to_string(),
    }
}

/// The problem as the `levenberg-marquardt` crate sees it.
pub struct DenseFit<'a> {
    /// The fixed part.
    pub setup: &'a Setup<'a>,
    /// The current unknowns.
    pub z: DVector<f64>,
    /// Jacobians evaluated (one per accepted iteration).
    pub jacobians: Cell<usize>,
    /// Residual evaluations (one model simulation each; a Jacobian is one more, with
    /// its sensitivities).
    pub evaluations: Cell<usize>,
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for DenseFit<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, z: &DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.evaluations.set(self.evaluations.get() + 1);
        let (theta, x0) = self.setup.unpack(self.z.as_slice());
        let r = self
            .setup
            .arm(&theta)
            .and_then(|arm| self.setup.predict(&arm, &x0))
            .map(|y| self.setup.residuals_of(&y))
            .unwrap_or_else(|_| vec![REJECTED_RESIDUAL; self.setup.n_residuals()]);
        Some(DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobians.set(self.jacobians.get() + 1);
        self.setup.jacobian(self.z.as_slice()).ok()
    }
}
