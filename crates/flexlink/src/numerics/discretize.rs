//! Discretization of `x_dot = A x + B u` with the input held over one sample.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::kernel::{KernelWork, dispatch, mul, mul_vec};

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

/// Highest Taylor order of the ZOH series (reached at `||A h|| = 1/2`).
const MAX_ORDER: usize = 16;

/// The smallest Taylor order `m` whose tail bound `theta^(m+1) / (m+2)!` (of the series
/// `S = sum_k (A h)^k / (k+1)!`, `theta = ||A h||_inf <= 1/2`) is below the unit roundoff:
/// order 9 for the paper's model at 1 ms (`theta = 0.14`), 12 or so at `theta = 1/2`.
fn taylor_order(theta: f64) -> usize {
    let mut term = theta / 2.0; // theta^(m+1) / (m+2)! at m = 0
    for m in 0..MAX_ORDER {
        if term <= f64::EPSILON / 2.0 {
            return m.max(1);
        }
        term *= theta / (m as f64 + 3.0);
    }
    MAX_ORDER
}

/// `1 / (k+1)!` for `k = 0..=MAX_ORDER`, divided out once at compile time: a chain of
/// divisions per coefficient and call cost a third of the 1-mode ZOH.
const SERIES_COEFFICIENTS: [f64; MAX_ORDER + 1] = {
    let mut c = [1.0; MAX_ORDER + 1];
    let mut k = 1;
    while k <= MAX_ORDER {
        c[k] = c[k - 1] / (k + 1) as f64;
        k += 1;
    }
    c
};

/// `S = sum_{k=0}^{m} X^k / (k+1)!` by Paterson–Stockmeyer: the powers `X^2..X^p`
/// (`p ~ sqrt(m+1)`), then Horner in `X^p` over blocks of `p` coefficients, about
/// `2 sqrt(m)` matrix products instead of `m`.
#[inline(always)] // compiled into each kernel's copy (see `kernel`)
fn phi1_series<const N: usize, const FMA: bool>(
    x: &SMatrix<f64, N, N>,
    m: usize,
) -> SMatrix<f64, N, N> {
    let identity = SMatrix::<f64, N, N>::identity();
    let p = ((m + 1) as f64).sqrt().ceil() as usize;
    // powers[j] = X^j for j = 0..=p (at most 5 for m <= 16, on the stack).
    let mut powers = [identity; 6];
    powers[1] = *x;
    for j in 2..=p {
        powers[j] = mul::<FMA, N, N, N>(&powers[j - 1], x);
    }
    let blocks = (m + 1).div_ceil(p);
    let mut acc = SMatrix::<f64, N, N>::zeros();
    for blk in (0..blocks).rev() {
        let mut part = SMatrix::<f64, N, N>::zeros();
        for (j, power) in powers.iter().enumerate().take(p) {
            let k = blk * p + j;
            if k <= m {
                part += power * SERIES_COEFFICIENTS[k];
            }
        }
        acc = if blk + 1 == blocks {
            part
        } else {
            mul::<FMA, N, N, N>(&acc, &powers[p]) + part
        };
    }
    acc
}

/// `||M||_inf`.
pub(crate) fn inf_norm<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    (0..N)
        .map(|r| m.row(r).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Most balancing sweeps (each is O(N^2); two or three suffice for the link's models).
const MAX_BALANCING_SWEEPS: usize = 10;

/// Parlett & Reinsch's balancing (LAPACK's `dgebal`, scaling only): `D^-1 A D` with `D`
/// diagonal powers of two (so exact in floating point), row and column norms made
/// comparable. The link's `[[0, I], [-M^-1 K, -M^-1 D]]` has `||A||` near `omega_max^2`
/// but a spectral radius near `omega_max`; balancing brings the norm down to the
/// latter, and scaling and squaring needs that many fewer squarings.
pub(crate) fn balance<const N: usize>(a: &SMatrix<f64, N, N>) -> (SMatrix<f64, N, N>, [f64; N]) {
    let mut m = *a;
    let mut d = [1.0; N];
    for _ in 0..MAX_BALANCING_SWEEPS {
        let mut converged = true;
        for i in 0..N {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..N).filter(|j| *j != i) {
                c += m[(j, i)].abs();
                r += m[(i, j)].abs();
            }
            // Nothing to balance, or nothing finite to balance with (the loops below
            // would never end on an infinity).
            if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c >= r * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * total {
                converged = false;
                d[i] *= f;
                for j in 0..N {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (m, d)
}

/// Squarings that bring `norm` to at most 1/2.
pub(crate) fn squarings_for(norm: f64) -> u32 {
    if norm > 0.5 {
        (norm / 0.5).log2().ceil() as u32
    } else {
        0
    }
}

/// Discretize `(A, B)` with sample time `t`.
///
/// ZOH uses scaling and squaring on the pair `E(h) = e^(A h)`, `G(h) = ∫_0^h e^(A s) ds`:
/// a Taylor series at `h = t / 2^s` with `||A h||_inf <= 1/2`, of the lowest order whose
/// truncation is below rounding (`taylor_order`), evaluated by Paterson–Stockmeyer, then
/// `G(2h) = G(h) + E(h) G(h)`, `E(2h) = E(h)^2`. When squarings are needed, `A` is
/// balanced first (`e^(A T) = D e^(D^-1 A D T) D^-1`) if that saves some.
pub fn discretize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    discretize_dispatched(a, b, t, method, None)
}

/// A diagonal scaling for the ZOH, found once (balancing a model's Jacobian at rest)
/// and reused at every sample: the link's structure, and with it the scaling that suits
/// it, does not change with the state. Any such scaling is an exact similarity; only
/// the number of squarings depends on how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balancing<const N: usize> {
    d: [f64; N],
}

impl<const N: usize> Balancing<N> {
    /// The balancing of `a` (none if `a` is not finite).
    pub fn of(a: &SMatrix<f64, N, N>) -> Self {
        if a.iter().all(|v| v.is_finite()) {
            Balancing { d: balance(a).1 }
        } else {
            Self::none()
        }
    }

    /// No scaling.
    pub fn none() -> Self {
        Balancing { d: [1.0; N] }
    }
}

/// [`discretize`] with a scaling found beforehand instead of balancing `a` anew.
pub fn discretize_balanced<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
    balancing: &Balancing<N>,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    discretize_dispatched(a, b, t, method, Some(&balancing.d))
}

/// [`discretize_with`] in the active kernel's copy.
#[inline(always)] // so that each caller keeps its own specialized copy
fn discretize_dispatched<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
    scaling: Option<&[f64; N]>,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    struct Zoh<'a, const N: usize> {
        a: &'a SMatrix<f64, N, N>,
        b: &'a SVector<f64, N>,
        t: f64,
        method: Discretization,
        scaling: Option<&'a [f64; N]>,
    }
    impl<const N: usize> KernelWork for Zoh<'_, N> {
        type Output = Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Self::Output {
            discretize_with::<N, FMA>(self.a, self.b, self.t, self.method, self.scaling)
        }
    }
    dispatch(Zoh {
        a,
        b,
        t,
        method,
        scaling,
    })
}

/// [`discretize`] in kernel copy `FMA` (see `kernel`), with the diagonal scaling
/// `scaling`, or balancing `a` here when `None`.
#[inline(always)]
pub(crate) fn discretize_with<const N: usize, const FMA: bool>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
    scaling: Option<&[f64; N]>,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    if !(a.iter().all(|v| v.is_finite()) && b.iter().all(|v| v.is_finite()) && t.is_finite()) {
        return Err(DiscretizeError::NonFinite);
    }
    match method {
        Discretization::Euler => Ok((SMatrix::<f64, N, N>::identity() + a * t, b * t)),
        Discretization::Zoh => {
            let chosen = choose(a, t, scaling)?;
            match chosen.scaling {
                None => Ok(zoh::<N, FMA>(a, b, t, chosen.norm)),
                Some((balanced, d)) => {
                    let scaled_b = SVector::<f64, N>::from_fn(|i, _| b[i] / d[i]);
                    let (e, g_b) = zoh::<N, FMA>(&balanced, &scaled_b, t, chosen.norm);
                    Ok((
                        SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, j)] * d[i] / d[j]),
                        SVector::<f64, N>::from_fn(|i, _| g_b[i] * d[i]),
                    ))
                }
            }
        }
    }
}

/// The matrix the ZOH series runs on: `A` itself or, when that saves squarings, its
/// balanced `D^-1 A D` and `D`; `norm` is that matrix's `||. t||_inf`.
struct Choice<const N: usize> {
    scaling: Option<(SMatrix<f64, N, N>, [f64; N])>,
    norm: f64,
}

/// `scaling`: a diagonal `D` to use, or `None` to balance `a` here.
fn choose<const N: usize>(
    a: &SMatrix<f64, N, N>,
    t: f64,
    scaling: Option<&[f64; N]>,
) -> Result<Choice<N>, DiscretizeError> {
    let norm = inf_norm(a) * t;
    let max = 0.5 * 2f64.powi(MAX_SQUARINGS as i32);
    if norm.is_nan() || norm > max {
        return Err(DiscretizeError::TooStiff { norm, max });
    }
    let unscaled = Choice {
        scaling: None,
        norm,
    };
    if squarings_for(norm) == 0 {
        return Ok(unscaled);
    }
    let (balanced, d) = match scaling {
        None => balance(a),
        Some(d) => (
            SMatrix::<f64, N, N>::from_fn(|i, j| a[(i, j)] * d[j] / d[i]),
            *d,
        ),
    };
    let balanced_norm = inf_norm(&balanced) * t;
    if squarings_for(balanced_norm) >= squarings_for(norm) {
        return Ok(unscaled);
    }
    Ok(Choice {
        scaling: Some((balanced, d)),
        norm: balanced_norm,
    })
}

/// How the ZOH of a model is computed: for the bench's flop counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZohPlan {
    /// Squarings after the series.
    pub squarings: u32,
    /// Taylor order of the series.
    pub order: usize,
    /// Whether `A` was balanced first.
    pub balanced: bool,
}

impl ZohPlan {
    /// The plan [`discretize`] follows for `(a, t)` with [`Discretization::Zoh`].
    pub fn of<const N: usize>(a: &SMatrix<f64, N, N>, t: f64) -> Result<Self, DiscretizeError> {
        let chosen = choose(a, t, None)?;
        let squarings = squarings_for(chosen.norm);
        Ok(ZohPlan {
            squarings,
            order: taylor_order(chosen.norm / 2f64.powi(squarings as i32)),
            balanced: chosen.scaling.is_some(),
        })
    }

    /// Floating-point operations for `N = n` states (a multiply-add counts 2), as
    /// `phi1_series`, `zoh` and the unscaling do them; the balancing sweeps (O(n^2))
    /// are left out.
    pub fn flops(&self, n: usize) -> u64 {
        let (n, m) = (n as u64, self.order as u64);
        let product = 2 * n * n * n;
        let p = ((m + 1) as f64).sqrt().ceil() as u64;
        let blocks = (m + 1).div_ceil(p);
        let series = (p - 1) * product + (blocks - 1) * (product + n * n) + (m + 1) * 2 * n * n;
        let start = product + n * n + 2 * n * n + n; // E = I + Ah S, G b = S b h
        let squarings = self.squarings as u64 * (product + 2 * n * n + n);
        let unscale = if self.balanced { 2 * n * n + 2 * n } else { 0 };
        series + start + squarings + unscale
    }
}

/// The ZOH pair by scaling and squaring, `norm = ||A t||_inf`.
#[inline(always)]
pub(crate) fn zoh<const N: usize, const FMA: bool>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    norm: f64,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let squarings = squarings_for(norm);
    let h = t / 2f64.powi(squarings as i32);
    let ah = a * h;
    // S = sum_k (A h)^k / (k+1)!, so that G = h S and E = I + A h S.
    let series = phi1_series::<N, FMA>(&ah, taylor_order(norm / 2f64.powi(squarings as i32)));
    let mut e = SMatrix::<f64, N, N>::identity() + mul::<FMA, N, N, N>(&ah, &series);
    let mut g_b = mul_vec::<FMA, N, N>(&series, b) * h;
    for _ in 0..squarings {
        g_b += mul_vec::<FMA, N, N>(&e, &g_b);
        e = mul::<FMA, N, N, N>(&e, &e);
    }
    (e, g_b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_coefficients_are_the_inverse_factorials() {
        // (k+1)! is an exact f64 up to 17!, so 1/(k+1)! is one correctly rounded
        // division; the table's chain of k+1 divisions may differ by k+1 roundings.
        let mut factorial = 1.0;
        for (k, c) in SERIES_COEFFICIENTS.iter().enumerate() {
            factorial *= (k + 1) as f64;
            let exact = 1.0 / factorial;
            assert!(
                (c - exact).abs() <= (k + 1) as f64 * f64::EPSILON * exact,
                "k = {k}"
            );
        }
    }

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

    /// The former evaluation: order-12 Horner at `||A h|| <= 1/2`.
    fn reference(
        a: &SMatrix<f64, 6, 6>,
        b: &SVector<f64, 6>,
        t: f64,
    ) -> (SMatrix<f64, 6, 6>, SVector<f64, 6>) {
        let norm = (0..6)
            .map(|r| a.row(r).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
            * t;
        let s = if norm > 0.5 {
            (norm / 0.5).log2().ceil() as i32
        } else {
            0
        };
        let h = t / 2f64.powi(s);
        let (i, ah) = (SMatrix::<f64, 6, 6>::identity(), a * h);
        let mut series = i;
        for k in (1..=20).rev() {
            series = i + ah * series / (k as f64 + 1.0);
        }
        let (mut e, mut g) = (i + ah * series, series * b * h);
        for _ in 0..s {
            g += e * g;
            e = e * e;
        }
        (e, g)
    }

    #[test]
    fn lower_orders_and_paterson_stockmeyer_equal_a_long_series() {
        assert_eq!(taylor_order(0.14), 9);
        assert!(taylor_order(0.5) <= 13);
        for scale in [0.001, 0.14, 0.5, 3.0, 266.0] {
            let mut a = SMatrix::<f64, 6, 6>::from_fn(|r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0);
            let n = (0..6)
                .map(|r| a.row(r).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            a *= scale / n;
            let b = SVector::<f64, 6>::from_fn(|r, _| 1.0 / (r as f64 + 1.0));
            let (ad, bd) = discretize(&a, &b, 1.0, Discretization::Zoh).unwrap();
            let (ad0, bd0) = reference(&a, &b, 1.0);
            // Truncation below the unit roundoff per series; squarings amplify rounding
            // like the reference's, by up to ||E||^s: relative 1e-12.
            let rel = |x: f64, y: f64| x / (1.0 + y);
            assert!(rel((ad - ad0).norm(), ad0.norm()) < 1e-12, "scale {scale}");
            assert!(rel((bd - bd0).norm(), bd0.norm()) < 1e-12, "scale {scale}");
        }
    }

    #[test]
    fn balancing_ends_on_extreme_and_infinite_entries() {
        for v in [1e308, f64::INFINITY, f64::NAN, 1e-308] {
            let a = SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, 0.0, -v, 2.0, 3.0, 0.0, -1.0);
            let (_, d) = balance(&a);
            assert!(d.iter().all(|x| *x > 0.0), "{v}: {d:?}");
            let _ = Balancing::of(&a);
        }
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
