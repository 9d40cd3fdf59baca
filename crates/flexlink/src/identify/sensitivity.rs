//! The model's measurements over a window of a log, and their derivatives with respect
//! to the parameters and the window's initial state, by forward sensitivities.
//!
//! The state follows RK4 one log interval at a time under the held input, as `run` steps
//! its plant. The sensitivity `S = dx/dtheta` follows the variational equation
//! `S' = A(x) S + df/dtheta` through the same RK4 stages, which makes it the exact
//! derivative of the discrete simulation (for an explicit Runge–Kutta method the
//! variational equation integrated by the same scheme is the tangent of the scheme).
//! `A` is the model's analytic Jacobian; `df/dtheta` and `dh/dtheta` are differences of the *right-hand side* and the output map between two perturbed models
//! at the same state (what CVODES calls difference-quotient sensitivity right-hand
//! sides): a parameter can be any scenario key, including the beam's physical ones, so
//! there is no closed form for them, but nothing is differenced through the simulation.

use crate::model::{FlexibleLink, ModelError};
use crate::sensors::MeasurementModel;

/// The plant with its measurement channels, as one parameter vector makes them: the
/// model a fit simulates.
#[derive(Debug, Clone)]
pub struct SensedPlant {
    /// The plant.
    pub plant: FlexibleLink,
    /// Its channels, noise-free and continuous (no quantization: the model predicts the
    /// quantity the encoder rounds).
    pub channels: MeasurementModel,
    /// The process noise on the hub torque (N m) the prediction-error criterion's
    /// filter assumes: the scenario's `[estimator] torque_noise_nm`.
    pub torque_noise_nm: f64,
}

impl SensedPlant {
    /// The channels' noise-free reading of state `x`.
    pub fn measure(&self, x: &[f64], y: &mut [f64]) {
        for (c, yi) in y.iter_mut().enumerate().take(self.channels.len()) {
            *yi = self.reading(c, x);
        }
    }

    /// Channel `c`'s noise-free reading of state `x`.
    pub fn reading(&self, c: usize, x: &[f64]) -> f64 {
        let n = self.channels.n_states;
        let ch = &self.channels.channels[c];
        ch.offset + ch.row[..n].iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    /// The largest delay of any channel (samples).
    pub fn max_delay(&self) -> usize {
        self.channels
            .channels
            .iter()
            .map(|c| c.delay_samples)
            .max()
            .unwrap_or(0)
    }
}

/// One parameter's perturbed arms and the difference between their values.
#[derive(Debug, Clone)]
pub struct Perturbed {
    /// The arm at the larger value.
    pub plus: SensedPlant,
    /// The arm at the smaller value; `None`: the arm itself (a forward difference,
    /// which reuses the stage's own right-hand side and costs one evaluation, not two).
    pub minus: Option<SensedPlant>,
    /// The difference of the two values, in the parameter's own unit.
    pub delta: f64,
}

/// What a window's simulation needs besides the arm.
pub struct Window<'a> {
    /// Sample times of the window.
    pub t: &'a [f64],
    /// The input at each sample, held to the next.
    pub u: &'a [f64],
    /// The initial state.
    pub x0: &'a [f64],
}

/// Simulate `arm` over the window: `y` gets `t.len() * channels` values, row-major.
pub fn simulate(arm: &SensedPlant, w: &Window, y: &mut [f64]) -> Result<(), ModelError> {
    run(arm, &[], false, w, y, None)
}

/// Simulate with sensitivities: `jac` gets, per output value (row-major as `y`), the
/// derivative by each parameter of `params` then (when `initial_state` is true) by each
/// initial state component: `y.len() * (params.len() + n)` values, row-major.
pub fn simulate_with_sensitivity(
    arm: &SensedPlant,
    params: &[Perturbed],
    initial_state: bool,
    w: &Window,
    y: &mut [f64],
    jac: &mut [f64],
) -> Result<(), ModelError> {
    run(arm, params, initial_state, w, y, Some(jac))
}

/// Columns of the sensitivity: the parameters, then the initial state if estimated.
fn columns(params: usize, initial_state: bool, n: usize) -> usize {
    params + if initial_state { n } else { 0 }
}

fn run(
    arm: &SensedPlant,
    params: &[Perturbed],
    initial_state: bool,
    w: &Window,
    y: &mut [f64],
    mut jac: Option<&mut [f64]>,
) -> Result<(), ModelError> {
    let n = arm.plant.n_states();
    let m = arm.channels.len();
    let rows = w.t.len();
    let cols = if jac.is_some() {
        columns(params.len(), initial_state, n)
    } else {
        0
    };
    // A ring of the last `delay + 1` states and sensitivities: a delayed channel reads
    // the state of `delay` samples ago (the first one before the log has that many).
    let ring = arm.max_delay() + 1;
    let mut xs = vec![0.0; ring * n];
    let mut ss = vec![0.0; ring * n * cols];
    let mut x = w.x0.to_vec();
    let mut s = vec![0.0; n * cols];
    if initial_state && cols > 0 {
        for i in 0..n {
            s[i * cols + params.len() + i] = 1.0;
        }
    }
    let mut stepper = Stepper::new(n, cols);
    for k in 0..rows {
        let slot = k % ring;
        xs[slot * n..(slot + 1) * n].copy_from_slice(&x);
        ss[slot * n * cols..(slot + 1) * n * cols].copy_from_slice(&s);
        if k == 0 {
            for r in 1..ring {
                xs.copy_within(0..n, r * n);
                ss.copy_within(0..n * cols, r * n * cols);
            }
        }
        for (c, ch) in arm.channels.channels.iter().enumerate() {
            let back = ch.delay_samples.min(k);
            let src = (k - back) % ring;
            let xd = &xs[src * n..(src + 1) * n];
            let row = &ch.row[..n];
            y[k * m + c] = arm.reading(c, xd);
            if let Some(jac) = jac.as_deref_mut() {
                let sd = &ss[src * n * cols..(src + 1) * n * cols];
                let out = &mut jac[(k * m + c) * cols..(k * m + c + 1) * cols];
                for (j, o) in out.iter_mut().enumerate() {
                    *o = (0..n).map(|i| row[i] * sd[i * cols + j]).sum();
                }
                let nominal = y[k * m + c];
                for (j, p) in params.iter().enumerate() {
                    let low = p.minus.as_ref().map_or(nominal, |m| m.reading(c, xd));
                    out[j] += (p.plus.reading(c, xd) - low) / p.delta;
                }
            }
        }
        if k + 1 == rows {
            break;
        }
        let dt = w.t[k + 1] - w.t[k];
        stepper.step(arm, params, &mut x, &mut s, w.u[k], dt)?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFiniteState { index: i });
        }
    }
    Ok(())
}

/// RK4 on the state and its sensitivity together, with its scratch space.
struct Stepper {
    n: usize,
    cols: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    k: [Vec<f64>; 4],
    kk: [Vec<f64>; 4],
    xs: Vec<f64>,
    sstage: Vec<f64>,
    fp: Vec<f64>,
    fm: Vec<f64>,
}

impl Stepper {
    fn new(n: usize, cols: usize) -> Stepper {
        let v = |len: usize| vec![0.0; len];
        Stepper {
            n,
            cols,
            a: v(n * n),
            b: v(n),
            k: [v(n), v(n), v(n), v(n)],
            kk: [v(n * cols), v(n * cols), v(n * cols), v(n * cols)],
            xs: v(n),
            sstage: v(n * cols),
            fp: v(n),
            fm: v(n),
        }
    }

    // The stages index the state, its sensitivity and four slopes together.
    #[allow(clippy::needless_range_loop)]
    fn step(
        &mut self,
        arm: &SensedPlant,
        params: &[Perturbed],
        x: &mut [f64],
        s: &mut [f64],
        u: f64,
        dt: f64,
    ) -> Result<(), ModelError> {
        let (n, cols) = (self.n, self.cols);
        let offsets = [0.0, 0.5, 0.5, 1.0];
        for stage in 0..4 {
            // The stage's point: x + c dt k_prev (and S likewise).
            let c = offsets[stage] * dt;
            for i in 0..n {
                self.xs[i] = if stage == 0 {
                    x[i]
                } else {
                    x[i] + c * self.k[stage - 1][i]
                };
            }
            for i in 0..n * cols {
                self.sstage[i] = if stage == 0 {
                    s[i]
                } else {
                    s[i] + c * self.kk[stage - 1][i]
                };
            }
            arm.plant.dynamics(&self.xs, u, &mut self.k[stage])?;
            if cols == 0 {
                continue;
            }
            arm.plant.jacobian(&self.xs, u, &mut self.a, &mut self.b)?;
            let kk = &mut self.kk[stage];
            for i in 0..n {
                for j in 0..cols {
                    kk[i * cols + j] = (0..n)
                        .map(|l| self.a[i * n + l] * self.sstage[l * cols + j])
                        .sum();
                }
            }
            for (j, p) in params.iter().enumerate() {
                p.plus.plant.dynamics(&self.xs, u, &mut self.fp)?;
                let low = match &p.minus {
                    Some(minus) => {
                        minus.plant.dynamics(&self.xs, u, &mut self.fm)?;
                        &self.fm
                    }
                    None => &self.k[stage],
                };
                for i in 0..n {
                    kk[i * cols + j] += (self.fp[i] - low[i]) / p.delta;
                }
            }
        }
        let w = dt / 6.0;
        for i in 0..n {
            x[i] += w * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        for i in 0..n * cols {
            s[i] += w * (self.kk[0][i] + 2.0 * self.kk[1][i] + 2.0 * self.kk[2][i] + self.kk[3][i]);
        }
        Ok(())
    }
}
