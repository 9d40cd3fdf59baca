//! The EKF with adapted keys joined to the state: `z = [x; p]`, each `p_k` a random
//! walk of standard deviation `noise_k` per √s.
//!
//! Predict: the model is the controller's at the estimate `p` (its coefficients
//! `c0 + sum D_k (p_k - nominal_k)`, re-derived in place), the input it feels
//! `u + sum input_k (p_k - nominal_k)`; `x- = Phi_RK4(x, u; p)`, and
//! `P- = F P F' + Q` with `F = [[Ad, G], [0, I]]`: `Ad` the ZOH of the Jacobian (as the
//! plain [`super::Ekf`]), `G`'s column `k` the forward difference of the discrete model
//! `Phi_RK4` in `p_k` (exact, `Bd input_k`, for a key that only moves the input).
//! Update: `y = H(p) x + offset(p)`, both affine in `p`, in Joseph form; then each
//! estimate is projected into its bounds. Everything lives in fixed arrays: a step
//! allocates nothing.

use nalgebra::{SMatrix, SVector};

use super::adapt::{AdaptedKey, MAX_ADAPTED_KEYS, move_numbers};
use super::ekf::start_variance;
use crate::control::ControlError;
use crate::model::{FlexibleLink, MAX_COEFFICIENT_NUMBERS, MAX_STATES};
use crate::numerics::{Balancing, Discretization, Rk4, discretize_balanced};
use crate::sensors::{ChannelKind, MAX_CHANNELS, MeasurementModel};

/// Largest augmented state.
const MAX_Z: usize = MAX_STATES + MAX_ADAPTED_KEYS;

/// The ZOH of the state block at the model's own size (the scaling found once at rest).
#[derive(Debug, Clone)]
enum StateZoh {
    N4(Balancing<4>),
    N6(Balancing<6>),
    N8(Balancing<8>),
    N10(Balancing<10>),
    N12(Balancing<12>),
}

impl StateZoh {
    fn new(model: &FlexibleLink) -> StateZoh {
        use crate::control::linear::at_rest_balancing as rest;
        match model.n_states() {
            4 => StateZoh::N4(rest(model)),
            6 => StateZoh::N6(rest(model)),
            8 => StateZoh::N8(rest(model)),
            10 => StateZoh::N10(rest(model)),
            _ => StateZoh::N12(rest(model)),
        }
    }

    /// `Ad` (row-major, `n x n`) and `Bd` of the Jacobian `a`, `b` over `dt`.
    fn discretize(
        &self,
        a: &[f64],
        b: &[f64],
        dt: f64,
        ad: &mut [f64],
        bd: &mut [f64],
    ) -> Result<(), ControlError> {
        fn typed<const N: usize>(
            balancing: &Balancing<N>,
            a: &[f64],
            b: &[f64],
            dt: f64,
            ad: &mut [f64],
            bd: &mut [f64],
        ) -> Result<(), ControlError> {
            let a = SMatrix::<f64, N, N>::from_row_slice(&a[..N * N]);
            let b = SVector::<f64, N>::from_column_slice(&b[..N]);
            let (d, e) = discretize_balanced(&a, &b, dt, Discretization::Zoh, balancing)?;
            for i in 0..N {
                for j in 0..N {
                    ad[i * N + j] = d[(i, j)];
                }
                bd[i] = e[i];
            }
            Ok(())
        }
        match self {
            StateZoh::N4(s) => typed(s, a, b, dt, ad, bd),
            StateZoh::N6(s) => typed(s, a, b, dt, ad, bd),
            StateZoh::N8(s) => typed(s, a, b, dt, ad, bd),
            StateZoh::N10(s) => typed(s, a, b, dt, ad, bd),
            StateZoh::N12(s) => typed(s, a, b, dt, ad, bd),
        }
    }
}

/// An EKF estimating the state and the adapted keys.
#[derive(Debug, Clone)]
pub struct AdaptiveEkf {
    /// The filter's model, kept at the current estimate of the keys.
    model: FlexibleLink,
    /// Its coefficients at the nominal values.
    nominal_numbers: [f64; MAX_COEFFICIENT_NUMBERS],
    numbers_len: usize,
    keys: Vec<AdaptedKey>,
    names: Vec<String>,
    units: Vec<&'static str>,
    n: usize,
    ny: usize,
    dt: f64,
    input_var: f64,
    rows: [[f64; MAX_STATES]; MAX_CHANNELS],
    offsets: [f64; MAX_CHANNELS],
    r: [f64; MAX_CHANNELS],
    encoder: usize,
    z: [f64; MAX_Z],
    p: [f64; MAX_Z * MAX_Z],
    std: [f64; MAX_ADAPTED_KEYS],
    /// Which keys are held at this sample (`freeze_below`).
    frozen: [bool; MAX_ADAPTED_KEYS],
    // Workspace, reused every step.
    f: [f64; MAX_Z * MAX_Z],
    tmp: [f64; MAX_Z * MAX_Z],
    hz: [f64; MAX_Z * MAX_CHANNELS],
    /// Whether any key moves the model (it is re-derived after each update only then).
    moves_model: bool,
    jac_a: [f64; MAX_STATES * MAX_STATES],
    jac_b: [f64; MAX_STATES],
    bd: [f64; MAX_STATES],
    numbers: [f64; MAX_COEFFICIENT_NUMBERS],
    probe: [f64; MAX_STATES],
    rk: Rk4,
    zoh: StateZoh,
    started: bool,
    /// Scheduled covariance resets (s, increasing) and the next one due.
    resets: Vec<f64>,
    next_reset: usize,
}

impl AdaptiveEkf {
    /// A filter on `model` reading `channels`, with process noise `torque_noise_nm` on
    /// the hub torque, sampled every `dt`, adapting `keys` (1 to [`MAX_ADAPTED_KEYS`]).
    pub fn new(
        model: FlexibleLink,
        channels: &MeasurementModel,
        torque_noise_nm: f64,
        dt: f64,
        keys: &[AdaptedKey],
    ) -> Result<AdaptiveEkf, ControlError> {
        if keys.is_empty() || keys.len() > MAX_ADAPTED_KEYS {
            return Err(ControlError::Estimator {
                reason: "the adaptive EKF takes 1 to 4 adapted keys",
            });
        }
        let encoder = channels
            .position(ChannelKind::Encoder)
            .ok_or(ControlError::Estimator {
                reason: "the EKF needs an encoder channel (the hub angle is unobservable)",
            })?;
        let n = model.n_states();
        let ny = channels.len();
        let mut rows = [[0.0; MAX_STATES]; MAX_CHANNELS];
        let (mut offsets, mut r) = ([0.0; MAX_CHANNELS], [0.0; MAX_CHANNELS]);
        for (c, ch) in channels.channels.iter().enumerate() {
            rows[c][..n].copy_from_slice(&ch.row[..n]);
            offsets[c] = ch.offset;
            r[c] = ch.std.powi(2);
        }
        let (z, p) = start(channels, &model, encoder, dt, keys);
        let mut nominal_numbers = [0.0; MAX_COEFFICIENT_NUMBERS];
        let numbers_len = model.numbers(&mut nominal_numbers);
        let k_u = model.coefficients().actuator.torque_per_input;
        let mut ekf = AdaptiveEkf {
            zoh: StateZoh::new(&model),
            rk: Rk4::new(n),
            model,
            nominal_numbers,
            numbers_len,
            names: keys.iter().map(|k| k.name.clone()).collect(),
            units: keys.iter().map(|k| k.unit).collect(),
            keys: keys.to_vec(),
            n,
            ny,
            dt,
            input_var: (torque_noise_nm / k_u).powi(2),
            rows,
            offsets,
            r,
            encoder,
            z,
            p,
            std: [0.0; MAX_ADAPTED_KEYS],
            frozen: [false; MAX_ADAPTED_KEYS],
            f: [0.0; MAX_Z * MAX_Z],
            tmp: [0.0; MAX_Z * MAX_Z],
            hz: [0.0; MAX_Z * MAX_CHANNELS],
            moves_model: keys.iter().any(|k| k.effect.moves_model()),
            jac_a: [0.0; MAX_STATES * MAX_STATES],
            jac_b: [0.0; MAX_STATES],
            bd: [0.0; MAX_STATES],
            numbers: [0.0; MAX_COEFFICIENT_NUMBERS],
            probe: [0.0; MAX_STATES],
            started: false,
            resets: Vec::new(),
            next_reset: 0,
        };
        ekf.set_model(None)?;
        ekf.refresh_std();
        Ok(ekf)
    }

    /// The filter with covariance resets scheduled at `times` (s, increasing).
    pub fn with_resets(mut self, times: &[f64]) -> AdaptiveEkf {
        self.resets = times.to_vec();
        self
    }

    /// Return the keys' covariance to its start: each key's variance to its initial
    /// std squared, its correlations with the state and the other keys to zero. The
    /// estimates stay: they are the best guess, only no longer trusted (the arm is
    /// known to have changed).
    pub fn reset_covariance(&mut self) {
        let (n, nz) = (self.n, self.nz());
        for (k, key) in self.keys.iter().enumerate() {
            let i = n + k;
            for j in 0..nz {
                self.p[i * nz + j] = 0.0;
                self.p[j * nz + i] = 0.0;
            }
            self.p[i * nz + i] = key.initial_std.powi(2);
        }
        self.refresh_std();
    }

    /// Do the scheduled resets due at `t_s` (one, however many are due at once).
    pub fn reset_due(&mut self, t_s: f64) {
        let mut due = false;
        while self.resets.get(self.next_reset).is_some_and(|t| *t <= t_s) {
            self.next_reset += 1;
            due = true;
        }
        if due {
            self.reset_covariance();
        }
    }

    fn nz(&self) -> usize {
        self.n + self.keys.len()
    }

    /// The model at the estimate, with key `shift.0` moved by `shift.1`.
    fn set_model(&mut self, shift: Option<(usize, f64)>) -> Result<(), ControlError> {
        let len = self.numbers_len;
        self.numbers[..len].copy_from_slice(&self.nominal_numbers[..len]);
        let (z, n) = (&self.z, self.n);
        let dp = |k: usize| {
            let d = z[n + k] - self.keys[k].nominal;
            match shift {
                Some((j, h)) if j == k => d + h,
                _ => d,
            }
        };
        move_numbers(&self.keys, dp, &mut self.numbers[..len]);
        self.model
            .set_numbers(&self.numbers[..len])
            .map_err(|_| ControlError::Estimator {
                reason: "an adapted key's estimate makes the model invalid: narrow its \
                         [estimator.adapt_bounds]",
            })
    }

    /// The input the model feels when `u` is applied (the input bias added).
    fn felt_input(&self, u: f64) -> f64 {
        let bias: f64 = self
            .keys
            .iter()
            .enumerate()
            .map(|(k, key)| key.effect.input * (self.z[self.n + k] - key.nominal))
            .sum();
        u + bias
    }

    /// One RK4 sample of the model as it now stands from `x` (in `probe`).
    fn advance(&mut self, u: f64) -> Result<(), ControlError> {
        let n = self.n;
        self.probe[..n].copy_from_slice(&self.z[..n]);
        let model = &self.model;
        self.rk.step(&mut self.probe[..n], self.dt, |s, d| {
            model.dynamics(s, u, d)
        })?;
        Ok(())
    }

    fn predict(&mut self, applied: f64) -> Result<(), ControlError> {
        let (n, nz) = (self.n, self.nz());
        let u = self.felt_input(applied);
        self.model
            .jacobian(&self.z[..n], u, &mut self.jac_a, &mut self.jac_b)?;
        let mut ad = [0.0; MAX_STATES * MAX_STATES];
        self.zoh
            .discretize(&self.jac_a, &self.jac_b, self.dt, &mut ad, &mut self.bd)?;
        // F = [[Ad, G], [0, I]].
        self.f[..nz * nz].fill(0.0);
        for i in 0..n {
            self.f[i * nz..i * nz + n].copy_from_slice(&ad[i * n..(i + 1) * n]);
        }
        // The prediction itself, at the estimate (the model is there after each update).
        self.advance(u)?;
        let mut predicted = [0.0; MAX_STATES];
        predicted[..n].copy_from_slice(&self.probe[..n]);
        let mut moved = false;
        for k in 0..self.keys.len() {
            self.f[(n + k) * nz + n + k] = 1.0;
            let effect = &self.keys[k].effect;
            let input = effect.input;
            if effect.moves_model() {
                // A forward difference from the prediction (backward at the upper
                // bound): one more RK4 sample per key. Its O(h) error, 1e-6 of the
                // key's scale, is far below what the filter's linearization neglects.
                let p = self.z[n + k];
                let mut h = 1e-6 * p.abs().max(self.keys[k].initial_std);
                if p + h > self.keys[k].bounds.1 {
                    h = -h;
                }
                self.set_model(Some((k, h)))?;
                moved = true;
                self.advance(u + input * h)?;
                for (i, (shifted, x)) in self.probe[..n].iter().zip(&predicted[..n]).enumerate() {
                    self.f[i * nz + n + k] = (shifted - x) / h;
                }
            } else {
                for i in 0..n {
                    self.f[i * nz + n + k] = self.bd[i] * input;
                }
            }
        }
        if moved {
            self.set_model(None)?;
        }
        self.z[..n].copy_from_slice(&predicted[..n]);
        // P = F P F' + Q.
        mul(&self.f, &self.p, &mut self.tmp, nz, false);
        mul(&self.tmp, &self.f, &mut self.p, nz, true);
        for i in 0..n {
            for j in 0..n {
                self.p[i * nz + j] += self.bd[i] * self.bd[j] * self.input_var;
            }
        }
        self.judge_excitation();
        for (k, key) in self.keys.iter().enumerate() {
            if !self.frozen[k] {
                self.p[(n + k) * nz + n + k] += key.noise_per_sqrt_s.powi(2) * self.dt;
            }
        }
        Ok(())
    }

    /// Hold the keys whose excitation is below their `freeze_below`: how many noise
    /// standard deviations a change of the key by its *initial* std moves the next
    /// measurement, through the transition `F` and the last measurement Jacobian (the
    /// initial, not the current, std: a confident estimate must not lock itself).
    fn judge_excitation(&mut self) {
        let (n, nz) = (self.n, self.nz());
        for (k, key) in self.keys.iter().enumerate() {
            if key.freeze_below <= 0.0 {
                continue;
            }
            let mut seen = 0.0;
            for c in 0..self.ny {
                let through_state: f64 = (0..n)
                    .map(|j| self.hz[c * nz + j] * self.f[j * nz + n + k])
                    .sum();
                let dy = through_state + self.hz[c * nz + n + k];
                seen += dy * dy / self.r[c];
            }
            self.frozen[k] = key.initial_std * seen.sqrt() < key.freeze_below;
        }
    }

    /// The measurement Jacobian `H_z` (row-major, `ny x nz`, into `hz`) and the
    /// innovation `y - H(p) x - offset(p)`.
    fn measurement(&mut self, y: &[f64], innovation: &mut [f64; MAX_CHANNELS]) {
        let (n, nz) = (self.n, self.nz());
        for c in 0..self.ny {
            let mut predicted = self.offsets[c];
            for j in 0..n {
                let mut h = self.rows[c][j];
                for (k, key) in self.keys.iter().enumerate() {
                    h += key.effect.rows[c][j] * (self.z[n + k] - key.nominal);
                }
                self.hz[c * nz + j] = h;
                predicted += h * self.z[j];
            }
            for (k, key) in self.keys.iter().enumerate() {
                let e = &key.effect;
                let slope: f64 =
                    e.offsets[c] + (0..n).map(|j| e.rows[c][j] * self.z[j]).sum::<f64>();
                self.hz[c * nz + n + k] = slope;
                predicted += e.offsets[c] * (self.z[n + k] - key.nominal);
            }
            innovation[c] = y[c] - predicted;
        }
    }

    fn update(&mut self, y: &[f64]) -> Result<(), ControlError> {
        let (n, nz, ny) = (self.n, self.nz(), self.ny);
        let mut innovation = [0.0; MAX_CHANNELS];
        self.measurement(y, &mut innovation);
        let h = &self.hz;
        // PH' (nz x ny) and S = H P H' + R (ny x ny).
        let mut ph = [0.0; MAX_Z * MAX_CHANNELS];
        for i in 0..nz {
            for c in 0..ny {
                ph[i * ny + c] = (0..nz).map(|j| self.p[i * nz + j] * h[c * nz + j]).sum();
            }
        }
        let mut s = [0.0; MAX_CHANNELS * MAX_CHANNELS];
        for a in 0..ny {
            for b in 0..ny {
                s[a * ny + b] = (0..nz).map(|j| h[a * nz + j] * ph[j * ny + b]).sum();
            }
            s[a * ny + a] += self.r[a];
        }
        crate::numerics::cholesky::cholesky_in_place(&mut s[..ny * ny], ny).map_err(|_| {
            ControlError::Estimator {
                reason: "the innovation covariance is singular",
            }
        })?;
        // K = P H' S^-1, row by row: S k_i = (P H')_i.
        let mut gain = [0.0; MAX_Z * MAX_CHANNELS];
        for i in 0..nz {
            let row = &mut gain[i * ny..(i + 1) * ny];
            row.copy_from_slice(&ph[i * ny..(i + 1) * ny]);
            crate::numerics::cholesky::cholesky_solve(&s[..ny * ny], ny, row);
        }
        for k in 0..self.keys.len() {
            if self.frozen[k] {
                gain[(n + k) * ny..(n + k + 1) * ny].fill(0.0);
            }
        }
        for i in 0..nz {
            self.z[i] += (0..ny)
                .map(|c| gain[i * ny + c] * innovation[c])
                .sum::<f64>();
        }
        // Joseph form: (I - KH) P (I - KH)' + K R K'.
        let mut ikh = [0.0; MAX_Z * MAX_Z];
        for i in 0..nz {
            for j in 0..nz {
                let kh: f64 = (0..ny).map(|c| gain[i * ny + c] * h[c * nz + j]).sum();
                ikh[i * nz + j] = if i == j { 1.0 } else { 0.0 } - kh;
            }
        }
        mul(&ikh, &self.p, &mut self.tmp, nz, false);
        mul(&self.tmp, &ikh, &mut self.p, nz, true);
        for i in 0..nz {
            for j in 0..nz {
                self.p[i * nz + j] += (0..ny)
                    .map(|c| gain[i * ny + c] * self.r[c] * gain[j * ny + c])
                    .sum::<f64>();
            }
        }
        for (k, key) in self.keys.iter().enumerate() {
            let (lo, hi) = key.bounds;
            self.z[n + k] = self.z[n + k].clamp(lo, hi);
        }
        if !(self.z[..nz].iter().all(|v| v.is_finite())
            && self.p[..nz * nz].iter().all(|v| v.is_finite()))
        {
            return Err(ControlError::Estimator {
                reason: "the estimate or its covariance went non-finite",
            });
        }
        if self.moves_model {
            self.set_model(None)?;
        }
        self.refresh_std();
        Ok(())
    }

    fn refresh_std(&mut self) {
        let (n, nz) = (self.n, self.nz());
        for k in 0..self.keys.len() {
            self.std[k] = self.p[(n + k) * nz + n + k].max(0.0).sqrt();
        }
    }

    /// One filter step: predict with the input applied since the last call (none on
    /// the first), then correct with `y`.
    pub fn step(&mut self, y: &[f64], applied: Option<f64>) -> Result<(), ControlError> {
        if !self.started {
            self.z[..self.n].fill(0.0);
            self.z[0] = y[self.encoder];
            self.started = true;
        } else if let Some(u) = applied {
            self.predict(u)?;
        }
        self.update(y)
    }

    /// The state estimate, in the model's layout.
    pub fn estimate(&self) -> &[f64] {
        &self.z[..self.n]
    }

    /// The adapted keys, in order.
    pub fn parameter_names(&self) -> &[String] {
        &self.names
    }

    /// Their units.
    pub fn parameter_units(&self) -> &[&'static str] {
        &self.units
    }

    /// The keys' estimates.
    pub fn parameters(&self) -> &[f64] {
        &self.z[self.n..self.nz()]
    }

    /// Which keys were held at the last step (`adapt_freeze`).
    pub fn parameter_frozen(&self) -> &[bool] {
        &self.frozen[..self.keys.len()]
    }

    /// Their standard deviations.
    pub fn parameter_std(&self) -> &[f64] {
        &self.std[..self.keys.len()]
    }

    /// The model at the current estimate (what the controllers re-linearize).
    pub fn model(&self) -> &FlexibleLink {
        &self.model
    }

    /// The input bias estimate (0 without [`super::INPUT_BIAS_KEY`] adapted): what the
    /// controllers subtract from their command.
    pub fn input_bias(&self) -> f64 {
        self.felt_input(0.0)
    }
}

/// The start: the state at rest (the angle set by the first measurement) with the plain
/// EKF's uncertainty, each key at its initial value with its initial std.
fn start(
    channels: &MeasurementModel,
    model: &FlexibleLink,
    encoder: usize,
    dt: f64,
    keys: &[AdaptedKey],
) -> ([f64; MAX_Z], [f64; MAX_Z * MAX_Z]) {
    let n = model.n_states();
    let nz = n + keys.len();
    let mut p = [0.0; MAX_Z * MAX_Z];
    let angle_std = channels.channels[encoder].std;
    for i in 0..n {
        p[i * nz + i] = start_variance(channels, model, angle_std, dt, i);
    }
    let mut z = [0.0; MAX_Z];
    for (k, key) in keys.iter().enumerate() {
        p[(n + k) * nz + n + k] = key.initial_std.powi(2);
        z[n + k] = key.initial;
    }
    (z, p)
}

/// `out = a b` (`transpose_b`: `a b'`) for `n x n` row-major blocks.
fn mul(a: &[f64], b: &[f64], out: &mut [f64], n: usize, transpose_b: bool) {
    for i in 0..n {
        let row = &a[i * n..(i + 1) * n];
        for j in 0..n {
            out[i * n + j] = if transpose_b {
                // Row j of b is column j of b'.
                row.iter()
                    .zip(&b[j * n..(j + 1) * n])
                    .map(|(x, y)| x * y)
                    .sum()
            } else {
                row.iter().enumerate().map(|(k, x)| x * b[k * n + j]).sum()
            };
        }
    }
}
