//! Adaptive MPC with in-loop linearization (the paper's Sec. 3).
//!
//! At every sample: linearize `f(x) + g(x) u` at the measured state and the previous
//! nominal control, discretize, form the incremental model
//! `xa = [x(k) - x(k-1); y(k)]`, `Aa = [[A, 0], [C A, I]]`, `Ba = [B; C B]`,
//! `y = [theta, q_1]`, and apply the first move of
//! `dU = (Phi' Qbar Phi + Rbar)^-1 Phi' Qbar (Rs - F xa)` (Eq. 26; Eq. 23's missing
//! `Qbar` in the Hessian is a typo). The horizon sums never build `Phi` or `F`
//! (see [`super::horizon`]).

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::constrained::{ConstrainedMove, InputConstraints};
use super::horizon::{FastHorizon, dense_hessian_gradient};
use super::output_constraint::{OutputConstraint, validate_all};
use super::prediction::{OutputPrediction, PredictionSink};
use crate::control::Output;
use crate::control::linear::at_rest_balancing;
use crate::control::{Command, ControlError, Controller, config_error, scenario_config_error};
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::Discretization;
use crate::numerics::kernel::{KernelWork, dispatch};
pub use flexlink_core::ampc::incremental_model;
use flexlink_core::ampc::{
    AmpcError, AmpcSpec, Augmented, Increments, Linearization, MAX_SPEC_MOVES, augment,
};

/// Largest accepted prediction horizon: far beyond any use (20 000 samples is 20 s), and
/// small enough that the horizon sums stay finite for a marginally stable model (the
/// core's, whose binary doubling is sized for it).
pub use flexlink_core::horizon::MAX_NP;
/// Largest prediction horizon for the dense baseline, whose memory grows with `Np`.
pub const MAX_NP_DENSE: usize = 100_000;
/// Largest control horizon (the move is an `Nc x Nc` problem, solved every sample).
pub const MAX_NC: usize = 200;

/// Number of predicted outputs (the paper: `theta` and the first modal coordinate).
pub const N_OUTPUTS: usize = 2;

/// How the horizon sums are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum HorizonMethod {
    /// Doubling and recurrences, O(log Np) work, O(Nc) memory.
    #[default]
    Fast,
    /// Dense `Phi` and `F`, O(Np) work and memory: the textbook baseline.
    Dense,
}

/// AMPC tuning (the paper's Table 2 by default, with `Np = 2000`).
#[derive(Debug, Clone, PartialEq)]
pub struct AmpcConfig {
    /// Prediction horizon (samples).
    pub np: usize,
    /// Control horizon (samples), `1 <= nc <= np`.
    pub nc: usize,
    /// Output error weights `Q = diag(q_theta, q_q1)`.
    pub q_weights: [f64; N_OUTPUTS],
    /// Input increment weights: one value for every move, or one per move.
    pub r_weights: Vec<f64>,
    /// How the linearized model is discretized.
    pub discretization: Discretization,
    /// How the horizon sums are computed.
    pub horizon: HorizonMethod,
    /// Sample time (s).
    pub sample_time_s: f64,
    /// The predicted outputs, `[theta, q1]` in the paper.
    pub outputs: [Output; N_OUTPUTS],
    /// Setpoints of the outputs, `[theta_ref (rad), q_ref]` in the paper.
    pub reference: [f64; N_OUTPUTS],
    /// Limits on `u_nom` and its increments; none by default (the paper's MPC).
    pub constraints: InputConstraints,
    /// Bounds on predicted outputs over the horizon; none by default.
    pub output_constraints: Vec<OutputConstraint>,
    /// Corner frequency (Hz) of a first-order filter between the move and the plant,
    /// which the prediction includes (`[controller] command_filter_hz`); none by default.
    pub command_filter_hz: Option<f64>,
}

impl Default for AmpcConfig {
    fn default() -> Self {
        AmpcConfig {
            np: 2000,
            nc: 2,
            q_weights: [10.0, 5000.0],
            r_weights: vec![10.0],
            discretization: Discretization::Zoh,
            horizon: HorizonMethod::Fast,
            sample_time_s: 0.001,
            outputs: [Output::Theta, Output::Mode(1)],
            reference: [std::f64::consts::FRAC_PI_2, 0.0],
            constraints: InputConstraints::default(),
            output_constraints: Vec::new(),
            command_filter_hz: None,
        }
    }
}

fn positive(field: &str, v: f64) -> Result<(), ControlError> {
    if !v.is_finite() || v <= 0.0 {
        return Err(config_error(
            field,
            format!("must be a positive finite number, got {v:?}"),
        ));
    }
    Ok(())
}

impl AmpcConfig {
    /// Check every setting; the error names the TOML key.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.nc == 0 {
            return Err(config_error("nc", "control horizon must be at least 1"));
        }
        if self.nc > MAX_NC {
            return Err(config_error(
                "nc",
                format!("control horizon {} exceeds the limit {MAX_NC}", self.nc),
            ));
        }
        let np_limit = match self.horizon {
            HorizonMethod::Fast => MAX_NP,
            HorizonMethod::Dense => MAX_NP_DENSE,
        };
        if self.np > np_limit {
            return Err(config_error(
                "np",
                format!(
                    "prediction horizon {} exceeds the limit {np_limit} for horizon = {:?}",
                    self.np, self.horizon
                ),
            ));
        }
        if self.np < self.nc {
            return Err(config_error(
                "np",
                format!(
                    "prediction horizon {} must be at least the control horizon nc = {}",
                    self.np, self.nc
                ),
            ));
        }
        for (i, q) in self.q_weights.iter().enumerate() {
            positive(&format!("q_weights[{i}]"), *q)?;
        }
        if self.r_weights.len() != 1 && self.r_weights.len() != self.nc {
            return Err(config_error(
                "r_weight",
                format!(
                    "give one weight or nc = {} weights, got {}",
                    self.nc,
                    self.r_weights.len()
                ),
            ));
        }
        for (i, r) in self.r_weights.iter().enumerate() {
            positive(&format!("r_weight[{i}]"), *r)?;
        }
        if !(self.sample_time_s.is_finite() && self.sample_time_s > 0.0) {
            return Err(scenario_config_error(
                "step_s",
                format!(
                    "must be a positive finite number, got {:?}",
                    self.sample_time_s
                ),
            ));
        }
        self.constraints.validate()?;
        validate_all(&self.output_constraints, self.np)?;
        self.validate_command_filter()?;
        for (i, v) in self.reference.iter().enumerate() {
            if !v.is_finite() {
                return Err(scenario_config_error(
                    ["reference.theta_rad", "reference.q"][i],
                    "must be finite",
                ));
            }
        }
        Ok(())
    }

    /// A command filter below the Nyquist frequency, without output constraints (whose
    /// prediction does not carry the filter's state).
    fn validate_command_filter(&self) -> Result<(), ControlError> {
        let Some(hz) = self.command_filter_hz else {
            return Ok(());
        };
        let key = "controller.command_filter_hz";
        let nyquist = 0.5 / self.sample_time_s;
        if !(hz.is_finite() && hz > 0.0 && hz <= nyquist) {
            return Err(scenario_config_error(
                key,
                format!(
                    "must be a positive frequency up to the Nyquist frequency {nyquist} Hz \
                     of step_s = {} s, got {hz:?}",
                    self.sample_time_s
                ),
            ));
        }
        if !self.output_constraints.is_empty() {
            return Err(scenario_config_error(
                key,
                "cannot be combined with [[ampc.constraint]] yet: the constrained \
                 outputs' prediction does not include the filter",
            ));
        }
        Ok(())
    }

    /// The command filter's pole `a` in `u(k) = a u(k-1) + (1 - a) v(k)`: the exact
    /// sampling of `1 / (1 + s / (2 pi f))` (0 without a filter: `u = v`).
    pub fn command_filter_pole(&self) -> f64 {
        self.command_filter_hz.map_or(0.0, |hz| {
            (-2.0 * std::f64::consts::PI * hz * self.sample_time_s).exp()
        })
    }

    /// The slack weight of a soft output constraint without a `penalty` of its own.
    pub fn default_slack_penalty(&self) -> f64 {
        let largest = self
            .q_weights
            .iter()
            .chain(&self.r_weights)
            .fold(0.0f64, |m, w| m.max(*w));
        super::output_constraint::PENALTY_FACTOR * largest
    }

    /// One weight per move.
    fn per_move_r(&self) -> Vec<f64> {
        if self.r_weights.len() == 1 {
            vec![self.r_weights[0]; self.nc]
        } else {
            self.r_weights.clone()
        }
    }
}

/// The AMPC for `NX` model states, `NZ` predicted states (`NX`, or `NX + 1` with the
/// command filter's state) and `NA = NZ + 2` augmented states.
#[derive(Debug, Clone)]
struct Core<const NX: usize, const NZ: usize, const NA: usize> {
    model: FlexibleLink,
    cfg: AmpcConfig,
    r: Vec<f64>,
    horizon: FastHorizon<NA>,
    /// The QP for the move when constraints are configured.
    constrained: Option<ConstrainedMove>,
    /// The predicted constrained outputs, with output constraints.
    prediction: Option<OutputPrediction<NX>>,
    w: SMatrix<f64, NA, NA>,
    /// What the core's step linearizes with: `model`'s equations, the ZOH's scaling
    /// (found once on the model at rest), the output rows, the setpoints, the filter.
    lin: Linearization<NX, NZ, f64>,
    /// The last sample's state and commands.
    memory: Increments<NZ, f64>,
}

impl<const NX: usize, const NZ: usize, const NA: usize> Core<NX, NZ, NA> {
    fn new(model: FlexibleLink, cfg: AmpcConfig) -> Result<Self, ControlError> {
        assert_eq!(model.n_states(), NX);
        assert_eq!(NZ, NX + cfg.command_filter_hz.is_some() as usize);
        assert_eq!(NA, NZ + N_OUTPUTS);
        // Choose the kernel now (it may read the environment), not in the first step.
        crate::numerics::kernel::Kernel::active();
        let mut w = SMatrix::<f64, NA, NA>::zeros();
        for (o, q) in cfg.q_weights.iter().enumerate() {
            w[(NZ + o, NZ + o)] = *q;
        }
        let mut c_z = SMatrix::<f64, N_OUTPUTS, NZ>::zeros();
        let mut row = [0.0; MAX_STATES];
        for (o, output) in cfg.outputs.iter().enumerate() {
            output.row(&model, &mut row[..NX], "outputs")?;
            for j in 0..NX {
                c_z[(o, j)] = row[j];
            }
        }
        let outputs = &cfg.output_constraints;
        let constrained = if cfg.constraints.is_empty() && outputs.is_empty() {
            None
        } else {
            Some(ConstrainedMove::with_outputs(
                cfg.nc,
                cfg.constraints,
                outputs,
                cfg.np,
                cfg.default_slack_penalty(),
            )?)
        };
        let prediction = match &constrained {
            Some(qp) if !outputs.is_empty() => {
                let last = (0..outputs.len())
                    .filter_map(|c| qp.instants(c).last().copied())
                    .max()
                    .unwrap_or(1);
                Some(OutputPrediction::new(&model, outputs, cfg.nc, last)?)
            }
            _ => None,
        };
        let lin = Linearization {
            link: *model.dynamics_numbers(),
            balancing: at_rest_balancing(&model),
            c_z,
            reference: cfg.reference,
            sample_time_s: cfg.sample_time_s,
            discretization: cfg.discretization,
            filter_pole: cfg.command_filter_pole(),
        };
        Ok(Core {
            lin,
            memory: Increments::default(),
            model,
            r: cfg.per_move_r(),
            horizon: FastHorizon::new(cfg.nc),
            constrained,
            prediction,
            w,
            cfg,
        })
    }

    /// The core's augmented incremental model at the measured state `x`, in the active
    /// kernel's copy.
    fn augmented(&mut self, x: &[f64]) -> Result<Augmented<NX, NA, f64>, ControlError> {
        struct Augment<'a, const NX: usize, const NZ: usize, const NA: usize> {
            lin: &'a Linearization<NX, NZ, f64>,
            memory: &'a mut Increments<NZ, f64>,
            x: &'a [f64],
        }
        impl<const NX: usize, const NZ: usize, const NA: usize> KernelWork for Augment<'_, NX, NZ, NA> {
            type Output = Result<Augmented<NX, NA, f64>, AmpcError>;
            #[inline(always)]
            fn run<const FMA: bool>(self) -> Self::Output {
                augment::<NX, NZ, NA, FMA, f64>(self.lin, self.memory, self.x)
            }
        }
        Ok(dispatch(Augment::<NX, NZ, NA> {
            lin: &self.lin,
            memory: &mut self.memory,
            x,
        })?)
    }

    /// See [`Ampc::core_spec`].
    fn core_spec(&self) -> Result<AmpcSpec<f64>, ControlError> {
        let unsupported = |key: &str| config_error(key, "the no_std core has no such step yet");
        if !self.cfg.constraints.is_empty() {
            return Err(unsupported("ampc.u_min_nm, u_max_nm, du_max_nm"));
        }
        if !self.cfg.output_constraints.is_empty() {
            return Err(unsupported("ampc.constraint"));
        }
        if self.cfg.horizon != HorizonMethod::Fast {
            return Err(unsupported("ampc.horizon"));
        }
        let nc = self.r.len();
        if nc > MAX_SPEC_MOVES {
            return Err(config_error(
                "ampc.nc",
                format!("the no_std core takes at most {MAX_SPEC_MOVES} moves, got {nc}"),
            ));
        }
        let mut r_weights = [0.0; MAX_SPEC_MOVES];
        r_weights[..nc].copy_from_slice(&self.r);
        let mut outputs = [[0.0; MAX_STATES]; N_OUTPUTS];
        for (o, row) in outputs.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate().take(NX) {
                *v = self.lin.c_z[(o, j)];
            }
        }
        Ok(AmpcSpec {
            link: self.lin.link,
            outputs,
            reference: self.lin.reference,
            q_weights: self.cfg.q_weights,
            r_weights,
            nc,
            np: self.cfg.np,
            sample_time_s: self.lin.sample_time_s,
            discretization: self.lin.discretization,
            filter_pole: self.lin.filter_pole,
        })
    }

    /// See [`Ampc::linear_feedback`].
    fn linear_feedback(&self, x: &[f64]) -> Result<LinearFeedback, ControlError> {
        let mut probe = self.clone();
        probe.memory = Increments::default();
        let Augmented { aa, ba, .. } = probe.augmented(x)?;
        let mut gain = DVector::zeros(NA);
        for j in 0..NA {
            let unit = SVector::<f64, NA>::from_fn(|i, _| (i == j) as u8 as f64);
            match self.cfg.horizon {
                HorizonMethod::Fast => probe.horizon.assemble_incremental::<NZ>(
                    &aa,
                    &ba,
                    &probe.w,
                    &probe.r,
                    &unit,
                    self.cfg.np,
                ),
                HorizonMethod::Dense => {
                    dense_assemble(&aa, &ba, &self.cfg, &probe.r, &unit, &mut probe.horizon)
                }
            }
            gain[j] = -probe.horizon.first_move()?;
        }
        Ok(LinearFeedback {
            a: DMatrix::from_column_slice(NA, NA, aa.as_slice()),
            b: DVector::from_column_slice(ba.as_slice()),
            gain,
        })
    }

    fn step(&mut self, x: &[f64]) -> Result<f64, ControlError> {
        let Augmented {
            aa,
            ba,
            xa,
            ad,
            bd,
            x,
            dx,
        } = self.augmented(x)?;
        match self.cfg.horizon {
            HorizonMethod::Fast => self.horizon.assemble_incremental::<NZ>(
                &aa,
                &ba,
                &self.w,
                &self.r,
                &xa,
                self.cfg.np,
            ),
            HorizonMethod::Dense => {
                dense_assemble(&aa, &ba, &self.cfg, &self.r, &xa, &mut self.horizon)
            }
        }
        let v = match &mut self.constrained {
            Some(qp) => {
                if let Some(prediction) = &mut self.prediction {
                    prediction.predict(&ad, &bd, &x, &dx, qp);
                }
                let u_prev = self.memory.u_prev;
                qp.next_torque(&self.horizon.hessian, &self.horizon.gradient, u_prev)?
            }
            None => self.memory.u_prev + self.horizon.first_move()?,
        };
        Ok(self.memory.apply(v, self.lin.filter_pole)?)
    }
}

/// The unconstrained AMPC's first move as a linear law (see [`Ampc::linear_feedback`]).
#[derive(Debug, Clone)]
pub struct LinearFeedback {
    /// The incremental model `Aa` (`[x(k) - x(k-1); y(k) - r]`).
    pub a: DMatrix<f64>,
    /// Its input vector `Ba` (the move `dU`).
    pub b: DVector<f64>,
    /// `dU_0 = -gain' xa`.
    pub gain: DVector<f64>,
}

/// The textbook dense construction (allocates; baseline only), into the same buffers
/// as the fast path.
fn dense_assemble<const NA: usize>(
    aa: &SMatrix<f64, NA, NA>,
    ba: &SVector<f64, NA>,
    cfg: &AmpcConfig,
    r: &[f64],
    xa: &SVector<f64, NA>,
    out: &mut FastHorizon<NA>,
) {
    let nx = NA - N_OUTPUTS;
    let a = DMatrix::from_column_slice(NA, NA, aa.as_slice());
    let b = DVector::from_column_slice(ba.as_slice());
    let c = DMatrix::from_fn(N_OUTPUTS, NA, |o, j| if j == nx + o { 1.0 } else { 0.0 });
    let x = DVector::from_column_slice(xa.as_slice());
    let (h, g) = dense_hessian_gradient(&a, &b, &c, &cfg.q_weights, r, &x, cfg.np, cfg.nc);
    let nc = cfg.nc;
    for i in 0..nc {
        for j in 0..nc {
            out.hessian[i * nc + j] = h[(i, j)];
        }
        out.gradient[i] = g[i];
    }
}

// Built once per controller; the size difference between variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Dim {
    M1(Core<4, 4, 6>),
    M2(Core<6, 6, 8>),
    M3(Core<8, 8, 10>),
    M4(Core<10, 10, 12>),
    M5(Core<12, 12, 14>),
    F1(Core<4, 5, 7>),
    F2(Core<6, 7, 9>),
    F3(Core<8, 9, 11>),
    F4(Core<10, 11, 13>),
    F5(Core<12, 13, 15>),
}

/// `with_ampc!(dim, core => body)`: `body` on whichever AMPC core `dim` holds (the
/// cores are const-generic in their dimensions: one variant per mode count, with and
/// without the command filter).
macro_rules! with_ampc {
    ($dim:expr, $core:ident => $body:expr) => {
        match $dim {
            Dim::M1($core) => $body,
            Dim::M2($core) => $body,
            Dim::M3($core) => $body,
            Dim::M4($core) => $body,
            Dim::M5($core) => $body,
            Dim::F1($core) => $body,
            Dim::F2($core) => $body,
            Dim::F3($core) => $body,
            Dim::F4($core) => $body,
            Dim::F5($core) => $body,
        }
    };
}

/// The adaptive MPC controller, for a nominal model of 1 to 5 modes.
#[derive(Debug, Clone)]
pub struct Ampc {
    dim: Dim,
    /// The estimated constant disturbance at the input (`[estimator] adapt`), taken off
    /// every command: the AMPC plans the input the link feels.
    input_bias: f64,
}

impl Ampc {
    /// `model` is the controller's nominal model (not the simulated plant).
    pub fn new(model: FlexibleLink, cfg: AmpcConfig) -> Result<Self, ControlError> {
        cfg.validate()?;
        let dim = match (model.n_modes(), cfg.command_filter_hz.is_some()) {
            (1, true) => Dim::F1(Core::new(model, cfg)?),
            (2, true) => Dim::F2(Core::new(model, cfg)?),
            (3, true) => Dim::F3(Core::new(model, cfg)?),
            (4, true) => Dim::F4(Core::new(model, cfg)?),
            (5, true) => Dim::F5(Core::new(model, cfg)?),
            (1, false) => Dim::M1(Core::new(model, cfg)?),
            (2, false) => Dim::M2(Core::new(model, cfg)?),
            (3, false) => Dim::M3(Core::new(model, cfg)?),
            (4, false) => Dim::M4(Core::new(model, cfg)?),
            (5, false) => Dim::M5(Core::new(model, cfg)?),
            (n, _) => return Err(config_error("modes", format!("unsupported mode count {n}"))),
        };
        Ok(Ampc {
            dim,
            input_bias: 0.0,
        })
    }

    /// The configuration the controller was built with.
    pub fn config(&self) -> &AmpcConfig {
        with_ampc!(&self.dim, c => &c.cfg)
    }

    /// The controller's model.
    pub fn model(&self) -> &FlexibleLink {
        with_ampc!(&self.dim, c => &c.model)
    }

    /// One AMPC step: the nominal torque for the measured state `x`.
    pub fn step(&mut self, x: &[f64]) -> Result<f64, ControlError> {
        with_ampc!(&mut self.dim, c => c.step(x))
    }

    /// Move the hub-angle setpoint (the first output's, for a shaped reference).
    pub fn set_theta_reference(&mut self, theta_ref: f64) {
        with_ampc!(&mut self.dim, c => {
            c.cfg.reference[0] = theta_ref;
            c.lin.reference[0] = theta_ref;
        })
    }

    /// The unconstrained AMPC as a linear law at the measured state `x`, starting from
    /// rest (no previous sample, no previous torque): its first move is
    /// `dU_0 = -gain' xa` on the incremental model `xa+ = a xa + b dU` it builds there.
    /// For analysis and tuning rules; allocates, leaves the controller untouched.
    pub fn linear_feedback(&self, x: &[f64]) -> Result<LinearFeedback, ControlError> {
        with_ampc!(&self.dim, c => c.linear_feedback(x))
    }

    /// The unconstrained step's settings as the `no_std` core takes them (what
    /// `flexlink firmware` compiles in); refused, naming the key, for what the core has
    /// no step for (input or output constraints, the dense baseline, more than
    /// `MAX_SPEC_MOVES` moves).
    pub fn core_spec(&self) -> Result<AmpcSpec<f64>, ControlError> {
        with_ampc!(&self.dim, c => c.core_spec())
    }

    /// The constrained move of the last step, if constraints are configured.
    pub fn constrained_move(&self) -> Option<&ConstrainedMove> {
        with_ampc!(&self.dim, c => c.constrained.as_ref())
    }
}

impl Controller for Ampc {
    fn follow(&mut self, model: &FlexibleLink, input_bias: f64) {
        // Re-linearized and discretized at the estimate from the next step on.
        with_ampc!(&mut self.dim, c => {
            c.model.assign(model);
            c.lin.link = *c.model.dynamics_numbers();
        });
        self.input_bias = input_bias;
    }

    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let u_nom = self.step(x)? - self.input_bias;
        let qp = self.constrained_move();
        Ok(Command {
            u_nom,
            slack: qp.map_or(0.0, ConstrainedMove::largest_slack),
            constraint_active: qp.is_some_and(ConstrainedMove::any_active),
            ..Command::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_behind_the_filter_is_the_link_driven_by_the_filtered_command() {
        // Drive x+ = Ad x + Bd u, u(k) = a u(k-1) + (1 - a) v(k), step by step, and the
        // z-model with the same v: the states agree to rounding.
        let ad = SMatrix::<f64, 2, 2>::new(0.9, 0.1, -0.2, 0.95);
        let bd = SVector::<f64, 2>::new(0.3, -0.7);
        let a = 0.8;
        let (az, bz) = flexlink_core::ampc::behind_filter::<2, 3, f64>(&ad, &bd, a);
        let (mut x, mut u) = (SVector::<f64, 2>::new(0.5, -0.1), 0.25);
        let mut z = SVector::<f64, 3>::new(x[0], x[1], u);
        for k in 0..50 {
            let v = (k as f64 * 0.7).sin();
            u = a * u + (1.0 - a) * v;
            x = ad * x + bd * u;
            z = az * z + bz * v;
            for i in 0..2 {
                assert!((z[i] - x[i]).abs() < 1e-12, "k = {k}");
            }
            assert!((z[2] - u).abs() < 1e-12);
        }
        // Without a filter the model is the link itself.
        let (a2, b2) = flexlink_core::ampc::behind_filter::<2, 2, f64>(&ad, &bd, 0.0);
        assert_eq!((a2, b2), (ad, bd));
    }
}
