//! The emulator check's workload (issue 35): what `firmware/qemu-check` runs on a
//! Cortex-M under QEMU and `examples/selfcheck.rs` runs on the host beside it, so that
//! CI can compare the two line by line. The core's Cholesky factor and solve of a fixed
//! system, and its ZOH of a stiff oscillator chain in both roundings, in `f64` and in
//! `f32`, each number printed to 17 significant digits.

use core::fmt::{self, LowerExp, Write};

use nalgebra::{SMatrix, SVector};

use crate::Real;
use crate::cholesky::{cholesky_in_place, cholesky_solve};
use crate::discretize::{Discretization, discretize_with};

/// Unknowns of the system.
const N: usize = 6;

/// States of the ZOH's model.
pub const ZOH_STATES: usize = 4;

/// The ZOH's sample time (s).
pub const ZOH_STEP_S: f64 = 1e-3;

/// Every line of the check, to `out`.
pub fn run<W: Write>(out: &mut W) -> fmt::Result {
    solve::<f64, W>(out, "f64")?;
    solve::<f32, W>(out, "f32")?;
    zoh::<f64, W>(out, "f64")?;
    zoh::<f32, W>(out, "f32")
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

/// A hub and one mode as the link's model has them: `[[0, I], [-K, -D]]` with
/// stiffnesses 4e4 and 9e6 (s^-2, a 477 Hz mode) coupled, so that `||A T||` needs
/// balancing and squarings at 1 ms; the input drives the hub.
pub fn zoh_model<R: Real>() -> (SMatrix<R, ZOH_STATES, ZOH_STATES>, SVector<R, ZOH_STATES>) {
    let k = [[0.0, 0.0], [-4.0e4, 9.0e6]];
    let d = [[0.5, -0.2], [-3.0, 40.0]];
    let a = SMatrix::from_fn(|i, j| {
        R::from_f64(match (i < 2, j < 2) {
            (true, true) => 0.0,
            (true, false) => (i == j - 2) as u8 as f64,
            (false, true) => -k[i - 2][j],
            (false, false) => -d[i - 2][j - 2],
        })
    });
    let b = SVector::from_fn(|i, _| R::from_f64(if i == 2 { 25.0 } else { 0.0 }));
    (a, b)
}

/// `Ad` and `Bd` of [`zoh_model`] at [`ZOH_STEP_S`], separate and fused rounding.
fn zoh<R: Real + LowerExp, W: Write>(out: &mut W, precision: &str) -> fmt::Result {
    let (a, b) = zoh_model::<R>();
    let t = R::from_f64(ZOH_STEP_S);
    for (rounding, pair) in [
        (
            "separate",
            discretize_with::<ZOH_STATES, false, R>(&a, &b, t, Discretization::Zoh, None),
        ),
        (
            "fused",
            discretize_with::<ZOH_STATES, true, R>(&a, &b, t, Discretization::Zoh, None),
        ),
    ] {
        let Ok((ad, bd)) = pair else {
            return writeln!(out, "{precision} zoh {rounding}: refused");
        };
        for i in 0..ZOH_STATES {
            for j in 0..ZOH_STATES {
                let v = ad[(i, j)];
                writeln!(out, "{precision} zoh {rounding} Ad[{i},{j}] = {v:.16e}")?;
            }
        }
        for (i, v) in bd.iter().enumerate() {
            writeln!(out, "{precision} zoh {rounding} Bd[{i}] = {v:.16e}")?;
        }
    }
    Ok(())
}
