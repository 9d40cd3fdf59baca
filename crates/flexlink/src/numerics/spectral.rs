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

/// Sweeps of the SVD's and the symmetric eigensolver's QR iteration before they are
/// declared not converged (nalgebra's own default is no limit: on a NaN it never ends).
/// The matrices here are at most a few dozen wide; a converging one needs a few per
/// column.
const MAX_QR_ITERATIONS: usize = 10_000;

/// The singular values of `m` in decreasing order, or `None` when the iteration does
/// not converge (a non-finite or pathological matrix).
pub fn singular_values(m: &DMatrix<f64>) -> Option<nalgebra::DVector<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    nalgebra::SVD::try_new(m.clone(), false, false, f64::EPSILON, MAX_QR_ITERATIONS)
        .map(|svd| svd.singular_values)
}

/// The SVD of `m` with both factors (for least-squares solves), or `None` as
/// [`singular_values`].
pub fn svd(m: &DMatrix<f64>) -> Option<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    nalgebra::SVD::try_new(m.clone(), true, true, f64::EPSILON, MAX_QR_ITERATIONS)
}

/// The eigendecomposition of the symmetric `m`, or `None` as [`singular_values`].
pub fn symmetric_eigen(m: &DMatrix<f64>) -> Option<nalgebra::SymmetricEigen<f64, nalgebra::Dyn>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, MAX_QR_ITERATIONS)
}
