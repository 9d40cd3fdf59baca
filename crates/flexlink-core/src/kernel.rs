//! The small dense products of the hot loops (ZOH, horizon doubling, EKF covariance),
//! written once for every scalar and for two ways of rounding: `FMA = false` multiplies
//! and adds separately, `FMA = true` fuses them (one rounding). On a PC, `flexlink`
//! compiles both and picks one per process from what the CPU has; on a Cortex-M the
//! separate copy is the one to use (an M4F's or M7's FPU fuses only on request).
//!
//! Everything here is `#[inline(always)]`, so that a caller compiled with other target
//! features (AVX2 + FMA) gets a copy in those instructions.

use nalgebra::{SMatrix, SVector};

use crate::Real;

/// `a b + c`, fused into one rounding in the FMA copy.
#[inline(always)]
pub fn madd<const FMA: bool, R: Real>(a: R, b: R, c: R) -> R {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// `A B`, column by column as axpys of `A`'s columns (contiguous, so they vectorize).
#[inline(always)]
pub fn mul<const FMA: bool, const ROWS: usize, const K: usize, const C: usize, R: Real>(
    a: &SMatrix<R, ROWS, K>,
    b: &SMatrix<R, K, C>,
) -> SMatrix<R, ROWS, C> {
    let mut out = SMatrix::<R, ROWS, C>::zeros();
    let a = a.as_slice();
    for j in 0..C {
        let mut col = [R::ZERO; ROWS];
        for k in 0..K {
            let s = b[(k, j)];
            let a_k = &a[k * ROWS..(k + 1) * ROWS];
            for i in 0..ROWS {
                col[i] = madd::<FMA, R>(a_k[i], s, col[i]);
            }
        }
        out.column_mut(j).copy_from_slice(&col);
    }
    out
}

/// `A x`.
#[inline(always)]
pub fn mul_vec<const FMA: bool, const ROWS: usize, const K: usize, R: Real>(
    a: &SMatrix<R, ROWS, K>,
    x: &SVector<R, K>,
) -> SVector<R, ROWS> {
    mul::<FMA, ROWS, K, 1, R>(a, x)
}

/// `P' G P` for a symmetric `G`: both products in full (faster than three quarters of
/// them as dot products), the upper triangle mirrored so the result is exactly symmetric.
#[inline(always)]
pub fn symmetric_sandwich<const FMA: bool, const N: usize, R: Real>(
    p: &SMatrix<R, N, N>,
    g: &SMatrix<R, N, N>,
) -> SMatrix<R, N, N> {
    sandwich_transposed::<FMA, N, R>(&p.transpose(), p, g)
}

/// [`symmetric_sandwich`] with `P'` at hand.
#[inline(always)]
pub fn sandwich_transposed<const FMA: bool, const N: usize, R: Real>(
    p_t: &SMatrix<R, N, N>,
    p: &SMatrix<R, N, N>,
    g: &SMatrix<R, N, N>,
) -> SMatrix<R, N, N> {
    let gp = mul::<FMA, N, N, N, R>(g, p);
    let mut out = mul::<FMA, N, N, N, R>(p_t, &gp);
    for j in 0..N {
        for i in 0..j {
            out[(j, i)] = out[(i, j)];
        }
    }
    out
}
