//! An exact dense QP for the MPC move: `min 1/2 z' H z + g' z` subject to `A z <= b`,
//! `H` symmetric positive definite, by the dual active-set method of Goldfarb and Idnani
//! (*Math. Programming* 27, 1983; the method behind quadprog).
//!
//! It starts from the unconstrained minimum `-H^-1 g` and adds violated rows one at a
//! time, keeping the multipliers of the working set non-negative, so it needs no feasible
//! start: a problem whose rows cannot all hold (hard output bounds the plant cannot meet)
//! is detected exactly, as the row whose multiplier would grow without bound. The MPC's
//! move has a handful of variables, so each iteration solves its subproblem directly in
//! the range space of `H` (one Cholesky of `H` per solve, one of the small `A_W H^-1 A_W'`
//! per iteration). The result is the optimum to rounding: no interior-point tolerance.
//! All buffers are sized at construction: a solve allocates nothing.

use thiserror::Error;

use super::cholesky::{cholesky_in_place, cholesky_solve};

/// Why a QP has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum QpError {
    /// `H` is not numerically positive definite.
    #[error("the QP Hessian is not positive definite (pivot {pivot:e} at row {row})")]
    NotPositiveDefinite {
        /// Row of the failing Cholesky pivot.
        row: usize,
        /// The pivot.
        pivot: f64,
    },
    /// Constraint `row` cannot hold together with the rows already active.
    #[error("constraint {row} cannot be met together with the active constraints")]
    Infeasible {
        /// The row that could not be added.
        row: usize,
    },
    /// The iteration limit was reached (a cycling guard; not seen in practice).
    #[error("the active-set QP did not finish within {iterations} iterations")]
    Cycling {
        /// The limit.
        iterations: usize,
    },
    /// An input is NaN or infinite.
    #[error("the QP data are not finite")]
    NonFinite,
}

/// Workspace for QPs of `n` variables and `m` constraint rows.
#[derive(Debug, Clone)]
pub struct ActiveSetQp {
    n: usize,
    m: usize,
    /// Cholesky factor of `H`, row-major, lower triangle.
    chol: Vec<f64>,
    /// `H^-1 a_j` for the rows of the working set, one `n`-vector each.
    hinv_a: Vec<f64>,
    /// `A_W H^-1 A_W'`, factored in place.
    s: Vec<f64>,
    /// Rows of `A` in the working set, in order of entry, and their multipliers.
    working: Vec<usize>,
    lambda: Vec<f64>,
    in_working: Vec<bool>,
    /// Rows found in the span of the working set and satisfied to rounding: not added
    /// (they would make it dependent) until the working set loses a row.
    dependent: Vec<bool>,
    /// `H^-1 a_p` of the row being added, the primal direction and the dual one.
    hinv_ap: Vec<f64>,
    direction: Vec<f64>,
    dual: Vec<f64>,
    /// Scratch for the span test.
    proj: Vec<f64>,
    /// Multipliers of all rows at the last solution (0 for inactive rows).
    multipliers: Vec<f64>,
    /// Iterations of the last solve.
    pub iterations: usize,
}

impl ActiveSetQp {
    /// A workspace for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        ActiveSetQp {
            n,
            m,
            chol: vec![0.0; n * n],
            hinv_a: vec![0.0; n * n],
            s: vec![0.0; n * n],
            working: Vec::with_capacity(n),
            lambda: Vec::with_capacity(n),
            in_working: vec![false; m],
            dependent: vec![false; m],
            hinv_ap: vec![0.0; n],
            direction: vec![0.0; n],
            dual: vec![0.0; n],
            proj: vec![0.0; n],
            multipliers: vec![0.0; m],
            iterations: 0,
        }
    }

    /// Whether row `i` was in the optimal active set of the last solve.
    pub fn is_active(&self, i: usize) -> bool {
        self.multipliers[i] > 0.0 || self.in_working[i]
    }

    /// The rows of the working set when the last solve ended (for an infeasible problem:
    /// the rows the failing one conflicts with).
    pub fn working_set(&self) -> &[usize] {
        &self.working
    }

    /// The multiplier of row `i` at the last solution (0 if inactive).
    pub fn multiplier(&self, i: usize) -> f64 {
        self.multipliers[i]
    }

    /// Solve into `z`. `h` is row-major `n x n`, `a` row-major `m x n`; rows with
    /// `b_i = +inf` never bind.
    pub fn solve(
        &mut self,
        h: &[f64],
        g: &[f64],
        a: &[f64],
        b: &[f64],
        z: &mut [f64],
    ) -> Result<(), QpError> {
        let (n, m) = (self.n, self.m);
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&h[..n * n]) && finite(&g[..n]) && finite(&a[..m * n])) {
            return Err(QpError::NonFinite);
        }
        if b[..m].iter().any(|v| v.is_nan() || *v == f64::NEG_INFINITY) {
            return Err(QpError::NonFinite);
        }
        self.chol[..n * n].copy_from_slice(&h[..n * n]);
        cholesky_in_place(&mut self.chol, n)
            .map_err(|(row, pivot)| QpError::NotPositiveDefinite { row, pivot })?;
        // The unconstrained minimum.
        for (zi, gi) in z.iter_mut().zip(g) {
            *zi = -gi;
        }
        cholesky_solve(&self.chol, n, z);
        self.working.clear();
        self.lambda.clear();
        self.in_working.iter_mut().for_each(|w| *w = false);
        self.dependent.iter_mut().for_each(|w| *w = false);
        self.multipliers.iter_mut().for_each(|v| *v = 0.0);
        let max_iterations = 10 * (n + m) + 10;
        // The row being added and its multiplier so far.
        let mut adding: Option<(usize, f64)> = None;
        for iteration in 0..max_iterations {
            self.iterations = iteration;
            let (p, lambda_p) = match adding {
                Some(pair) => pair,
                None => match self.most_violated(a, b, z) {
                    None => {
                        for (&row, &l) in self.working.iter().zip(&self.lambda) {
                            self.multipliers[row] = l;
                        }
                        return Ok(());
                    }
                    Some(p) => (p, 0.0),
                },
            };
            let row_p = &a[p * n..(p + 1) * n];
            self.directions(a, row_p);
            // Full step: the length that makes row p hold with equality; infinite when
            // row p is (numerically) in the span of the working rows.
            let curvature = dot(row_p, &self.direction);
            let violation = dot(row_p, z) - b[p];
            let reach = dot(row_p, &self.hinv_ap);
            // Small curvature in H's metric can also come from a disparity of scales in H
            // (a slack weighted 1e13 against moves weighted 1e3): then ask Euclidean
            // geometry whether row p really lies in the working rows' span.
            let independent = curvature > 1e-12 * reach
                || (curvature > 0.0 && self.span_residual(a, row_p) > 1e-9);
            let full = if independent && self.working.len() < n {
                violation.max(0.0) / curvature
            } else {
                f64::INFINITY
            };
            // Partial step: the length at which a working multiplier reaches zero.
            let (mut partial, mut dropped) = (f64::INFINITY, usize::MAX);
            for (j, (&l, &r)) in self.lambda.iter().zip(&self.dual).enumerate() {
                if r > 0.0 && l / r < partial {
                    partial = l / r;
                    dropped = j;
                }
            }
            let step = full.min(partial);
            if step == f64::INFINITY {
                // Row p is a combination of the working rows, which hold with equality:
                // its violation is theirs, i.e. rounding, unless the rows contradict.
                let size = row_p.iter().map(|v| v.abs()).sum::<f64>()
                    * z.iter().fold(0.0f64, |acc, v| acc.max(v.abs()))
                    + b[p].abs();
                if violation <= 1e-9 * size {
                    self.dependent[p] = true;
                    adding = None;
                    continue;
                }
                return Err(QpError::Infeasible { row: p });
            }
            if full < f64::INFINITY {
                for (zi, di) in z.iter_mut().zip(&self.direction) {
                    *zi -= step * di;
                }
            }
            for (l, r) in self.lambda.iter_mut().zip(&self.dual) {
                *l -= step * r;
            }
            let lambda_p = lambda_p + step;
            if full <= partial {
                self.enter(p, lambda_p, a);
                adding = None;
            } else {
                self.leave(dropped);
                adding = Some((p, lambda_p));
            }
        }
        Err(QpError::Cycling {
            iterations: max_iterations,
        })
    }

    /// The row violated most, relative to its size, beyond rounding; `None` if all hold.
    fn most_violated(&self, a: &[f64], b: &[f64], z: &[f64]) -> Option<usize> {
        let n = self.n;
        let z_size = z.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..self.m {
            if self.in_working[i] || self.dependent[i] || b[i] == f64::INFINITY {
                continue;
            }
            let row = &a[i * n..(i + 1) * n];
            let row_size = row.iter().map(|v| v.abs()).sum::<f64>();
            let excess = dot(row, z) - b[i];
            // Rounding of the product a_i' z and of b_i.
            let tolerance = 4.0 * f64::EPSILON * (row_size * z_size + b[i].abs());
            if excess > tolerance {
                // A zero row that fails cannot be mended by any z: it comes first.
                let scaled = excess / row_size.max(f64::MIN_POSITIVE);
                if worst.is_none_or(|(_, w)| scaled > w) {
                    worst = Some((i, scaled));
                }
            }
        }
        worst.map(|(i, _)| i)
    }

    /// For the row `a_p` to add: `hinv_ap = H^-1 a_p`, the dual direction
    /// `dual = S^-1 A_W H^-1 a_p` (`S = A_W H^-1 A_W'`) and the primal direction
    /// `direction = H^-1 a_p - H^-1 A_W' dual`, along which `a_p' z` decreases.
    fn directions(&mut self, a: &[f64], row_p: &[f64]) {
        let (n, k) = (self.n, self.working.len());
        self.hinv_ap.copy_from_slice(row_p);
        cholesky_solve(&self.chol, n, &mut self.hinv_ap);
        for i in 0..k {
            let ai = &a[self.working[i] * n..(self.working[i] + 1) * n];
            for j in 0..k {
                self.s[i * k + j] = dot(ai, &self.hinv_a[j * n..(j + 1) * n]);
            }
            self.dual[i] = dot(ai, &self.hinv_ap);
        }
        if k > 0 {
            // The working rows are independent (a row enters only with a positive
            // curvature, i.e. outside their span), so S is positive definite; should
            // rounding say otherwise, the leading rows still give a valid direction.
            let _ = cholesky_in_place(&mut self.s[..k * k], k);
            cholesky_solve(&self.s[..k * k], k, &mut self.dual[..k]);
        }
        for r in 0..n {
            let mut d = self.hinv_ap[r];
            for j in 0..k {
                d -= self.dual[j] * self.hinv_a[j * n + r];
            }
            self.direction[r] = d;
        }
    }

    /// `|a_p - P a_p| / |a_p|` with `P` the Euclidean projection on the working rows'
    /// span (0: row p is a combination of them). Uses `s` and `proj` as scratch.
    fn span_residual(&mut self, a: &[f64], row_p: &[f64]) -> f64 {
        let (n, k) = (self.n, self.working.len());
        let size = dot(row_p, row_p).sqrt();
        if k == 0 || size == 0.0 {
            return 1.0;
        }
        for i in 0..k {
            let ai = &a[self.working[i] * n..(self.working[i] + 1) * n];
            for j in 0..k {
                self.s[i * k + j] = dot(ai, &a[self.working[j] * n..(self.working[j] + 1) * n]);
            }
            self.proj[i] = dot(ai, row_p);
        }
        if cholesky_in_place(&mut self.s[..k * k], k).is_err() {
            return 1.0;
        }
        cholesky_solve(&self.s[..k * k], k, &mut self.proj[..k]);
        let mut residual = 0.0;
        for c in 0..n {
            let mut v = row_p[c];
            for i in 0..k {
                v -= self.proj[i] * a[self.working[i] * n + c];
            }
            residual += v * v;
        }
        residual.sqrt() / size
    }

    fn enter(&mut self, p: usize, lambda_p: f64, a: &[f64]) {
        let (n, k) = (self.n, self.working.len());
        let col = &mut self.hinv_a[k * n..(k + 1) * n];
        col.copy_from_slice(&a[p * n..(p + 1) * n]);
        cholesky_solve(&self.chol, n, col);
        self.working.push(p);
        self.lambda.push(lambda_p);
        self.in_working[p] = true;
    }

    fn leave(&mut self, j: usize) {
        let n = self.n;
        self.dependent.iter_mut().for_each(|d| *d = false);
        self.in_working[self.working[j]] = false;
        self.working.remove(j);
        self.lambda.remove(j);
        self.hinv_a.copy_within((j + 1) * n.., j * n);
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_constrained_quadratic_lands_on_the_corner() {
        // min 1/2 |z - (3, 3)|^2 s.t. z <= 1 (both): z = (1, 1), multipliers 2.
        let h = [1.0, 0.0, 0.0, 1.0];
        let g = [-3.0, -3.0];
        let a = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0]; // the third row duplicates the first
        let b = [1.0, 1.0, 1.0];
        let mut qp = ActiveSetQp::new(2, 3);
        let mut z = [0.0, 0.0];
        qp.solve(&h, &g, &a, &b, &mut z).unwrap();
        assert_eq!(z, [1.0, 1.0]);
        // The duplicate row shares the multiplier 2 of the first: their sum is 2.
        let shared = qp.multiplier(0) + qp.multiplier(2);
        assert!((shared - 2.0).abs() < 1e-15 && (qp.multiplier(1) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn an_inactive_constraint_leaves_the_unconstrained_minimum() {
        let h = [2.0, 0.5, 0.5, 1.0];
        let g = [-1.0, 0.5];
        let a = [1.0, 1.0];
        let b = [1e22];
        let mut qp = ActiveSetQp::new(2, 1);
        let mut z = [0.0, 0.0];
        qp.solve(&h, &g, &a, &b, &mut z).unwrap();
        // H z = -g = (1, -0.5) by Cramer's rule, det H = 1.75.
        let want = [1.25 / 1.75, -1.5 / 1.75];
        assert!((z[0] - want[0]).abs() < 1e-15 && (z[1] - want[1]).abs() < 1e-15);
        assert!(!qp.is_active(0));
    }

    #[test]
    fn contradicting_rows_are_infeasible() {
        // z <= -1 and -z <= -1 (z >= 1): no point satisfies both.
        let mut qp = ActiveSetQp::new(1, 2);
        let mut z = [0.0];
        let got = qp.solve(&[1.0], &[0.0], &[1.0, -1.0], &[-1.0, -1.0], &mut z);
        assert!(matches!(got, Err(QpError::Infeasible { .. })), "{got:?}");
    }

    #[test]
    fn bad_data_is_an_error() {
        let mut qp = ActiveSetQp::new(1, 1);
        let mut z = [0.0];
        assert_eq!(
            qp.solve(&[f64::NAN], &[0.0], &[1.0], &[1.0], &mut z),
            Err(QpError::NonFinite)
        );
        assert!(matches!(
            qp.solve(&[-1.0], &[0.0], &[1.0], &[1.0], &mut z),
            Err(QpError::NotPositiveDefinite { .. })
        ));
    }
}
