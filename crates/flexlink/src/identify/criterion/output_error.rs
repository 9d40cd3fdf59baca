//! Output error: the model simulated over each window from its initial state (the
//! scenario's or estimated), the residuals the measurements' differences from the
//! simulation, their Jacobian from the sensitivity equations.

use nalgebra::{DMatrix, DVector};

use crate::identify::IdentifyError;
use crate::identify::problem::{Block, Segment, Setup, model_failed};
use crate::identify::sensitivity::{
    Perturbed, SensedPlant, Window, simulate, simulate_with_sensitivity,
};

/// Relative step of the forward differences of the right-hand side: a few times the
/// square root of the machine epsilon, where truncation (`~step`) and rounding
/// (`~eps / step`) errors balance; the derivatives are then good to about `1e-7`.
const RELATIVE_STEP: f64 = 1e-7;

/// The simulated measurements of window `s` from `x0`.
pub(super) fn predict_window(
    setup: &Setup,
    arm: &SensedPlant,
    s: &Segment,
    x0: &[f64],
    out: &mut [f64],
) -> Result<(), IdentifyError> {
    let (t, u) = (&setup.log.t[s.first..s.last], &setup.log.u[s.first..s.last]);
    simulate(arm, &Window { t, u, x0 }, out).map_err(model_failed)
}

/// The weighted residuals' Jacobian by the unknowns `z`, dense: the windows' blocks
/// (their sensitivities) laid side by side.
pub(super) fn jacobian(setup: &Setup, z: &[f64]) -> Result<DMatrix<f64>, IdentifyError> {
    let blocks = setup.blocks(z)?;
    let (p, n) = (setup.keys.len(), setup.n);
    let mut jac = DMatrix::zeros(setup.n_residuals(), setup.n_unknowns());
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

impl Setup<'_> {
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
}
