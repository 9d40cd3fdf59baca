//! Discretization of `x_dot = A x + B u` with the input held over one sample.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// How the linearized model is discretized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Discretization {
    /// Exact for a zero-order-held input: `Ad = e^(A T)`, `Bd = ∫_0^T e^(A s) ds B`.
    #[default]
    Zoh,
    /// Forward Euler: `Ad = I + A T`, `Bd = B T`.
    Euler,
}

/// Most squarings the ZOH takes: `||A T||_inf` up to `2^MAX_SQUARINGS / 2` (about
/// 1e19). A model stiffer than that at its sample time is no model a 64-bit controller
/// can discretize; it is refused instead of looping.
pub const MAX_SQUARINGS: u32 = 64;

/// Why a linearized model cannot be discretized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscretizeError {
    /// `A` or `B` has a NaN or an infinity.
    #[error("the linearized model is not finite (an entry of A or B is NaN or infinite)")]
    NonFinite,
    /// `||A T||` is beyond what scaling and squaring can take.
    #[error(
        "the linearized model is too stiff for the sample time: ||A T||_inf = {norm:e} \
         (at most {max:e})"
    )]
    TooStiff {
        /// `||A T||_inf`.
        norm: f64,
        /// The largest accepted norm.
        max: f64,
    },
}

/// Discretize `(A, B)` with sample time `t`.
///
/// ZOH uses scaling and squaring on the pair `E(h) = e^(A h)`, `G(h) = ∫_0^h e^(A s) ds`:
/// a Taylor series of order 12 at `h = t / 2^s` with `||A h||_inf <= 1/2` (truncation
/// below 1e-14), then `G(2h) = G(h) + E(h) G(h)`, `E(2h) = E(h)^2`.
pub fn discretize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    if !(a.iter().all(|v| v.is_finite()) && b.iter().all(|v| v.is_finite()) && t.is_finite()) {
        return Err(DiscretizeError::NonFinite);
    }
    let identity = SMatrix::<f64, N, N>::identity();
    match method {
        Discretization::Euler => Ok((identity + a * t, b * t)),
        Discretization::Zoh => {
            let norm = (0..N)
                .map(|r| a.row(r).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
                * t;
            let max = 0.5 * 2f64.powi(MAX_SQUARINGS as i32);
            if norm.is_nan() || norm > max {
                return Err(DiscretizeError::TooStiff { norm, max });
            }
            let squarings = if norm > 0.5 {
                (norm / 0.5).log2().ceil() as u32
            } else {
                0
            };
            let h = t / 2f64.powi(squarings as i32);
            let ah = a * h;
            // Horner: S = sum_{k=0}^{12} (A h)^k / (k+1)!  (so G = h S, E = I + A h S).
            const ORDER: usize = 12;
            let mut series = identity;
            for k in (1..=ORDER).rev() {
                series = identity + ah * series / (k as f64 + 1.0);
            }
            let mut e = identity + ah * series;
            let mut g_b = series * b * h;
            for _ in 0..squarings {
                g_b += e * g_b;
                e = e * e;
            }
            Ok((e, g_b))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_double_integrator_is_exact() {
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
        let b = SVector::<f64, 2>::new(0.0, 1.0);
        let t = 0.3;
        let (ad, bd) = discretize(&a, &b, t, Discretization::Zoh).unwrap();
        assert!((ad - SMatrix::<f64, 2, 2>::new(1.0, t, 0.0, 1.0)).norm() < 1e-15);
        assert!((bd - SVector::<f64, 2>::new(t * t / 2.0, t)).norm() < 1e-15);
    }

    #[test]
    fn zoh_of_fast_oscillator_matches_closed_form() {
        // x'' = -w^2 x with a large w T, so that squaring is exercised.
        let w: f64 = 40.0;
        let t = 0.2;
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, 0.0);
        let b = SVector::<f64, 2>::new(0.0, 1.0);
        let (ad, bd) = discretize(&a, &b, t, Discretization::Zoh).unwrap();
        let (c, s) = ((w * t).cos(), (w * t).sin());
        let exact = SMatrix::<f64, 2, 2>::new(c, s / w, -w * s, c);
        let exact_b = SVector::<f64, 2>::new((1.0 - c) / (w * w), s / w);
        assert!((ad - exact).norm() < 1e-11, "{}", (ad - exact).norm());
        assert!((bd - exact_b).norm() < 1e-13);
    }

    #[test]
    fn absurd_or_non_finite_models_are_refused_at_once() {
        // ||A T|| = 1e305: once ~4e9 squarings; now a typed error.
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, -1e308);
        let b = SVector::<f64, 2>::new(0.0, 1.0);
        assert!(matches!(
            discretize(&a, &b, 1e-3, Discretization::Zoh),
            Err(DiscretizeError::TooStiff { .. })
        ));
        let nan = SMatrix::<f64, 2, 2>::new(0.0, f64::NAN, 0.0, 0.0);
        for method in [Discretization::Zoh, Discretization::Euler] {
            assert_eq!(
                discretize(&nan, &b, 1e-3, method),
                Err(DiscretizeError::NonFinite)
            );
        }
        // The largest accepted norm still discretizes to finite numbers.
        let stiff = SMatrix::<f64, 2, 2>::new(0.0, 0.0, 0.0, -1e12);
        let (ad, bd) = discretize(&stiff, &b, 1e-3, Discretization::Zoh).unwrap();
        assert!(ad.iter().chain(bd.iter()).all(|v| v.is_finite()));
    }
}
