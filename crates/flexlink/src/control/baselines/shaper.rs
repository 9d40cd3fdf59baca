//! Input shaping (Singer & Seering): the reference step convolved with a few impulses
//! timed so that the vibration each excites cancels at the flexible mode's frequency.

use serde::Serialize;

use super::{lqr::Lqr, pd::Pd};
use crate::control::linear::Mode;
use crate::control::{Ampc, Command, ControlError, Controller, config_error};

/// Which shaper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShaperKind {
    /// Zero vibration: two impulses, half a damped period apart.
    Zv,
    /// Zero vibration and derivative: three impulses, robust to frequency error.
    Zvd,
}

impl crate::names::Named for ShaperKind {
    const WHAT: &'static str = "shaper";
    const NAMES: &'static [(Self, &'static str)] =
        &[(ShaperKind::Zv, "zv"), (ShaperKind::Zvd, "zvd")];
}

impl std::str::FromStr for ShaperKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::names::parse(s)
    }
}

impl std::fmt::Display for ShaperKind {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(crate::names::Named::name(*self))
    }
}

/// Most impulses a shaper has (ZVD).
const MAX_IMPULSES: usize = 3;

/// The impulses of a shaper: amplitudes summing to 1 at increasing times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Shaper {
    /// Which shaper.
    pub kind: ShaperKind,
    /// The mode it is designed for.
    pub frequency_rad_s: f64,
    /// Its damping ratio.
    pub damping_ratio: f64,
    amplitudes: [f64; MAX_IMPULSES],
    times_s: [f64; MAX_IMPULSES],
    count: usize,
}

impl Shaper {
    /// The shaper for a mode of natural frequency `omega` and damping ratio `zeta`
    /// (`0 <= zeta < 1`): `K = exp(-zeta pi / sqrt(1 - zeta^2))`, impulses every half
    /// damped period `pi / omega_d`, amplitudes `[1, K] / (1 + K)` (ZV) or
    /// `[1, 2K, K^2] / (1 + K)^2` (ZVD).
    pub fn new(kind: ShaperKind, mode: &Mode) -> Result<Self, ControlError> {
        let (w, z) = (mode.natural_frequency_rad_s, mode.damping_ratio);
        if !(w.is_finite() && w > 0.0 && (0.0..1.0).contains(&z)) {
            return Err(config_error(
                "shaper",
                format!(
                    "needs an oscillatory mode (frequency > 0, 0 <= damping < 1), got {w:?} rad/s at damping {z:?}"
                ),
            ));
        }
        let k = (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        let half_period = std::f64::consts::PI / (w * (1.0 - z * z).sqrt());
        let (amplitudes, count) = match kind {
            ShaperKind::Zv => ([1.0 / (1.0 + k), k / (1.0 + k), 0.0], 2),
            ShaperKind::Zvd => {
                let d = (1.0 + k) * (1.0 + k);
                ([1.0 / d, 2.0 * k / d, k * k / d], 3)
            }
        };
        Ok(Shaper {
            kind,
            frequency_rad_s: w,
            damping_ratio: z,
            amplitudes,
            times_s: [0.0, half_period, 2.0 * half_period],
            count,
        })
    }

    /// The impulse amplitudes.
    pub fn amplitudes(&self) -> &[f64] {
        &self.amplitudes[..self.count]
    }

    /// The impulse times (s).
    pub fn times_s(&self) -> &[f64] {
        &self.times_s[..self.count]
    }

    /// The shaped unit step at `t_s`: the sum of the impulses up to `t_s`.
    pub fn step_fraction(&self, t_s: f64) -> f64 {
        self.amplitudes()
            .iter()
            .zip(self.times_s())
            .filter(|(_, t)| **t <= t_s)
            .map(|(a, _)| a)
            .sum()
    }
}

/// A controller whose hub-angle setpoint can move (so that it can follow a shaped one).
pub trait Tracking: Controller {
    /// The setpoint from now on (rad).
    fn set_theta_reference(&mut self, theta_ref: f64);
}

impl Tracking for Pd {
    fn set_theta_reference(&mut self, theta_ref: f64) {
        Pd::set_theta_reference(self, theta_ref);
    }
}

impl Tracking for Lqr {
    fn set_theta_reference(&mut self, theta_ref: f64) {
        Lqr::set_theta_reference(self, theta_ref);
    }
}

impl Tracking for Ampc {
    fn set_theta_reference(&mut self, theta_ref: f64) {
        Ampc::set_theta_reference(self, theta_ref);
    }
}

/// `inner` following the shaped step from the hub angle at the first sample to
/// `theta_ref`; a new setpoint is shaped from the shaped one where it stands.
#[derive(Debug, Clone)]
pub struct ShapedReference<C> {
    inner: C,
    shaper: Shaper,
    theta_ref: f64,
    start: Option<f64>,
    /// When the current step began (s).
    began_s: f64,
    /// The shaped setpoint of the last sample.
    last: f64,
    /// A new setpoint, taken at the next sample.
    retarget: Option<f64>,
}

impl<C: Tracking> ShapedReference<C> {
    /// `inner` with its setpoint shaped by `shaper` towards `theta_ref`.
    pub fn new(inner: C, shaper: Shaper, theta_ref: f64) -> Self {
        ShapedReference {
            inner,
            shaper,
            theta_ref,
            start: None,
            began_s: 0.0,
            last: 0.0,
            retarget: None,
        }
    }
}

/// A shaped reference can be retargeted: the next step starts at the next sample.
impl<C: Tracking> Tracking for ShapedReference<C> {
    fn set_theta_reference(&mut self, theta_ref: f64) {
        self.retarget = Some(theta_ref);
    }
}

impl<C: Tracking> Controller for ShapedReference<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let start = match (self.retarget.take(), self.start) {
            (Some(theta_ref), from) => {
                self.theta_ref = theta_ref;
                self.began_s = t_s;
                if from.is_some() { self.last } else { x[0] }
            }
            (None, Some(from)) => from,
            (None, None) => x[0],
        };
        self.start = Some(start);
        let fraction = self.shaper.step_fraction(t_s - self.began_s);
        let r = start + (self.theta_ref - start) * fraction;
        self.last = r;
        self.inner.set_theta_reference(r);
        self.inner.control(t_s, x)
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn follow(&mut self, model: &crate::model::FlexibleLink, input_bias: f64) {
        self.inner.follow(model, input_bias)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(w: f64, z: f64) -> Mode {
        Mode {
            natural_frequency_rad_s: w,
            damping_ratio: z,
            damped_frequency_rad_s: w * (1.0 - z * z).sqrt(),
        }
    }

    #[test]
    fn shaped_impulses_cancel_the_vibration_of_their_mode() {
        // The residual of impulses A_i at t_i on a mode (w, z) is
        // |sum A_i exp(z w t_i) exp(i w_d t_i)|: zero for ZV and ZVD, and for ZVD also
        // its derivative with respect to the frequency.
        for kind in [ShaperKind::Zv, ShaperKind::Zvd] {
            let (w, z) = (12.0, 0.05);
            let s = Shaper::new(kind, &mode(w, z)).unwrap();
            let wd = w * (1.0 - z * z).sqrt();
            let residual = |w_true: f64| {
                let wd_true = w_true * (1.0 - z * z).sqrt();
                let (mut re, mut im) = (0.0, 0.0);
                for (a, t) in s.amplitudes().iter().zip(s.times_s()) {
                    let e = a * (z * w_true * t).exp();
                    re += e * (wd_true * t).cos();
                    im += e * (wd_true * t).sin();
                }
                (re * re + im * im).sqrt()
            };
            assert!(residual(w) < 1e-14, "{kind}: {}", residual(w));
            assert!((s.amplitudes().iter().sum::<f64>() - 1.0).abs() < 1e-15);
            assert!((s.times_s()[1] - std::f64::consts::PI / wd).abs() < 1e-15);
            if kind == ShaperKind::Zvd {
                // Flat in frequency: a 1 % error leaves a residual of second order.
                assert!(residual(1.01 * w) < 1e-3, "{}", residual(1.01 * w));
            }
        }
    }

    #[test]
    fn an_overdamped_mode_has_no_shaper() {
        let e = Shaper::new(ShaperKind::Zv, &mode(10.0, 1.2)).unwrap_err();
        assert!(e.to_string().contains("shaper"), "{e}");
    }
}
