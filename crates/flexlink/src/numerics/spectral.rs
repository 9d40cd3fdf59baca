//! Eigenvalues of small dense matrices with a bounded iteration, for stability tests on
//! matrices a user's input shaped (nalgebra's `complex_eigenvalues` may loop or unwrap).

use nalgebra::{Complex, DMatrix, Schur};

/// Schur iterations before the eigenvalues are declared not found.
const MAX_SCHUR_ITERATIONS: usize = 10_000;

/// The eigenvalues of `m`, or `None` when the Schur iteration does not converge (a
/// non-finite or pathological matrix).
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let schur = Schur::try_new(m.clone(), f64::EPSILON, MAX_SCHUR_ITERATIONS)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// The largest `|z|` over the eigenvalues of `m` (infinite if they cannot be found):
/// below 1, the sampled loop `x+ = m x` is stable.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    eigenvalues(m).map_or(f64::INFINITY, |zs| {
        zs.iter().fold(0.0f64, |r, z| r.max(z.norm()))
    })
}
