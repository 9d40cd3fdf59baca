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

use super::output_constraint::OutputConstraint;
use crate::control::ControlError;
use crate::model::{FlexibleLink, MAX_STATES};

/// Where predicted outputs go: the QP's rows (or a test's record).
pub trait PredictionSink {
    /// The prediction instants of constraint `c`, ascending.
    fn instants(&self, c: usize) -> &[usize];
    /// Constraint `c` at its `k`-th instant predicts `z = free + coefficients . dU`.
    fn set_prediction(&mut self, c: usize, k: usize, free: f64, coefficients: &[f64]);
}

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
        Ok(Self::from_rows(rows, nc, max_instant))
    }

    /// For outputs `z = e' x`, one `e` per constraint.
    pub fn from_rows(rows: Vec<SVector<f64, NX>>, nc: usize, max_instant: usize) -> Self {
        let levels = (usize::BITS - max_instant.leading_zeros()) as usize;
        OutputPrediction {
            rows,
            powers: vec![SMatrix::zeros(); levels],
            sums: vec![SMatrix::zeros(); levels],
            window: vec![SVector::zeros(); nc + 1],
            coefficients: vec![0.0; nc],
        }
    }

    /// Fill the output rows of `qp` for the model `(ad, bd)` linearized at the measured
    /// state `x`, whose increment over the last sample is `dx`.
    pub fn predict(
        &mut self,
        ad: &SMatrix<f64, NX, NX>,
        bd: &SVector<f64, NX>,
        x: &SVector<f64, NX>,
        dx: &SVector<f64, NX>,
        qp: &mut impl PredictionSink,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Records every prediction.
    struct Record {
        instants: Vec<Vec<usize>>,
        got: Vec<(usize, usize, f64, Vec<f64>)>,
    }

    impl PredictionSink for Record {
        fn instants(&self, c: usize) -> &[usize] {
            &self.instants[c]
        }
        fn set_prediction(&mut self, c: usize, k: usize, free: f64, coefficients: &[f64]) {
            self.got.push((c, k, free, coefficients.to_vec()));
        }
    }

    /// The predicted output by brute force: simulate the increments sample by sample,
    /// once with dU = 0 (the free response) and once per unit move.
    fn simulate(
        ad: &SMatrix<f64, 3, 3>,
        bd: &SVector<f64, 3>,
        e: &SVector<f64, 3>,
        x: &SVector<f64, 3>,
        dx: &SVector<f64, 3>,
        du: &[f64],
        j: usize,
    ) -> f64 {
        let (mut x, mut dx) = (*x, *dx);
        for p in 0..j {
            dx = ad * dx + bd * du.get(p).copied().unwrap_or(0.0);
            x += dx;
        }
        e.dot(&x)
    }

    #[test]
    fn prediction_equals_sample_by_sample_simulation() {
        // A lightly damped oscillator plus an integrator (the structure of the link).
        let ad = SMatrix::<f64, 3, 3>::new(0.99, 0.05, 0.0, -0.3, 0.97, 0.0, 0.01, 0.0, 1.0);
        let bd = SVector::<f64, 3>::new(0.002, 0.04, 0.0001);
        let rows = vec![
            SVector::<f64, 3>::new(1.0, 0.0, 0.0),
            SVector::<f64, 3>::new(0.3, -1.2, 0.7),
        ];
        let x = SVector::<f64, 3>::new(0.2, -0.1, 1.0);
        let dx = SVector::<f64, 3>::new(0.01, 0.02, -0.003);
        let nc = 3;
        // Instants closer than nc, repeated bases, both ends, a large jump.
        let instants = vec![vec![1, 2, 3, 4, 9, 10, 64, 65, 333, 1000], vec![2, 700]];
        let mut prediction = OutputPrediction::from_rows(rows.clone(), nc, 1000);
        let mut record = Record {
            instants: instants.clone(),
            got: Vec::new(),
        };
        prediction.predict(&ad, &bd, &x, &dx, &mut record);
        assert_eq!(record.got.len(), 12);
        for (c, k, free, coefficients) in &record.got {
            let (e, j) = (&rows[*c], instants[*c][*k]);
            let want_free = simulate(&ad, &bd, e, &x, &dx, &[], j);
            // Doubling reorders sums of up to 1000 terms of size <= 1e2: 1e-11 relative.
            let tol = 1e-11 * (1.0 + want_free.abs());
            assert!(
                (free - want_free).abs() < tol,
                "c {c} j {j}: {free} vs {want_free}"
            );
            for i in 0..nc {
                let mut unit = vec![0.0; nc];
                unit[i] = 1.0;
                let want = simulate(&ad, &bd, e, &x, &dx, &unit, j) - want_free;
                let got = coefficients[i];
                assert!(
                    (got - want).abs() < 1e-11 * (1.0 + want.abs()),
                    "c {c} j {j} move {i}: {got} vs {want}"
                );
            }
        }
    }
}
