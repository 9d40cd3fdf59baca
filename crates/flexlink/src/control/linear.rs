//! The link linearized at rest, sampled, and the modes of a closed loop around it: the
//! design model of the linear baselines (LQR, PD, input shaping) and the ruler their
//! tuning rules measure with. Design-time code: it allocates.

use nalgebra::{Complex, DMatrix, DVector};

use super::ControlError;
use crate::model::{FlexibleLink, MAX_STATES};
use crate::numerics::{Balancing, checked_exp};

/// `x+ = a x + b u`: the link at rest at any hub angle (its dynamics do not depend on
/// `theta`), zero torque, sampled with a zero-order hold.
#[derive(Debug, Clone)]
pub struct SampledLink {
    /// Continuous `dx/dt = A x + B u` at rest.
    pub a_c: DMatrix<f64>,
    /// Continuous input vector.
    pub b_c: DVector<f64>,
    /// Sampled state matrix.
    pub a: DMatrix<f64>,
    /// Sampled input vector.
    pub b: DVector<f64>,
    /// Sample time (s).
    pub sample_time_s: f64,
}

impl SampledLink {
    /// `model` at rest, sampled every `sample_time_s` seconds.
    pub fn at_rest(model: &FlexibleLink, sample_time_s: f64) -> Result<Self, ControlError> {
        let n = model.n_states();
        let (mut a, mut b) = ([0.0; MAX_STATES * MAX_STATES], [0.0; MAX_STATES]);
        model.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b)?;
        let a_c = DMatrix::from_row_slice(n, n, &a[..n * n]);
        let b_c = DVector::from_column_slice(&b[..n]);
        // exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, 1]] (Higham's scaling and squaring).
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n))
            .copy_from(&(&a_c * sample_time_s));
        m.view_mut((0, n), (n, 1))
            .copy_from(&(&b_c * sample_time_s));
        let e = checked_exp(&m)?;
        Ok(SampledLink {
            a: e.view((0, 0), (n, n)).into_owned(),
            b: e.view((0, n), (n, 1)).column(0).into_owned(),
            a_c,
            b_c,
            sample_time_s,
        })
    }
}

/// An oscillatory or real mode: natural frequency and damping ratio of a pole `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// `|s|` (rad/s).
    pub natural_frequency_rad_s: f64,
    /// `-Re s / |s|`.
    pub damping_ratio: f64,
    /// `Im s` (rad/s): the damped frequency, 0 for a real pole.
    pub damped_frequency_rad_s: f64,
}

impl Mode {
    fn of(s: Complex<f64>) -> Mode {
        let wn = s.norm();
        Mode {
            natural_frequency_rad_s: wn,
            damping_ratio: if wn > 0.0 { -s.re / wn } else { 1.0 },
            damped_frequency_rad_s: s.im.abs(),
        }
    }

    fn is_oscillatory(&self) -> bool {
        self.damped_frequency_rad_s > 1e-9 * self.natural_frequency_rad_s.max(1.0)
    }
}

fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, ControlError> {
    crate::numerics::eigenvalues(m).ok_or(ControlError::NonFinite {
        what: "closed-loop eigenvalues (Schur iteration did not converge)",
    })
}

/// The continuous-time modes of a matrix `dx/dt = m x`, one per pole with `Im s >= 0`.
pub fn continuous_modes(m: &DMatrix<f64>) -> Result<Vec<Mode>, ControlError> {
    Ok(eigenvalues(m)?
        .into_iter()
        .filter(|s| s.im >= 0.0)
        .map(Mode::of)
        .collect())
}

/// The modes of a sampled loop `x+ = m x`, each pole `z` mapped to `s = ln(z) / T`.
pub fn sampled_modes(m: &DMatrix<f64>, sample_time_s: f64) -> Result<Vec<Mode>, ControlError> {
    sampled_radius_and_modes(m, sample_time_s).map(|(_, modes)| modes)
}

/// [`spectral_radius`](crate::numerics::spectral_radius) and [`sampled_modes`] of `m` from one eigenvalue computation.
pub fn sampled_radius_and_modes(
    m: &DMatrix<f64>,
    sample_time_s: f64,
) -> Result<(f64, Vec<Mode>), ControlError> {
    let poles = eigenvalues(m)?;
    let radius = poles.iter().fold(0.0f64, |r, z| r.max(z.norm()));
    let modes = poles
        .into_iter()
        .filter(|z| z.im >= 0.0 && z.norm() > 0.0)
        .map(|z| Mode::of(z.ln() / sample_time_s))
        .collect();
    Ok((radius, modes))
}

/// The model's first flexible mode: its slowest oscillatory open-loop pole pair (the
/// hub free, `theta` does not count). `None` if no mode oscillates (overdamped).
pub fn first_flexible_mode(link: &SampledLink) -> Result<Option<Mode>, ControlError> {
    Ok(continuous_modes(&link.a_c)?
        .into_iter()
        .filter(Mode::is_oscillatory)
        .min_by(|a, b| {
            a.natural_frequency_rad_s
                .total_cmp(&b.natural_frequency_rad_s)
        }))
}

/// The first flexible mode of a sampled closed loop `x+ = m x` around `link`: the
/// oscillatory pole pair nearest in frequency to the open loop's first flexible mode.
/// `None` if the model has no flexible mode or the closed loop does not oscillate.
pub fn closed_loop_flexible_mode(
    link: &SampledLink,
    closed_loop: &DMatrix<f64>,
) -> Result<Option<Mode>, ControlError> {
    let Some(open) = first_flexible_mode(link)? else {
        return Ok(None);
    };
    let distance = |m: &Mode| (m.natural_frequency_rad_s - open.natural_frequency_rad_s).abs();
    Ok(sampled_modes(closed_loop, link.sample_time_s)?
        .into_iter()
        .filter(Mode::is_oscillatory)
        .min_by(|a, b| distance(a).total_cmp(&distance(b))))
}

/// `a - b k'`: the loop closed by `u = -k' x`.
pub fn close_loop(a: &DMatrix<f64>, b: &DVector<f64>, k: &DVector<f64>) -> DMatrix<f64> {
    a - b * k.transpose()
}

/// The ZOH scaling for `model`: balancing its Jacobian at rest (none if that fails).
pub fn at_rest_balancing<const NX: usize>(model: &FlexibleLink) -> Balancing<NX> {
    flexlink_core::ampc::at_rest_balancing(model.dynamics_numbers())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PAPER_DAMPING_RATIO;

    #[test]
    fn sampling_agrees_with_integrating_the_linear_model() {
        let model = FlexibleLink::paper(PAPER_DAMPING_RATIO).unwrap();
        let link = SampledLink::at_rest(&model, 0.01).unwrap();
        // Integrate dx/dt = A x + B u (u = 1 held) with many small RK4 steps.
        let mut x = DVector::from_column_slice(&[0.1, 0.01, 0.2, -0.3]);
        let sampled = &link.a * &x + &link.b;
        let h = 1e-5;
        let f = |x: &DVector<f64>| &link.a_c * x + &link.b_c;
        for _ in 0..1000 {
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (h / 2.0)));
            let k3 = f(&(&x + &k2 * (h / 2.0)));
            let k4 = f(&(&x + &k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        // RK4 at h = 1e-5 on poles of ~100 rad/s: local error ~ (h w)^5 ~ 1e-15 per step.
        assert!((sampled - x).norm() < 1e-10);
    }

    #[test]
    fn first_flexible_mode_is_the_pinned_beam_mode() {
        // Undamped, so that the pole sits exactly at the frequency of the free hub.
        let model = FlexibleLink::paper(PAPER_DAMPING_RATIO).unwrap().undamped();
        let link = SampledLink::at_rest(&model, 0.001).unwrap();
        let mode = first_flexible_mode(&link).unwrap().unwrap();
        // With the hub free the beam vibrates above its clamped frequency sqrt(k/m):
        // the hub's inertia J adds the factor sqrt(J / (J - c^2/m)).
        let c = model.coefficients();
        let m1 = &c.modes[0];
        let clamped = m1.natural_frequency_rad_s();
        let jr = c.rigid_inertia;
        let pinned = clamped * (jr / (jr - m1.coupling * m1.coupling / m1.modal_mass)).sqrt();
        let rel = (mode.natural_frequency_rad_s - pinned).abs() / pinned;
        assert!(rel < 1e-9, "{} vs {pinned}", mode.natural_frequency_rad_s);
    }
}
