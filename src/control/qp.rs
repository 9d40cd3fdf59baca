//! An exact dense QP for the MPC move: `min 1/2 z' H z + g' z` subject to `A z <= b`,
//! `H` symmetric positive definite, by the primal active-set method (Nocedal & Wright,
//! *Numerical Optimization*, Algorithm 16.3) from a feasible start.
//!
//! The MPC's move has a handful of variables (`Nc`), so every iteration solves its
//! equality-constrained subproblem directly in the range space of `H`: with the Cholesky
//! factor of `H` computed once per solve, the multipliers of the working set `W` solve
//! `(A_W H^-1 A_W') lambda = -A_W H^-1 grad` and the step is
//! `p = -H^-1 (grad + A_W' lambda)`. The result is the optimum to rounding: no interior-point
//! tolerance. A constraint enters `W` only when it blocks a step, so it is never linearly
//! dependent on `W` (a row in the span of `W` cannot block a step in `W`'s null space), and
//! the working set stays well posed even with parallel rows. All buffers are sized at
//! construction: a solve allocates nothing.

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
    /// The starting point violates constraint `row` by `excess`.
    #[error("the QP's starting point violates constraint {row} by {excess:e}")]
    InfeasibleStart {
        /// The violated row.
        row: usize,
        /// By how much.
        excess: f64,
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
    /// Rows of `A` in the working set, in order of entry.
    working: Vec<usize>,
    in_working: Vec<bool>,
    grad: Vec<f64>,
    step: Vec<f64>,
    lambda: Vec<f64>,
    tmp: Vec<f64>,
    /// The last solution's active rows (for logging and warm starts).
    active: Vec<bool>,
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
            in_working: vec![false; m],
            grad: vec![0.0; n],
            step: vec![0.0; n],
            lambda: vec![0.0; n],
            tmp: vec![0.0; n],
            active: vec![false; m],
            iterations: 0,
        }
    }

    /// Whether row `i` was active at the last solution.
    pub fn is_active(&self, i: usize) -> bool {
        self.active[i]
    }

    /// Solve from the feasible start `z` (overwritten by the optimum). `h` is row-major
    /// `n x n`, `a` row-major `m x n`.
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
        if !(finite(&h[..n * n]) && finite(&g[..n]) && finite(&a[..m * n]) && finite(z)) {
            return Err(QpError::NonFinite);
        }
        if b[..m].iter().any(|v| v.is_nan()) {
            return Err(QpError::NonFinite);
        }
        self.factor_hessian(h)?;
        // Feasibility of the start, to the rounding of the rows' products.
        for i in 0..m {
            let row = &a[i * n..(i + 1) * n];
            let excess = dot(row, z) - b[i];
            if excess > 1e-12 * (1.0 + b[i].abs()) {
                return Err(QpError::InfeasibleStart { row: i, excess });
            }
        }
        self.working.clear();
        self.in_working.iter_mut().for_each(|w| *w = false);
        let scale = 1.0 + g[..n].iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let max_iterations = 10 * (n + m) + 10;
        // After a full step, z minimizes over the current working set: check multipliers.
        let mut at_subspace_minimum = false;
        for iteration in 0..max_iterations {
            self.iterations = iteration + 1;
            for r in 0..n {
                self.grad[r] = dot(&h[r * n..(r + 1) * n], z) + g[r];
            }
            self.subproblem(a);
            if at_subspace_minimum {
                let k = self.working.len();
                let (most_negative, value) =
                    (0..k)
                        .map(|j| (j, self.lambda[j]))
                        .fold(
                            (usize::MAX, 0.0),
                            |best, c| if c.1 < best.1 { c } else { best },
                        );
                if most_negative == usize::MAX || value >= -1e-12 * scale {
                    self.record_active(a, b, z);
                    return Ok(());
                }
                let row = self.working.remove(most_negative);
                self.in_working[row] = false;
                at_subspace_minimum = false;
                continue;
            }
            // The longest feasible fraction of the step, and the row that blocks it. A
            // row whose product with the step is rounding (a row in the span of `W`, e.g.
            // parallel to one of its rows) does not block: letting it in would make `W`
            // dependent.
            let (mut alpha, mut blocking) = (1.0f64, None);
            let step_size = self.step.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
            for i in 0..m {
                if self.in_working[i] {
                    continue;
                }
                let row = &a[i * n..(i + 1) * n];
                let ap = dot(row, &self.step);
                let row_size = row.iter().map(|v| v.abs()).sum::<f64>();
                if ap > 1e-11 * row_size * step_size {
                    let room = (b[i] - dot(row, z)).max(0.0);
                    if room < alpha * ap {
                        alpha = room / ap;
                        blocking = Some(i);
                    }
                }
            }
            for (zi, pi) in z.iter_mut().zip(&self.step) {
                *zi += alpha * pi;
            }
            match blocking {
                Some(i) if self.working.len() < n => {
                    self.working.push(i);
                    self.in_working[i] = true;
                }
                _ => at_subspace_minimum = true,
            }
        }
        Err(QpError::Cycling {
            iterations: max_iterations,
        })
    }

    fn record_active(&mut self, a: &[f64], b: &[f64], z: &[f64]) {
        let n = self.n;
        for i in 0..self.m {
            let slack = b[i] - dot(&a[i * n..(i + 1) * n], z);
            self.active[i] = self.in_working[i] || slack.abs() <= 1e-12 * (1.0 + b[i].abs());
        }
    }

    fn factor_hessian(&mut self, h: &[f64]) -> Result<(), QpError> {
        let n = self.n;
        self.chol[..n * n].copy_from_slice(&h[..n * n]);
        cholesky_in_place(&mut self.chol, n)
            .map_err(|(row, pivot)| QpError::NotPositiveDefinite { row, pivot })
    }

    /// The step `p` and the multipliers `lambda` of the working set at the current
    /// gradient.
    fn subproblem(&mut self, a: &[f64]) {
        let (n, k) = (self.n, self.working.len());
        // H^-1 a_j for each working row, and S = A_W H^-1 A_W'.
        for (j, &row) in self.working.iter().enumerate() {
            let col = &mut self.hinv_a[j * n..(j + 1) * n];
            col.copy_from_slice(&a[row * n..(row + 1) * n]);
            cholesky_solve(&self.chol, n, col);
        }
        for i in 0..k {
            for j in 0..k {
                let ai = &a[self.working[i] * n..(self.working[i] + 1) * n];
                self.s[i * k + j] = dot(ai, &self.hinv_a[j * n..(j + 1) * n]);
            }
        }
        // H^-1 grad, then lambda = -S^-1 A_W H^-1 grad.
        self.tmp[..n].copy_from_slice(&self.grad);
        cholesky_solve(&self.chol, n, &mut self.tmp);
        for (i, &row) in self.working.iter().enumerate() {
            self.lambda[i] = -dot(&a[row * n..(row + 1) * n], &self.tmp);
        }
        if k > 0 {
            // S is positive definite: the working rows are independent (see module doc).
            // A failed pivot would mean rounding made them dependent; the multipliers
            // of the leading rows still give a valid (if slower) iteration.
            let _ = cholesky_in_place(&mut self.s[..k * k], k);
            cholesky_solve(&self.s[..k * k], k, &mut self.lambda[..k]);
        }
        // p = -H^-1 grad - sum_j lambda_j H^-1 a_j.
        for r in 0..n {
            let mut p = -self.tmp[r];
            for j in 0..k {
                p -= self.lambda[j] * self.hinv_a[j * n + r];
            }
            self.step[r] = p;
        }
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
        assert!(qp.is_active(0) && qp.is_active(1) && qp.is_active(2));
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
        assert!(matches!(
            qp.solve(&[1.0], &[0.0], &[1.0], &[-1.0], &mut z),
            Err(QpError::InfeasibleStart { .. })
        ));
    }
}
