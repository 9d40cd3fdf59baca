//! The emulator check's workload (issue 35): what `firmware/qemu-check` runs on a
//! Cortex-M under QEMU and `examples/selfcheck.rs` runs on the host beside it, so that
//! CI can compare the two line by line. The core's Cholesky factor and solve of a fixed
//! system in `f64` and in `f32`, each unknown printed to 17 significant digits.

use core::fmt::{self, LowerExp, Write};

use crate::Real;
use crate::cholesky::{cholesky_in_place, cholesky_solve};

/// Unknowns of the system.
const N: usize = 6;

/// Every line of the check, to `out`.
pub fn run<W: Write>(out: &mut W) -> fmt::Result {
    solve::<f64, W>(out, "f64")?;
    solve::<f32, W>(out, "f32")
}

/// The Hilbert matrix of order 6 plus the identity (symmetric positive definite, its
/// condition about 2.6) against the right-hand side `1..=6`.
fn solve<R: Real + LowerExp, W: Write>(out: &mut W, precision: &str) -> fmt::Result {
    let mut m = [R::ZERO; N * N];
    for i in 0..N {
        for j in 0..N {
            let hilbert = R::ONE / R::from_f64((i + j + 1) as f64);
            m[i * N + j] = if i == j { hilbert + R::ONE } else { hilbert };
        }
    }
    if let Err((row, pivot)) = cholesky_in_place(&mut m, N) {
        return writeln!(
            out,
            "{precision} not positive definite at row {row}: {pivot:e}"
        );
    }
    let mut v = [R::ZERO; N];
    for (i, x) in v.iter_mut().enumerate() {
        *x = R::from_f64((i + 1) as f64);
    }
    cholesky_solve(&m, N, &mut v);
    for (i, x) in v.iter().enumerate() {
        writeln!(out, "{precision} x[{i}] = {x:.16e}")?;
    }
    Ok(())
}
