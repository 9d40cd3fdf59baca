//! Input constraints on the MPC move: torque limits and rate limits over the control
//! horizon, solved exactly as a small QP by the active-set method of [`super::qp`].
//!
//! With `H`, `g` from the horizon sums, the move minimizes `1/2 dU' H dU + g' dU` subject to
//! `u_min <= u(k-1) + sum_{l<=i} dU_l <= u_max` and `|dU_i| <= du_max` for every move
//! `i < Nc`. Without active constraints the solution is the unconstrained move, exactly:
//! limits that cannot bind (`u_max_nm = 1e22`) behave like no limits.

use super::qp::{ActiveSetQp, QpError};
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
    /// No limit at all.
    pub fn is_empty(&self) -> bool {
        self.u_min_nm.is_none() && self.u_max_nm.is_none() && self.du_max_nm.is_none()
    }

    /// Finite limits, `u_min <= 0 <= u_max`, `u_min < u_max`, a positive rate limit.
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

/// The QP of the constrained first move; all buffers sized once.
#[derive(Debug, Clone)]
pub struct ConstrainedMove {
    nc: usize,
    limits: InputConstraints,
    rows: Vec<Row>,
    /// The rows' coefficients, row-major `rows x nc` (fixed for the controller's life).
    a: Vec<f64>,
    b: Vec<f64>,
    z: Vec<f64>,
    qp: ActiveSetQp,
}

impl ConstrainedMove {
    /// The QP for `nc` moves under `limits`.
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
        let a = rows
            .iter()
            .flat_map(|row| (0..nc).map(move |l| row.coefficient(l)))
            .collect();
        Ok(ConstrainedMove {
            nc,
            limits,
            rows,
            a,
            b: vec![0.0; m],
            z: vec![0.0; nc],
            qp: ActiveSetQp::new(nc, m),
        })
    }

    /// Whether any limit was binding at the last move.
    pub fn any_active(&self) -> bool {
        (0..self.rows.len()).any(|i| self.qp.is_active(i))
    }

    /// The next torque for Hessian `h` (row-major `nc x nc`), gradient `g` and the
    /// previous torque `u_prev`: `u_prev` plus the exact QP optimum's first move, inside
    /// the torque limits to the last bit.
    pub fn next_torque(&mut self, h: &[f64], g: &[f64], u_prev: f64) -> Result<f64, ControlError> {
        let (lo, hi, rate) = (
            self.limits.u_min_nm.unwrap_or(f64::NEG_INFINITY),
            self.limits.u_max_nm.unwrap_or(f64::INFINITY),
            self.limits.du_max_nm.unwrap_or(f64::INFINITY),
        );
        // The previous torque is feasible (clamped below), so dU = 0 is a feasible start.
        for (b, row) in self.b.iter_mut().zip(&self.rows) {
            *b = match row {
                Row::Upper(_) => (hi - u_prev).max(0.0),
                Row::Lower(_) => (u_prev - lo).max(0.0),
                Row::RateUp(_) | Row::RateDown(_) => rate,
            };
        }
        self.z.iter_mut().for_each(|v| *v = 0.0);
        self.qp
            .solve(
                &h[..self.nc * self.nc],
                &g[..self.nc],
                &self.a,
                &self.b,
                &mut self.z,
            )
            .map_err(|e| match e {
                QpError::NotPositiveDefinite { row, pivot } => ControlError::Hessian { row, pivot },
                QpError::NonFinite => ControlError::NonFinite { what: "QP data" },
                other => ControlError::Qp {
                    status: other.to_string(),
                },
            })?;
        let du = self.z[0].clamp(-rate, rate);
        Ok((u_prev + du).clamp(lo, hi))
    }
}
