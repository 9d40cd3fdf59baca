//! The output-error least-squares problem Levenberg–Marquardt solves: parameters (scaled
//! to order one) and the windows' initial states in, weighted residuals `(y_hat - y) /
//! sigma` and their Jacobian out.

use std::cell::Cell;

use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use super::log::ExperimentLog;
use super::predictor::{Observed, predict_ahead};
use super::sensitivity::{Arm, Perturbed, Window, simulate, simulate_with_sensitivity};
use super::{Criterion, IdentifyError};
use crate::scenario::FitKey;
use crate::scenario::Scenario;
use crate::sensors::MeasurementModel;

/// A residual a model that cannot be built or simulated gets: far beyond any real one,
/// so that the step to it is rejected and the trust region shrinks.
const REJECTED_RESIDUAL: f64 = 1e10;

/// Relative step of the forward differences of the right-hand side: a few times the
/// square root of the machine epsilon, where truncation (`~step`) and rounding
/// (`~eps / step`) errors balance; the derivatives are then good to about `1e-7`.
const RELATIVE_STEP: f64 = 1e-7;

/// Step of the forward differences of whole predictions in the scaled parameters
/// (order one): about the square root of a long filter run's relative rounding noise
/// (a few hundred ulps, ~1e-13), where truncation (`~step`) and rounding
/// (`~noise / step`) balance.
const DIFFERENCE_STEP: f64 = 1e-6;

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
    pub fn arm(&self, theta: &[f64]) -> Result<Arm, IdentifyError> {
        let mut table = self.table.clone();
        for (k, v) in self.keys.iter().zip(theta) {
            k.write(&mut table, *v, self.scenario)?;
        }
        let s = Scenario::from_table(table).map_err(IdentifyError::Scenario)?;
        let sensors = s.sensors().ok_or_else(|| IdentifyError::Spec {
            reason: "the scenario has no [sensors] channels".to_string(),
        })?;
        let channels = MeasurementModel::new(sensors, &s.plant);
        Ok(Arm {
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

    /// The model's measurements of every segment, concatenated (rows × channels):
    /// simulated from the initial states `x0` (output error), or predicted through the
    /// filter (prediction error; `x0` unused).
    pub fn predict(&self, arm: &Arm, x0: &[Vec<f64>]) -> Result<Vec<f64>, IdentifyError> {
        let m = self.weights.len();
        let mut y = vec![0.0; self.n_residuals()];
        let mut at = 0;
        for (s, x0) in self.segments.iter().zip(x0) {
            let rows = s.last - s.first;
            let out = &mut y[at..at + rows * m];
            let (t, u) = (&self.log.t[s.first..s.last], &self.log.u[s.first..s.last]);
            match self.criterion {
                Criterion::OutputError => {
                    simulate(arm, &Window { t, u, x0 }, out).map_err(model_failed)?
                }
                Criterion::PredictionError { horizon } => {
                    let measured = Observed {
                        t,
                        u,
                        y: (0..m)
                            .map(|c| &self.log.channels[c][s.first..s.last])
                            .collect(),
                    };
                    predict_ahead(arm, horizon, &measured, out)?
                }
            }
            at += rows * m;
        }
        Ok(y)
    }

    /// The prediction-error Jacobian by forward differences of whole predictions in
    /// the scaled parameters (the filter's gain depends on them too, and has no
    /// sensitivity equations here), the columns in parallel.
    fn difference_jacobian(&self, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
        use rayon::prelude::*;
        let (theta, x0) = self.unpack(z);
        let base = self.residuals_of(&self.predict(&self.arm(&theta)?, &x0)?);
        let columns: Vec<Vec<f64>> = (0..theta.len())
            .into_par_iter()
            .map(|j| {
                // Upward, or downward for a parameter at an upper bound.
                let at = |h: f64| -> Result<Vec<f64>, IdentifyError> {
                    let mut moved = theta.clone();
                    moved[j] += h * self.scales[j];
                    let r = self.residuals_of(&self.predict(&self.arm(&moved)?, &x0)?);
                    Ok(r.iter().zip(&base).map(|(a, b)| (a - b) / h).collect())
                };
                let h = DIFFERENCE_STEP * z[j].abs().max(1.0);
                at(h).or_else(|_| at(-h))
            })
            .collect::<Result<_, _>>()?;
        Ok(DMatrix::from_fn(base.len(), theta.len(), |r, j| {
            columns[j][r]
        }))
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

    /// Per window, the weighted residuals at `z` and their derivatives by the
    /// parameters and (if estimated) by the window's initial state.
    pub fn blocks(&self, z: &[f64]) -> Result<Vec<Block>, IdentifyError> {
        let (theta, x0) = self.unpack(z);
        let arm = self.arm(&theta)?;
        let mut perturbed = Vec::with_capacity(theta.len());
        for j in 0..theta.len() {
            // Upward, or downward for a parameter at its upper bound (an efficiency
            // of 1): the difference quotient is the same derivative either way.
            let step = |delta: f64| {
                let mut moved = theta.clone();
                moved[j] += delta;
                self.arm(&moved).map(|plus| Perturbed {
                    plus,
                    minus: None,
                    delta,
                })
            };
            let delta = RELATIVE_STEP * self.scales[j];
            perturbed.push(step(delta).or_else(|_| step(-delta))?);
        }
        let (p, n, m) = (theta.len(), self.n, self.weights.len());
        let mut blocks = Vec::with_capacity(self.segments.len());
        for (s, x0) in self.segments.iter().zip(&x0) {
            let rows = (s.last - s.first) * m;
            let cols = p + if s.estimated { n } else { 0 };
            let w = Window {
                t: &self.log.t[s.first..s.last],
                u: &self.log.u[s.first..s.last],
                x0,
            };
            let mut y = vec![0.0; rows];
            let mut local = vec![0.0; rows * cols];
            simulate_with_sensitivity(&arm, &perturbed, s.estimated, &w, &mut y, &mut local)
                .map_err(model_failed)?;
            let weight = |r: usize| self.weights[r % m];
            let r = DVector::from_fn(rows, |r, _| {
                (y[r] - self.log.channels[r % m][s.first + r / m]) * weight(r)
            });
            let jt = DMatrix::from_fn(rows, p, |r, j| {
                local[r * cols + j] * weight(r) * self.scales[j]
            });
            let jx = s
                .estimated
                .then(|| DMatrix::from_fn(rows, n, |r, i| local[r * cols + p + i] * weight(r)));
            blocks.push(Block { r, jt, jx });
        }
        Ok(blocks)
    }

    /// The weighted residuals' Jacobian by the unknowns `z` (rows × unknowns), dense.
    pub fn jacobian(&self, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
        if let Criterion::PredictionError { .. } = self.criterion {
            return self.difference_jacobian(z);
        }
        let blocks = self.blocks(z)?;
        let (p, n) = (self.keys.len(), self.n);
        let mut jac = DMatrix::zeros(self.n_residuals(), self.n_unknowns());
        let (mut row0, mut col0) = (0, p);
        for b in &blocks {
            let rows = b.r.len();
            jac.view_mut((row0, 0), (rows, p)).copy_from(&b.jt);
            if let Some(jx) = &b.jx {
                jac.view_mut((row0, col0), (rows, n)).copy_from(jx);
                col0 += n;
            }
            row0 += rows;
        }
        Ok(jac)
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

fn model_failed(e: crate::model::ModelError) -> IdentifyError {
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
