//! Discretization of `x_dot = A x + B u` with the input held over one sample, for any
//! scalar and either rounding of the products (`FMA`, see [`crate::kernel`]).

use nalgebra::{SMatrix, SVector};

use crate::Real;
use crate::kernel::{mul, mul_vec};

/// How the linearized model is discretized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum Discretization {
    /// Exact for a zero-order-held input: `Ad = e^(A T)`, `Bd = ∫_0^T e^(A s) ds B`.
    #[default]
    Zoh,
    /// Forward Euler: `Ad = I + A T`, `Bd = B T`.
    Euler,
}

/// Most squarings the ZOH takes: `||A T||_inf` up to `2^MAX_SQUARINGS / 2` (about
/// 1e19). A model stiffer than that at its sample time is no model a controller can
/// discretize; it is refused instead of looping.
pub const MAX_SQUARINGS: u32 = 64;

/// The largest `||A T||_inf` accepted: `2^MAX_SQUARINGS / 2`.
const MAX_NORM: f64 = (1u64 << (MAX_SQUARINGS - 1)) as f64;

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
/// `S = sum_k (A h)^k / (k+1)!`, `theta = ||A h||_inf <= 1/2`) is below the unit
/// roundoff of `R`: in `f64`, order 9 for the paper's model at 1 ms (`theta = 0.14`),
/// 12 or so at `theta = 1/2`.
pub fn taylor_order<R: Real>(theta: R) -> usize {
    let mut term = theta / R::from_f64(2.0); // theta^(m+1) / (m+2)! at m = 0
    for m in 0..MAX_ORDER {
        if term <= R::EPSILON / R::from_f64(2.0) {
            return m.max(1);
        }
        term *= theta / R::from_f64(m as f64 + 3.0);
    }
    MAX_ORDER
}

/// `1 / (k+1)!` for `k = 0..=MAX_ORDER`, divided out once at compile time (in `f64`,
/// then rounded to the scalar): a chain of divisions per coefficient and call cost a
/// third of the 1-mode ZOH.
pub const SERIES_COEFFICIENTS: [f64; MAX_ORDER + 1] = {
    let mut c = [1.0; MAX_ORDER + 1];
    let mut k = 1;
    while k <= MAX_ORDER {
        c[k] = c[k - 1] / (k + 1) as f64;
        k += 1;
    }
    c
};

/// Paterson–Stockmeyer's block size for order `m`: `ceil(sqrt(m + 1))`.
fn block_size(m: usize) -> usize {
    let mut p = 1;
    while p * p < m + 1 {
        p += 1;
    }
    p
}

/// `2^k`, exactly.
fn pow2<R: Real>(k: u32) -> R {
    let mut v = R::ONE;
    for _ in 0..k {
        v *= R::from_f64(2.0);
    }
    v
}

/// `S = sum_{k=0}^{m} X^k / (k+1)!` by Paterson–Stockmeyer: the powers `X^2..X^p`
/// (`p ~ sqrt(m+1)`), then Horner in `X^p` over blocks of `p` coefficients, about
/// `2 sqrt(m)` matrix products instead of `m`.
#[inline(always)] // compiled into each kernel's copy (see `kernel`)
fn phi1_series<const N: usize, const FMA: bool, R: Real>(
    x: &SMatrix<R, N, N>,
    m: usize,
) -> SMatrix<R, N, N> {
    let identity = SMatrix::<R, N, N>::identity();
    let p = block_size(m);
    // powers[j] = X^j for j = 0..=p (at most 5 for m <= 16, on the stack).
    let mut powers = [identity; 6];
    powers[1] = *x;
    for j in 2..=p {
        powers[j] = mul::<FMA, N, N, N, R>(&powers[j - 1], x);
    }
    let blocks = (m + 1).div_ceil(p);
    let mut acc = SMatrix::<R, N, N>::zeros();
    for blk in (0..blocks).rev() {
        let mut part = SMatrix::<R, N, N>::zeros();
        for (j, power) in powers.iter().enumerate().take(p) {
            let k = blk * p + j;
            if k <= m {
                part += power * R::from_f64(SERIES_COEFFICIENTS[k]);
            }
        }
        acc = if blk + 1 == blocks {
            part
        } else {
            mul::<FMA, N, N, N, R>(&acc, &powers[p]) + part
        };
    }
    acc
}

/// `||M||_inf`.
pub fn inf_norm<const N: usize, R: Real>(m: &SMatrix<R, N, N>) -> R {
    (0..N)
        .map(|r| m.row(r).iter().fold(R::ZERO, |s, v| s + v.abs()))
        .fold(R::ZERO, R::max)
}

/// Most balancing sweeps (each is O(N^2); two or three suffice for the link's models).
const MAX_BALANCING_SWEEPS: usize = 10;

/// Parlett & Reinsch's balancing (LAPACK's `dgebal`, scaling only): `D^-1 A D` with `D`
/// diagonal powers of two (so exact in floating point), row and column norms made
/// comparable. The link's `[[0, I], [-M^-1 K, -M^-1 D]]` has `||A||` near `omega_max^2`
/// but a spectral radius near `omega_max`; balancing brings the norm down to the
/// latter, and scaling and squaring needs that many fewer squarings.
pub fn balance<const N: usize, R: Real>(a: &SMatrix<R, N, N>) -> (SMatrix<R, N, N>, [R; N]) {
    let two = R::from_f64(2.0);
    let four = R::from_f64(4.0);
    let mut m = *a;
    let mut d = [R::ONE; N];
    for _ in 0..MAX_BALANCING_SWEEPS {
        let mut converged = true;
        for i in 0..N {
            let (mut c, mut r) = (R::ZERO, R::ZERO);
            for j in (0..N).filter(|j| *j != i) {
                c += m[(j, i)].abs();
                r += m[(i, j)].abs();
            }
            // Nothing to balance, or nothing finite to balance with (the loops below
            // would never end on an infinity).
            if c == R::ZERO || r == R::ZERO || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let total = c + r;
            let mut f = R::ONE;
            while c < r / two {
                f *= two;
                c *= four;
            }
            while c >= r * two {
                f /= two;
                c /= four;
            }
            if (c + r) / f < R::from_f64(0.95) * total {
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
pub fn squarings_for<R: Real>(norm: R) -> u32 {
    let half = R::from_f64(0.5);
    if norm > half {
        (norm / half).log2().ceil().to_f64() as u32
    } else {
        0
    }
}

/// A diagonal scaling for the ZOH, found once (balancing a model's Jacobian at rest)
/// and reused at every sample: the link's structure, and with it the scaling that suits
/// it, does not change with the state. Any such scaling is an exact similarity; only
/// the number of squarings depends on how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balancing<const N: usize, R = f64> {
    d: [R; N],
}

impl<const N: usize, R: Real> Balancing<N, R> {
    /// The balancing of `a` (none if `a` is not finite).
    pub fn of(a: &SMatrix<R, N, N>) -> Self {
        if a.iter().all(|v| v.is_finite()) {
            Balancing { d: balance(a).1 }
        } else {
            Self::none()
        }
    }

    /// No scaling.
    pub fn none() -> Self {
        Balancing { d: [R::ONE; N] }
    }

    /// The diagonal of `D`.
    pub fn diagonal(&self) -> &[R; N] {
        &self.d
    }
}

/// Discretize `(A, B)` with sample time `t` in kernel copy `FMA`, with the diagonal
/// scaling `scaling`, or balancing `a` here when `None`.
///
/// ZOH uses scaling and squaring on the pair `E(h) = e^(A h)`, `G(h) = ∫_0^h e^(A s) ds`:
/// a Taylor series at `h = t / 2^s` with `||A h||_inf <= 1/2`, of the lowest order whose
/// truncation is below rounding ([`taylor_order`]), evaluated by Paterson–Stockmeyer,
/// then `G(2h) = G(h) + E(h) G(h)`, `E(2h) = E(h)^2`. When squarings are needed, `A` is
/// balanced first (`e^(A T) = D e^(D^-1 A D T) D^-1`) if that saves some.
#[inline(always)]
pub fn discretize_with<const N: usize, const FMA: bool, R: Real>(
    a: &SMatrix<R, N, N>,
    b: &SVector<R, N>,
    t: R,
    method: Discretization,
    scaling: Option<&[R; N]>,
) -> Result<(SMatrix<R, N, N>, SVector<R, N>), DiscretizeError> {
    if !(a.iter().all(|v| v.is_finite()) && b.iter().all(|v| v.is_finite()) && t.is_finite()) {
        return Err(DiscretizeError::NonFinite);
    }
    match method {
        Discretization::Euler => Ok((SMatrix::<R, N, N>::identity() + a * t, b * t)),
        Discretization::Zoh => {
            let chosen = choose(a, t, scaling)?;
            match chosen.scaling {
                None => Ok(zoh::<N, FMA, R>(a, b, t, chosen.norm)),
                Some((balanced, d)) => {
                    let scaled_b = SVector::<R, N>::from_fn(|i, _| b[i] / d[i]);
                    let (e, g_b) = zoh::<N, FMA, R>(&balanced, &scaled_b, t, chosen.norm);
                    Ok((
                        SMatrix::<R, N, N>::from_fn(|i, j| e[(i, j)] * d[i] / d[j]),
                        SVector::<R, N>::from_fn(|i, _| g_b[i] * d[i]),
                    ))
                }
            }
        }
    }
}

/// The matrix the ZOH series runs on: `A` itself or, when that saves squarings, its
/// balanced `D^-1 A D` and `D`; `norm` is that matrix's `||. t||_inf`.
struct Choice<const N: usize, R> {
    scaling: Option<(SMatrix<R, N, N>, [R; N])>,
    norm: R,
}

/// `scaling`: a diagonal `D` to use, or `None` to balance `a` here.
fn choose<const N: usize, R: Real>(
    a: &SMatrix<R, N, N>,
    t: R,
    scaling: Option<&[R; N]>,
) -> Result<Choice<N, R>, DiscretizeError> {
    let norm = inf_norm(a) * t;
    if norm.is_nan() || norm > R::from_f64(MAX_NORM) {
        return Err(DiscretizeError::TooStiff {
            norm: norm.to_f64(),
            max: MAX_NORM,
        });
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
            SMatrix::<R, N, N>::from_fn(|i, j| a[(i, j)] * d[j] / d[i]),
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
    /// The plan [`discretize_with`] follows for `(a, t)` with [`Discretization::Zoh`].
    pub fn of<const N: usize, R: Real>(
        a: &SMatrix<R, N, N>,
        t: R,
    ) -> Result<Self, DiscretizeError> {
        let chosen = choose(a, t, None)?;
        let squarings = squarings_for(chosen.norm);
        Ok(ZohPlan {
            squarings,
            order: taylor_order(chosen.norm / pow2::<R>(squarings)),
            balanced: chosen.scaling.is_some(),
        })
    }

    /// Floating-point operations for `N = n` states (a multiply-add counts 2), as
    /// `phi1_series`, `zoh` and the unscaling do them; the balancing sweeps (O(n^2))
    /// are left out.
    pub fn flops(&self, n: usize) -> u64 {
        let (n, m) = (n as u64, self.order as u64);
        let product = 2 * n * n * n;
        let p = block_size(self.order) as u64;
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
pub fn zoh<const N: usize, const FMA: bool, R: Real>(
    a: &SMatrix<R, N, N>,
    b: &SVector<R, N>,
    t: R,
    norm: R,
) -> (SMatrix<R, N, N>, SVector<R, N>) {
    let squarings = squarings_for(norm);
    let scale = pow2::<R>(squarings);
    let h = t / scale;
    let ah = a * h;
    // S = sum_k (A h)^k / (k+1)!, so that G = h S and E = I + A h S.
    let series = phi1_series::<N, FMA, R>(&ah, taylor_order(norm / scale));
    let mut e = SMatrix::<R, N, N>::identity() + mul::<FMA, N, N, N, R>(&ah, &series);
    let mut g_b = mul_vec::<FMA, N, N, R>(&series, b) * h;
    for _ in 0..squarings {
        g_b += mul_vec::<FMA, N, N, R>(&e, &g_b);
        e = mul::<FMA, N, N, N, R>(&e, &e);
    }
    (e, g_b)
}
