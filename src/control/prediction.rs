//! Predicted constrained outputs at a few instants of the horizon, as linear functions of
//! the moves: `z(k+j) = free_j + sum_i m_{j,i} dU_i`, for the constraint rows of the QP.
//!
//! In the incremental model `dx(k+p) = Ad dx(k+p-1) + Bd du(k+p-1)` and the output
//! `z = e' x` accumulates the increments, so with `l_s = sum_{p=1..s} (Ad')^p e`:
//!
//! ```text
//! free_j  = e' x(k) + l_j' dx(k)
//! m_{j,i} = (e + l_{j-1-i})' Bd          (i < min(j, Nc); 0 otherwise)
//! ```
//!
//! `l_s` for any `s` comes from a doubling table `P_b = Ad^(2^b)`,
//! `S_b = sum_{p=1..2^b} Ad^p` (`l_{s+2^b} = P_b' l_s + S_b' e`), built once per sample in
//! `2 log2(max j)` small products; each instant then costs a few matrix-vector products.

use nalgebra::{SMatrix, SVector};

use super::ControlError;
use super::constrained::ConstrainedMove;
use super::output_constraint::OutputConstraint;
use crate::model::{FlexibleLink, MAX_STATES};

/// Workspace of the output prediction for `NX` states; sized once.
#[derive(Debug, Clone)]
pub struct OutputPrediction<const NX: usize> {
    /// `e` of each constraint.
    rows: Vec<SVector<f64, NX>>,
    /// `P_b = Ad^(2^b)` and `S_b = sum_{p=1..2^b} Ad^p`.
    powers: Vec<SMatrix<f64, NX, NX>>,
    sums: Vec<SMatrix<f64, NX, NX>>,
    /// `l_s` for the `Nc + 1` samples up to one instant.
    window: Vec<SVector<f64, NX>>,
    coefficients: Vec<f64>,
}

impl<const NX: usize> OutputPrediction<NX> {
    /// For `constraints` on `model`'s outputs, `nc` moves and instants up to `max_instant`.
    pub fn new(
        model: &FlexibleLink,
        constraints: &[OutputConstraint],
        nc: usize,
        max_instant: usize,
    ) -> Result<Self, ControlError> {
        let mut rows = Vec::with_capacity(constraints.len());
        let mut row = [0.0; MAX_STATES];
        for (i, c) in constraints.iter().enumerate() {
            c.output
                .row(model, &mut row[..NX], &format!("constraint[{i}].output"))?;
            rows.push(SVector::from_column_slice(&row[..NX]));
        }
        let levels = (usize::BITS - max_instant.leading_zeros()) as usize;
        Ok(OutputPrediction {
            rows,
            powers: vec![SMatrix::zeros(); levels],
            sums: vec![SMatrix::zeros(); levels],
            window: vec![SVector::zeros(); nc + 1],
            coefficients: vec![0.0; nc],
        })
    }

    /// Fill the output rows of `qp` for the model `(ad, bd)` linearized at the measured
    /// state `x`, whose increment over the last sample is `dx`.
    pub fn predict(
        &mut self,
        ad: &SMatrix<f64, NX, NX>,
        bd: &SVector<f64, NX>,
        x: &SVector<f64, NX>,
        dx: &SVector<f64, NX>,
        qp: &mut ConstrainedMove,
    ) {
        if let Some(first) = self.powers.first_mut() {
            *first = *ad;
            self.sums[0] = *ad;
        }
        for b in 1..self.powers.len() {
            let (p, s) = (self.powers[b - 1], self.sums[b - 1]);
            self.sums[b] = s + p * s;
            self.powers[b] = p * p;
        }
        let nc = self.coefficients.len();
        for (c, e) in self.rows.iter().enumerate() {
            let now = e.dot(x);
            let (mut at, mut l) = (0usize, SVector::<f64, NX>::zeros());
            for k in 0..qp.instants(c).len() {
                let j = qp.instants(c)[k];
                let base = j.saturating_sub(nc);
                if base < at {
                    (at, l) = (0, SVector::zeros());
                }
                let mut jump = base - at;
                let mut b = 0;
                while jump > 0 {
                    if jump & 1 == 1 {
                        l = self.powers[b].tr_mul(&l) + self.sums[b].tr_mul(e);
                    }
                    jump >>= 1;
                    b += 1;
                }
                self.window[0] = l;
                for t in 1..=j - base {
                    self.window[t] = ad.tr_mul(&(self.window[t - 1] + e));
                }
                (at, l) = (j, self.window[j - base]);
                for (i, m) in self.coefficients.iter_mut().enumerate() {
                    *m = if i < j {
                        (e + self.window[j - 1 - i - base]).dot(bd)
                    } else {
                        0.0
                    };
                }
                qp.set_prediction(c, k, now + l.dot(dx), &self.coefficients);
            }
        }
    }
}
