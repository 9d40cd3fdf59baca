//! Input constraints on the MPC move: torque limits and rate limits over the control
//! horizon, solved as a small QP with clarabel.
//!
//! With `H`, `g` from the horizon sums, the move minimizes `1/2 dU' H dU + g' dU` subject to
//! `u_min <= u(k-1) + sum_{l<=i} dU_l <= u_max` and `|dU_i| <= du_max` for every move
//! `i < Nc`. Without active constraints the solution is the unconstrained move. The QP
//! is Jacobi-scaled here (`y = D dU`, `D = sqrt(diag H)`), because the Hessian's entries
//! range from 1e1 to 1e7 with the horizon; clarabel's own equilibration is off so that
//! the solver built once can be updated in place every step.

use std::iter::zip;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use super::{ControlError, config_error};

/// Limits on the nominal torque `u_nom` and its increments. `None`: no limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputConstraints {
    /// Lower torque limit (N m).
    pub u_min_nm: Option<f64>,
    /// Upper torque limit (N m).
    pub u_max_nm: Option<f64>,
    /// Largest change of torque per sample (N m).
    pub du_max_nm: Option<f64>,
}

impl InputConstraints {
    pub fn is_empty(&self) -> bool {
        self.u_min_nm.is_none() && self.u_max_nm.is_none() && self.du_max_nm.is_none()
    }

    pub fn validate(&self) -> Result<(), ControlError> {
        for (field, v) in [
            ("u_min_nm", self.u_min_nm),
            ("u_max_nm", self.u_max_nm),
            ("du_max_nm", self.du_max_nm),
        ] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(config_error(field, format!("must be finite, got {v:?}")));
            }
        }
        if let Some(lo) = self.u_min_nm
            && lo > 0.0
        {
            return Err(config_error(
                "u_min_nm",
                format!("must not exceed 0: the controller starts from u = 0, got {lo:?}"),
            ));
        }
        if let Some(hi) = self.u_max_nm
            && hi < 0.0
        {
            return Err(config_error(
                "u_max_nm",
                format!("must not be below 0: the controller starts from u = 0, got {hi:?}"),
            ));
        }
        if let (Some(lo), Some(hi)) = (self.u_min_nm, self.u_max_nm)
            && lo >= hi
        {
            return Err(config_error(
                "u_max_nm",
                format!("must exceed u_min_nm = {lo:?}, got {hi:?}"),
            ));
        }
        if let Some(d) = self.du_max_nm
            && d <= 0.0
        {
            return Err(config_error(
                "du_max_nm",
                format!("must be positive, got {d:?}"),
            ));
        }
        Ok(())
    }
}

/// Which kind each constraint row is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    /// `sum_{l<=i} dU_l <= u_max - u_prev`.
    Upper(usize),
    /// `-sum_{l<=i} dU_l <= u_prev - u_min`.
    Lower(usize),
    /// `dU_i <= du_max`.
    RateUp(usize),
    /// `-dU_i <= du_max`.
    RateDown(usize),
}

impl Row {
    /// Coefficient of move `l` in this row.
    fn coefficient(&self, l: usize) -> f64 {
        match *self {
            Row::Upper(i) if l <= i => 1.0,
            Row::Lower(i) if l <= i => -1.0,
            Row::RateUp(i) if l == i => 1.0,
            Row::RateDown(i) if l == i => -1.0,
            _ => 0.0,
        }
    }
}

/// A persistent QP for the constrained first move; all buffers sized once.
pub struct ConstrainedMove {
    nc: usize,
    limits: InputConstraints,
    rows: Vec<Row>,
    solver: DefaultSolver<f64>,
    /// Structural nonzeros of the upper triangle of `P`, column by column.
    p_values: Vec<f64>,
    /// Structural nonzeros of `A`, column by column, and the row each belongs to.
    a_values: Vec<f64>,
    a_rows: Vec<usize>,
    q: Vec<f64>,
    b: Vec<f64>,
    scale: Vec<f64>,
    /// `0, 1, 2, ...`: the positions updated in place.
    index: Vec<usize>,
}

impl std::fmt::Debug for ConstrainedMove {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConstrainedMove")
            .field("nc", &self.nc)
            .field("limits", &self.limits)
            .finish_non_exhaustive()
    }
}

impl Clone for ConstrainedMove {
    fn clone(&self) -> Self {
        ConstrainedMove::new(self.nc, self.limits).expect("a valid QP stays valid")
    }
}

impl ConstrainedMove {
    pub fn new(nc: usize, limits: InputConstraints) -> Result<Self, ControlError> {
        limits.validate()?;
        let mut rows = Vec::new();
        for i in 0..nc {
            if limits.u_max_nm.is_some() {
                rows.push(Row::Upper(i));
            }
            if limits.u_min_nm.is_some() {
                rows.push(Row::Lower(i));
            }
            if limits.du_max_nm.is_some() {
                rows.push(Row::RateUp(i));
                rows.push(Row::RateDown(i));
            }
        }
        let m = rows.len();
        // P: dense upper triangle, kept structurally even where a value is zero.
        let (mut p_col, mut p_row) = (vec![0], Vec::new());
        for j in 0..nc {
            p_row.extend(0..=j);
            p_col.push(p_row.len());
        }
        let p_values: Vec<f64> = (0..nc)
            .flat_map(|j| (0..=j).map(move |i| if i == j { 1.0 } else { 0.0 }))
            .collect();
        // A: the nonzero pattern of the rows, fixed for the controller's lifetime.
        let (mut a_col, mut a_rows, mut a_values) = (vec![0], Vec::new(), Vec::new());
        for l in 0..nc {
            for (r, row) in rows.iter().enumerate() {
                let v = row.coefficient(l);
                if v != 0.0 {
                    a_rows.push(r);
                    a_values.push(v);
                }
            }
            a_col.push(a_rows.len());
        }
        let (p_len, a_len) = (p_values.len(), a_values.len());
        let p = CscMatrix::new(nc, nc, p_col, p_row, p_values.clone());
        let a = CscMatrix::new(m, nc, a_col, a_rows.clone(), a_values.clone());
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(false)
            .build()
            .map_err(|e| ControlError::Qp {
                status: format!("settings rejected: {e}"),
            })?;
        let q = vec![0.0; nc];
        let b = vec![1.0; m];
        let solver =
            DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(m)], settings).map_err(|e| {
                ControlError::Qp {
                    status: format!("setup failed: {e}"),
                }
            })?;
        Ok(ConstrainedMove {
            nc,
            limits,
            rows,
            solver,
            p_values,
            a_values,
            a_rows,
            q,
            b,
            scale: vec![1.0; nc],
            index: (0..p_len.max(a_len).max(m).max(nc)).collect(),
        })
    }

    /// The first move for Hessian `h` (row-major `nc x nc`), gradient `g` and the
    /// previous torque `u_prev`.
    pub fn first_move(&mut self, h: &[f64], g: &[f64], u_prev: f64) -> Result<f64, ControlError> {
        let nc = self.nc;
        for i in 0..nc {
            let d = h[i * nc + i];
            if !(d.is_finite() && d > 0.0) {
                return Err(ControlError::Hessian { row: i, pivot: d });
            }
            self.scale[i] = d.sqrt();
        }
        let mut k = 0;
        for j in 0..nc {
            for i in 0..=j {
                self.p_values[k] = h[i * nc + j] / (self.scale[i] * self.scale[j]);
                k += 1;
            }
            self.q[j] = g[j] / self.scale[j];
        }
        // Columns of A are moves: divide by that move's scale.
        let mut k = 0;
        for l in 0..nc {
            let end = k + self.rows.iter().filter(|r| r.coefficient(l) != 0.0).count();
            while k < end {
                let row = self.rows[self.a_rows[k]];
                self.a_values[k] = row.coefficient(l) / self.scale[l];
                k += 1;
            }
        }
        let (lo, hi, rate) = (
            self.limits.u_min_nm.unwrap_or(f64::NEG_INFINITY),
            self.limits.u_max_nm.unwrap_or(f64::INFINITY),
            self.limits.du_max_nm.unwrap_or(f64::INFINITY),
        );
        for (b, row) in self.b.iter_mut().zip(&self.rows) {
            *b = match row {
                Row::Upper(_) => hi - u_prev,
                Row::Lower(_) => u_prev - lo,
                Row::RateUp(_) | Row::RateDown(_) => rate,
            };
        }
        let update = |e: clarabel::solver::DataUpdateError| ControlError::Qp {
            status: e.to_string(),
        };
        // (index, value) pairs: clarabel's in-place update for values held elsewhere.
        let all = &self.index;
        self.solver
            .update_P(&zip(&all[..self.p_values.len()], &self.p_values))
            .map_err(update)?;
        self.solver
            .update_A(&zip(&all[..self.a_values.len()], &self.a_values))
            .map_err(update)?;
        self.solver
            .update_q(&zip(&all[..self.q.len()], &self.q))
            .map_err(update)?;
        self.solver
            .update_b(&zip(&all[..self.b.len()], &self.b))
            .map_err(update)?;
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                Ok(self.solver.solution.x[0] / self.scale[0])
            }
            status => Err(ControlError::Qp {
                status: format!("{status:?}"),
            }),
        }
    }
}
