//! Dense Cholesky factorization and solves for the small symmetric positive definite
//! systems of the MPC move (row-major, in place, allocation-free).

use crate::Real;

/// Cholesky `M = L L'` of a row-major `n x n` matrix, `L` in the lower triangle; a
/// pivot below `1e-15` of its own diagonal entry (all but rounding of that row cancelled)
/// is reported as `(row, pivot)`. Relative to its own row, so that a block of very
/// different scale (a slack's penalty) does not make a well-posed row look singular.
pub fn cholesky_in_place<R: Real>(m: &mut [R], n: usize) -> Result<(), (usize, R)> {
    let tiny = R::from_f64(1e-15);
    for j in 0..n {
        let diagonal = m[j * n + j];
        let mut d = diagonal;
        for k in 0..j {
            d -= m[j * n + k] * m[j * n + k];
        }
        if d.is_nan() || d <= diagonal.abs() * tiny {
            return Err((j, d));
        }
        let d = d.sqrt();
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= m[i * n + k] * m[j * n + k];
            }
            m[i * n + j] = s / d;
        }
    }
    Ok(())
}

/// Solve `L L' x = v` in place with the factor from [`cholesky_in_place`].
pub fn cholesky_solve<R: Real>(l: &[R], n: usize, v: &mut [R]) {
    for i in 0..n {
        let mut s = v[i];
        for k in 0..i {
            s -= l[i * n + k] * v[k];
        }
        v[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = v[i];
        for k in i + 1..n {
            s -= l[k * n + i] * v[k];
        }
        v[i] = s / l[i * n + i];
    }
}
