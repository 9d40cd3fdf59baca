//! The adaptive MPC step of the paper's Sec. 3, at every sample: linearize the link at
//! the measured state, discretize (ZOH), form the incremental model, assemble the
//! horizon's Hessian and gradient and take the first move, then the command filter.
//!
//! [`augment`] and [`Increments::apply`] are the step's two halves, shared with
//! `flexlink` (which adds the constrained move and the dense baseline between them);
//! [`Ampc`] is the whole unconstrained step on a [`FixedHorizon`], for a firmware.

use nalgebra::{SMatrix, SVector};

use crate::Real;
use crate::discretize::{Balancing, Discretization, DiscretizeError, discretize_with};
use crate::horizon::{FixedHorizon, HorizonError};
use crate::link::{LinkDynamics, LinkError, MAX_STATES};

/// Number of predicted outputs (the paper: `theta` and the first modal coordinate).
pub const OUTPUTS: usize = 2;

/// Why a step has no command.
#[derive(Debug, Clone, PartialEq)]
pub enum AmpcError {
    /// The link's equations at the measured state.
    Link(LinkError),
    /// The linearized model's discretization.
    Discretize(DiscretizeError),
    /// The horizon's solve.
    Horizon(HorizonError),
    /// The move is NaN or infinite.
    NonFinite,
    /// A setting the step cannot take (its name).
    Setting(&'static str),
}

impl From<LinkError> for AmpcError {
    fn from(e: LinkError) -> Self {
        AmpcError::Link(e)
    }
}

impl From<DiscretizeError> for AmpcError {
    fn from(e: DiscretizeError) -> Self {
        AmpcError::Discretize(e)
    }
}

impl From<HorizonError> for AmpcError {
    fn from(e: HorizonError) -> Self {
        AmpcError::Horizon(e)
    }
}

/// The incremental model of `x+ = ad x + bd u` with outputs `y = c x`:
/// `Aa = [[Ad, 0], [C Ad, I]]`, `Ba = [Bd; C Bd]` (state `[x(k) - x(k-1); y(k)]`).
pub fn incremental_model<const NX: usize, const NA: usize, R: Real>(
    ad: &SMatrix<R, NX, NX>,
    bd: &SVector<R, NX>,
    c: &SMatrix<R, OUTPUTS, NX>,
) -> (SMatrix<R, NA, NA>, SVector<R, NA>) {
    let mut aa = SMatrix::<R, NA, NA>::zeros();
    aa.fixed_view_mut::<NX, NX>(0, 0).copy_from(ad);
    let mut ba = SVector::<R, NA>::zeros();
    ba.fixed_rows_mut::<NX>(0).copy_from(bd);
    let (c_ad, c_bd) = (c * ad, c * bd);
    for o in 0..OUTPUTS {
        for j in 0..NX {
            aa[(NX + o, j)] = c_ad[(o, j)];
        }
        aa[(NX + o, NX + o)] = R::ONE;
        ba[NX + o] = c_bd[o];
    }
    (aa, ba)
}

/// The link `x+ = ad x + bd u` behind the command filter `u(k) = a u(k-1) + (1 - a) v(k)`,
/// as a model of `z = [x; u(k-1)]` driven by the move's command `v`:
/// `z+ = [[Ad, a Bd], [0, a]] z + [(1 - a) Bd; 1 - a] v`. Without a filter (`NZ = NX`)
/// it is the link itself.
pub fn behind_filter<const NX: usize, const NZ: usize, R: Real>(
    ad: &SMatrix<R, NX, NX>,
    bd: &SVector<R, NX>,
    a: R,
) -> (SMatrix<R, NZ, NZ>, SVector<R, NZ>) {
    let mut az = SMatrix::<R, NZ, NZ>::zeros();
    let mut bz = SVector::<R, NZ>::zeros();
    az.fixed_view_mut::<NX, NX>(0, 0).copy_from(ad);
    if NZ == NX {
        bz.fixed_rows_mut::<NX>(0).copy_from(bd);
        return (az, bz);
    }
    for i in 0..NX {
        az[(i, NX)] = a * bd[i];
        bz[i] = (R::ONE - a) * bd[i];
    }
    az[(NX, NX)] = a;
    bz[NX] = R::ONE - a;
    (az, bz)
}

/// The ZOH's scaling for the link, found once on its Jacobian at rest (none if the
/// equations cannot be evaluated there).
pub fn at_rest_balancing<const NX: usize, R: Real>(link: &LinkDynamics<R>) -> Balancing<NX, R> {
    let (mut a, mut b) = ([R::ZERO; MAX_STATES * MAX_STATES], [R::ZERO; MAX_STATES]);
    match link.jacobian(&[R::ZERO; NX], R::ZERO, &mut a, &mut b) {
        Ok(()) => Balancing::of(&SMatrix::<R, NX, NX>::from_row_slice(&a[..NX * NX])),
        Err(_) => Balancing::none(),
    }
}

/// What the step linearizes with: the link, the ZOH's scaling, the outputs and their
/// setpoints, the sample time and the command filter's pole (0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization<const NX: usize, const NZ: usize, R> {
    /// The controller's model.
    pub link: LinkDynamics<R>,
    /// The ZOH's scaling.
    pub balancing: Balancing<NX, R>,
    /// Output rows `y = C z` (zeros on the filter's state).
    pub c_z: SMatrix<R, OUTPUTS, NZ>,
    /// Setpoints of the outputs.
    pub reference: [R; OUTPUTS],
    /// Sample time (s).
    pub sample_time_s: R,
    /// How the linearized model is discretized.
    pub discretization: Discretization,
    /// The command filter's pole (0 without a filter).
    pub filter_pole: R,
}

/// `xa+ = Aa xa + Ba du`, the current `xa` (output part relative to the setpoint), and
/// the model they come from: `x+ = Ad x + Bd u` at the measured `x`, `dx` its increment.
#[derive(Debug, Clone, Copy)]
pub struct Augmented<const NX: usize, const NA: usize, R> {
    /// `Aa`.
    pub aa: SMatrix<R, NA, NA>,
    /// `Ba`.
    pub ba: SVector<R, NA>,
    /// `xa`.
    pub xa: SVector<R, NA>,
    /// `Ad`.
    pub ad: SMatrix<R, NX, NX>,
    /// `Bd`.
    pub bd: SVector<R, NX>,
    /// The measured state.
    pub x: SVector<R, NX>,
    /// Its increment since the last sample.
    pub dx: SVector<R, NX>,
}

/// What the step carries from one sample to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increments<const NZ: usize, R> {
    /// The last sample's predicted state `z`.
    pub z_prev: Option<SVector<R, NZ>>,
    /// The move's previous command (before the filter).
    pub u_prev: R,
    /// The previous command the plant received (after the filter; `u_prev` without one).
    pub u_applied: R,
}

impl<const NZ: usize, R: Real> Default for Increments<NZ, R> {
    fn default() -> Self {
        Increments {
            z_prev: None,
            u_prev: R::ZERO,
            u_applied: R::ZERO,
        }
    }
}

impl<const NZ: usize, R: Real> Increments<NZ, R> {
    /// Take the move's command `v` through the filter of pole `a`: the command the plant
    /// receives, remembered for the next sample.
    pub fn apply(&mut self, v: R, a: R) -> Result<R, AmpcError> {
        let u = a * self.u_applied + (R::ONE - a) * v;
        if !u.is_finite() {
            return Err(AmpcError::NonFinite);
        }
        self.u_prev = v;
        self.u_applied = u;
        Ok(u)
    }
}

/// The augmented incremental model at the measured state `x` (linearized at the
/// command the plant last received), and `xa` with the setpoint folded in; remembers
/// `z` for the next increment. In the kernel copy `FMA` (see [`crate::kernel`]).
#[inline(always)]
pub fn augment<const NX: usize, const NZ: usize, const NA: usize, const FMA: bool, R: Real>(
    lin: &Linearization<NX, NZ, R>,
    memory: &mut Increments<NZ, R>,
    x: &[R],
) -> Result<Augmented<NX, NA, R>, AmpcError> {
    let (mut jac_a, mut jac_b) = ([R::ZERO; MAX_STATES * MAX_STATES], [R::ZERO; MAX_STATES]);
    lin.link
        .jacobian(x, memory.u_applied, &mut jac_a, &mut jac_b)?;
    let a = SMatrix::<R, NX, NX>::from_row_slice(&jac_a[..NX * NX]);
    let b = SVector::<R, NX>::from_column_slice(&jac_b[..NX]);
    let (ad, bd) = discretize_with::<NX, FMA, R>(
        &a,
        &b,
        lin.sample_time_s,
        lin.discretization,
        Some(lin.balancing.diagonal()),
    )?;
    let (az, bz) = behind_filter::<NX, NZ, R>(&ad, &bd, lin.filter_pole);
    let xk = SVector::<R, NX>::from_column_slice(x);
    let zk = SVector::<R, NZ>::from_fn(|i, _| if i < NX { x[i] } else { memory.u_applied });
    let dz = memory.z_prev.map_or(SVector::zeros(), |prev| zk - prev);
    let dx = SVector::<R, NX>::from_fn(|i, _| dz[i]);
    let (aa, ba) = incremental_model::<NZ, NA, R>(&az, &bz, &lin.c_z);
    let mut xa = SVector::<R, NA>::zeros();
    xa.fixed_rows_mut::<NZ>(0).copy_from(&dz);
    let y = lin.c_z * zk;
    for o in 0..OUTPUTS {
        xa[NZ + o] = y[o] - lin.reference[o];
    }
    memory.z_prev = Some(zk);
    Ok(Augmented {
        aa,
        ba,
        xa,
        ad,
        bd,
        x: xk,
        dx,
    })
}

/// Most moves an [`AmpcSpec`] holds (a firmware's horizon buffers are sized by the
/// control horizon; `Nc = 2` is the paper's).
pub const MAX_SPEC_MOVES: usize = 16;

/// The unconstrained AMPC's settings, as `flexlink` resolves them from a scenario (and a
/// firmware has them compiled in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmpcSpec<R> {
    /// The controller's model.
    pub link: LinkDynamics<R>,
    /// Output rows over the link's states (`2 (N + 1)` entries used).
    pub outputs: [[R; MAX_STATES]; OUTPUTS],
    /// Setpoints of the outputs.
    pub reference: [R; OUTPUTS],
    /// Output error weights `Q`.
    pub q_weights: [R; OUTPUTS],
    /// Input increment weights, one per move: the first `nc` are used.
    pub r_weights: [R; MAX_SPEC_MOVES],
    /// Control horizon (moves), `1..=MAX_SPEC_MOVES`.
    pub nc: usize,
    /// Prediction horizon (samples).
    pub np: usize,
    /// Sample time (s).
    pub sample_time_s: R,
    /// How the linearized model is discretized.
    pub discretization: Discretization,
    /// The command filter's pole (0: none).
    pub filter_pole: R,
}

impl AmpcSpec<f64> {
    /// The same settings in the scalar `S` (each number rounded once).
    pub fn cast<S: Real>(&self) -> AmpcSpec<S> {
        AmpcSpec {
            link: self.link.cast(),
            outputs: self.outputs.map(|row| row.map(S::from_f64)),
            reference: self.reference.map(S::from_f64),
            q_weights: self.q_weights.map(S::from_f64),
            r_weights: self.r_weights.map(S::from_f64),
            nc: self.nc,
            np: self.np,
            sample_time_s: S::from_f64(self.sample_time_s),
            discretization: self.discretization,
            filter_pole: S::from_f64(self.filter_pole),
        }
    }
}

/// The unconstrained AMPC for `NX` model states, `NZ` predicted states (`NX`, or
/// `NX + 1` with the command filter's state), `NA = NZ + 2` augmented states and
/// control horizons up to `NC`, in fixed memory whatever `Np`.
#[derive(Debug, Clone)]
pub struct Ampc<const NX: usize, const NZ: usize, const NA: usize, const NC: usize, R> {
    lin: Linearization<NX, NZ, R>,
    w: SMatrix<R, NA, NA>,
    r: [R; NC],
    np: usize,
    horizon: FixedHorizon<NA, NC, R>,
    memory: Increments<NZ, R>,
}

impl<const NX: usize, const NZ: usize, const NA: usize, const NC: usize, R: Real>
    Ampc<NX, NZ, NA, NC, R>
{
    /// The controller of `spec`; refused (naming the setting) when its sizes are not
    /// this type's or `Np` is out of range.
    pub fn new(spec: &AmpcSpec<R>) -> Result<Self, AmpcError> {
        if spec.link.n_states() != NX {
            return Err(AmpcError::Setting("modes"));
        }
        let filtered = spec.filter_pole != R::ZERO;
        if NZ != NX + filtered as usize || NA != NZ + OUTPUTS {
            return Err(AmpcError::Setting("command_filter_hz"));
        }
        let nc = spec.nc;
        let weights = spec.r_weights.get(..nc).ok_or(AmpcError::Setting("nc"))?;
        let horizon = FixedHorizon::new(nc).ok_or(AmpcError::Setting("nc"))?;
        if spec.np < nc || spec.np > crate::horizon::MAX_NP {
            return Err(AmpcError::Setting("np"));
        }
        let mut w = SMatrix::<R, NA, NA>::zeros();
        for (o, q) in spec.q_weights.iter().enumerate() {
            w[(NZ + o, NZ + o)] = *q;
        }
        let c_z =
            SMatrix::<R, OUTPUTS, NZ>::from_fn(
                |o, j| {
                    if j < NX { spec.outputs[o][j] } else { R::ZERO }
                },
            );
        let mut r = [R::ZERO; NC];
        r[..nc].copy_from_slice(weights);
        Ok(Ampc {
            lin: Linearization {
                link: spec.link,
                balancing: at_rest_balancing(&spec.link),
                c_z,
                reference: spec.reference,
                sample_time_s: spec.sample_time_s,
                discretization: spec.discretization,
                filter_pole: spec.filter_pole,
            },
            w,
            r,
            np: spec.np,
            horizon,
            memory: Increments::default(),
        })
    }

    /// The command for the measured state `x`, in the kernel copy `FMA` (`false` on a
    /// Cortex-M: see [`crate::kernel`]).
    pub fn step<const FMA: bool>(&mut self, x: &[R]) -> Result<R, AmpcError> {
        let Augmented { aa, ba, xa, .. } =
            augment::<NX, NZ, NA, FMA, R>(&self.lin, &mut self.memory, x)?;
        let mut work = self.horizon.workspace();
        let nc = work.nc();
        work.assemble_incremental::<NZ, FMA>(&aa, &ba, &self.w, &self.r[..nc], &xa, self.np);
        let v = self.memory.u_prev + work.first_move()?;
        self.memory.apply(v, self.lin.filter_pole)
    }

    /// Forget the past samples: the next step starts from rest.
    pub fn reset(&mut self) {
        self.memory = Increments::default();
    }

    /// Move the hub-angle setpoint (the first output's).
    pub fn set_theta_reference(&mut self, theta_ref: R) {
        self.lin.reference[0] = theta_ref;
    }
}
