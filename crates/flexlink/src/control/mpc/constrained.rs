//! The constrained MPC move: torque and rate limits over the control horizon and bounds
//! on predicted outputs over the prediction horizon, solved exactly as one small QP by
//! the dual active-set method of [`crate::numerics`].
//!
//! With `H`, `g` from the horizon sums, the move minimizes `1/2 dU' H dU + g' dU` subject to
//! `u_min <= u(k-1) + sum_{l<=i} dU_l <= u_max` and `|dU_i| <= du_max` for every move
//! `i < Nc`, and `min <= z(k+j) <= max` at each constrained instant `j` of each output
//! constraint (rows filled every sample by [`super::prediction`]). A soft output
//! constraint adds one slack `eps >= 0`, shared by its instants and bounds, costing
//! `penalty * (eps + eps^2 / 2)`. Without active constraints the solution is the
//! unconstrained move, exactly: limits that cannot bind (`u_max_nm = 1e22`) behave like no
//! limits.

use super::output_constraint::OutputConstraint;
use super::prediction::PredictionSink;
use crate::control::{ControlError, config_error};
use crate::numerics::{ActiveSetQp, QpError};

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

    /// The limits as text in the input's `unit`, e.g. `-2.5 <= u_nom <= 2.5 N m,
    /// |du| <= 0.1 N m per sample`.
    pub fn describe(&self, unit: &str) -> String {
        let torque = match (self.u_min_nm, self.u_max_nm) {
            (Some(lo), Some(hi)) => Some(format!("{lo:?} <= u_nom <= {hi:?} {unit}")),
            (Some(lo), None) => Some(format!("u_nom >= {lo:?} {unit}")),
            (None, Some(hi)) => Some(format!("u_nom <= {hi:?} {unit}")),
            (None, None) => None,
        };
        let rate = self
            .du_max_nm
            .map(|d| format!("|du_nom| <= {d:?} {unit} per sample"));
        let parts: Vec<String> = torque.into_iter().chain(rate).collect();
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join(", ")
        }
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
    /// `z(k+j) - eps_c <= max` of constraint `c` at its instant `j`.
    OutputMax { c: usize, j: usize },
    /// `-z(k+j) - eps_c <= -min`.
    OutputMin { c: usize, j: usize },
    /// `-eps_c <= 0`.
    Slack(usize),
}

impl Row {
    /// Coefficient of move `l` in an input row (output rows are filled per sample).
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
    /// Variables: the `nc` moves, then one slack per soft output constraint.
    nv: usize,
    limits: InputConstraints,
    constraints: Vec<OutputConstraint>,
    /// Per output constraint: its prediction instants and its first row.
    instants: Vec<Vec<usize>>,
    first_row: Vec<usize>,
    rows: Vec<Row>,
    /// The rows' coefficients, row-major `rows x nv`.
    a: Vec<f64>,
    b: Vec<f64>,
    h: Vec<f64>,
    g: Vec<f64>,
    z: Vec<f64>,
    qp: ActiveSetQp,
    largest_slack: f64,
}

impl ConstrainedMove {
    /// The QP for `nc` moves under input `limits` (no output constraints).
    pub fn new(nc: usize, limits: InputConstraints) -> Result<Self, ControlError> {
        Self::with_outputs(nc, limits, &[], nc, 1.0)
    }

    /// The QP for `nc` moves under input `limits` and output `constraints` over the
    /// prediction horizon `np`; a soft constraint without a penalty of its own gets
    /// `default_penalty`.
    pub fn with_outputs(
        nc: usize,
        limits: InputConstraints,
        constraints: &[OutputConstraint],
        np: usize,
        default_penalty: f64,
    ) -> Result<Self, ControlError> {
        limits.validate()?;
        super::output_constraint::validate_all(constraints, np)?;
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
        let mut nv = nc;
        let (mut instants, mut first_row, mut slack_of) = (vec![], vec![], vec![]);
        for (c, constraint) in constraints.iter().enumerate() {
            let js = constraint.resolve_instants(np);
            first_row.push(rows.len());
            for j in 0..js.len() {
                if constraint.max.is_some() {
                    rows.push(Row::OutputMax { c, j });
                }
                if constraint.min.is_some() {
                    rows.push(Row::OutputMin { c, j });
                }
            }
            instants.push(js);
            slack_of.push(constraint.soft.then(|| {
                rows.push(Row::Slack(c));
                nv += 1;
                nv - 1
            }));
        }
        let m = rows.len();
        let mut a = vec![0.0; m * nv];
        for (r, row) in rows.iter().enumerate() {
            for l in 0..nc {
                a[r * nv + l] = row.coefficient(l);
            }
            let slack = match *row {
                Row::OutputMax { c, .. } | Row::OutputMin { c, .. } | Row::Slack(c) => slack_of[c],
                _ => None,
            };
            if let Some(s) = slack {
                a[r * nv + s] = -1.0;
            }
        }
        let mut h = vec![0.0; nv * nv];
        let mut g = vec![0.0; nv];
        for (constraint, slack) in constraints.iter().zip(&slack_of) {
            if let Some(s) = *slack {
                let penalty = constraint.penalty.unwrap_or(default_penalty);
                h[s * nv + s] = penalty;
                g[s] = penalty;
            }
        }
        Ok(ConstrainedMove {
            nc,
            nv,
            limits,
            constraints: constraints.to_vec(),
            instants,
            first_row,
            a,
            b: vec![0.0; m],
            h,
            g,
            z: vec![0.0; nv],
            qp: ActiveSetQp::new(nv, m),
            rows,
            largest_slack: 0.0,
        })
    }

    /// Whether any constraint was binding at the last move.
    pub fn any_active(&self) -> bool {
        self.rows
            .iter()
            .enumerate()
            .any(|(i, row)| !matches!(row, Row::Slack(_)) && self.qp.is_active(i))
    }

    /// The largest slack of the last move (0 without soft output constraints).
    pub fn largest_slack(&self) -> f64 {
        self.largest_slack
    }

    /// The largest multiplier of output constraint `c`'s rows at the last move: a soft
    /// constraint whose penalty exceeds the sum of these equals the hard one.
    pub fn multiplier_sum(&self, c: usize) -> f64 {
        self.rows
            .iter()
            .enumerate()
            .filter(|(_, row)| {
                matches!(row, Row::OutputMax { c: rc, .. } | Row::OutputMin { c: rc, .. } if *rc == c)
            })
            .map(|(i, _)| self.qp.multiplier(i))
            .sum()
    }

    /// The next torque for Hessian `h` (row-major `nc x nc`), gradient `g` and the
    /// previous torque `u_prev`: `u_prev` plus the exact QP optimum's first move, inside
    /// the torque limits to the last bit. Output rows must be set for this sample.
    pub fn next_torque(&mut self, h: &[f64], g: &[f64], u_prev: f64) -> Result<f64, ControlError> {
        let (nc, nv) = (self.nc, self.nv);
        let (lo, hi, rate) = (
            self.limits.u_min_nm.unwrap_or(f64::NEG_INFINITY),
            self.limits.u_max_nm.unwrap_or(f64::INFINITY),
            self.limits.du_max_nm.unwrap_or(f64::INFINITY),
        );
        for (b, row) in self.b.iter_mut().zip(&self.rows) {
            match row {
                // The previous torque is inside the limits (clamped below).
                Row::Upper(_) => *b = (hi - u_prev).max(0.0),
                Row::Lower(_) => *b = (u_prev - lo).max(0.0),
                Row::RateUp(_) | Row::RateDown(_) => *b = rate,
                Row::Slack(_) => *b = 0.0,
                Row::OutputMax { .. } | Row::OutputMin { .. } => {}
            }
        }
        for i in 0..nc {
            self.h[i * nv..i * nv + nc].copy_from_slice(&h[i * nc..(i + 1) * nc]);
        }
        self.g[..nc].copy_from_slice(&g[..nc]);
        let solved = self
            .qp
            .solve(&self.h, &self.g, &self.a, &self.b, &mut self.z);
        solved.map_err(|e| match e {
            QpError::NotPositiveDefinite { row, pivot } => ControlError::Hessian { row, pivot },
            QpError::NonFinite => ControlError::NonFinite { what: "QP data" },
            QpError::Infeasible { row } => ControlError::Infeasible {
                constraint: self.describe(row),
                conflicting: self
                    .qp
                    .working_set()
                    .iter()
                    .map(|&r| self.describe(r))
                    .collect::<Vec<_>>()
                    .join(", "),
            },
            status => ControlError::Qp { status },
        })?;
        self.largest_slack = self.z[nc..].iter().fold(0.0f64, |m, v| m.max(*v));
        let du = self.z[0].clamp(-rate, rate);
        Ok((u_prev + du).clamp(lo, hi))
    }

    /// A row in the user's words.
    fn describe(&self, row: usize) -> String {
        let limit = |key: &str, i: usize| format!("`ampc.{key}` at move {}", i + 1);
        match self.rows[row] {
            Row::Upper(i) => limit("u_max_nm", i),
            Row::Lower(i) => limit("u_min_nm", i),
            Row::RateUp(i) | Row::RateDown(i) => limit("du_max_nm", i),
            Row::OutputMax { c, j } | Row::OutputMin { c, j } => format!(
                "`ampc.constraint[{c}]` ({}) at prediction sample {}",
                self.constraints[c].describe(),
                self.instants[c][j]
            ),
            Row::Slack(c) => format!("the slack of `ampc.constraint[{c}]`"),
        }
    }
}

impl PredictionSink for ConstrainedMove {
    fn instants(&self, c: usize) -> &[usize] {
        &self.instants[c]
    }

    /// Set the rows of output constraint `c` at its `k`-th instant from the predicted
    /// output `z = free + sum_i coefficients[i] dU_i`.
    fn set_prediction(&mut self, c: usize, k: usize, free: f64, coefficients: &[f64]) {
        let constraint = &self.constraints[c];
        let per_instant = constraint.max.is_some() as usize + constraint.min.is_some() as usize;
        let mut r = self.first_row[c] + k * per_instant;
        let nv = self.nv;
        if let Some(hi) = constraint.max {
            self.a[r * nv..r * nv + self.nc].copy_from_slice(&coefficients[..self.nc]);
            self.b[r] = hi - free;
            r += 1;
        }
        if let Some(lo) = constraint.min {
            for (a, m) in self.a[r * nv..r * nv + self.nc]
                .iter_mut()
                .zip(coefficients)
            {
                *a = -m;
            }
            self.b[r] = free - lo;
        }
    }
}
