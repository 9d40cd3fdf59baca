//! The discrete algebraic Riccati equation
//! `P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q`, by the structured doubling algorithm
//! (Chu, Fan, Lin & Wang 2004): quadratically convergent, no eigenvector computation,
//! and it copes with eigenvalues of `A` on the unit circle (rigid-body modes,
//! integrators) as long as they are stabilizable and detectable. Design-time code: it
//! allocates.

use nalgebra::{DMatrix, DVector};

/// Why the DARE has no stabilizing solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no stabilizing Riccati solution: {reason}")]
pub struct RiccatiError {
    /// What went wrong, in words.
    pub reason: String,
}

/// Doubling steps before giving up; each squares the error, 60 is far beyond need.
const MAX_DOUBLINGS: usize = 60;

/// The stabilizing solution `P` of the DARE for `(a, b, q, r)` with one input (`r`
/// scalar).
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Result<DMatrix<f64>, RiccatiError> {
    let n = a.nrows();
    let fail = |why: &str| RiccatiError {
        reason: why.to_string(),
    };
    if !(r > 0.0 && r.is_finite()) {
        return Err(fail("the input weight must be positive"));
    }
    let mut ak = a.clone();
    let mut gk = b * b.transpose() / r;
    let mut hk = q.clone();
    let identity = DMatrix::<f64>::identity(n, n);
    for _ in 0..MAX_DOUBLINGS {
        let w = (&identity + &gk * &hk).lu();
        let w_a = w.solve(&ak).ok_or_else(|| fail("I + G H is singular"))?;
        let w_g = w.solve(&gk).ok_or_else(|| fail("I + G H is singular"))?;
        let g_next = &gk + &ak * &w_g * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w_a;
        let a_next = &ak * &w_a;
        let change = (&h_next - &hk).norm();
        hk = (&h_next + h_next.transpose()) * 0.5;
        gk = (&g_next + g_next.transpose()) * 0.5;
        ak = a_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(fail("the iteration diverged (an unstabilizable mode?)"));
        }
        // The change shrinks quadratically; stop at rounding level.
        if change <= 1e-14 * hk.norm().max(f64::MIN_POSITIVE) {
            return stabilizing(a, b, q, r, hk).map_err(&fail);
        }
    }
    Err(fail(
        "the doubling did not converge (a mode on the unit circle that the weights do not see?)",
    ))
}

/// Largest relative Riccati residual accepted from the doubling: far above its rounding
/// (1e-15 here), far below a wrong answer.
const MAX_RESIDUAL: f64 = 1e-9;

/// `p` if it solves the DARE and stabilizes the loop; the doubling converges to
/// something even when no stabilizing solution exists (an unreachable unstable mode).
fn stabilizing(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
    p: DMatrix<f64>,
) -> Result<DMatrix<f64>, &'static str> {
    if relative_residual(a, b, q, r, &p) > MAX_RESIDUAL {
        return Err("the doubling converged to no solution (an unstabilizable mode?)");
    }
    let k = lqr_gain(a, b, r, &p);
    let closed = a - b * k.transpose();
    if super::spectral::spectral_radius(&closed) >= 1.0 {
        return Err("the closed loop is not stable (a mode the input cannot reach?)");
    }
    Ok(p)
}

/// The LQR gain `K = (R + B'PB)^-1 B'PA` for the Riccati solution `p` (`u = -K x`).
pub fn lqr_gain(a: &DMatrix<f64>, b: &DVector<f64>, r: f64, p: &DMatrix<f64>) -> DVector<f64> {
    let pb = p * b;
    let denominator = r + b.dot(&pb);
    a.transpose() * pb / denominator
}

/// `||A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q|| / max(||P||, ||Q||)` (Frobenius): how well
/// `p` satisfies the DARE.
pub fn relative_residual(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
    p: &DMatrix<f64>,
) -> f64 {
    let k = lqr_gain(a, b, r, p);
    let pb = p * b;
    let r_bpb = r + b.dot(&pb);
    let residual = a.transpose() * p * a - p - &k * k.transpose() * r_bpb + q;
    residual.norm() / p.norm().max(q.norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_dare_matches_its_closed_form() {
        // n = 1: p^2 b^2 - p (a^2 - 1) b^2... solve p = a^2 p - a^2 p^2 b^2/(r + b^2 p) + q
        // i.e. b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0, the positive root.
        let (a, b, q, r): (f64, f64, f64, f64) = (1.2, 0.5, 2.0, 3.0);
        let (qa, qb, qc) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
        let exact = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let p = solve_dare(
            &DMatrix::from_element(1, 1, a),
            &DVector::from_element(1, b),
            &DMatrix::from_element(1, 1, q),
            r,
        )
        .unwrap();
        // Rounding of a handful of flops on O(10) numbers.
        assert!(
            (p[(0, 0)] - exact).abs() < 1e-12 * exact,
            "{} vs {exact}",
            p[(0, 0)]
        );
    }

    #[test]
    fn double_integrator_solution_satisfies_the_equation_and_stabilizes() {
        // A marginally stable pair (both eigenvalues at 1), only the position weighted.
        let t = 0.01;
        let a = DMatrix::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]);
        let b = DVector::from_column_slice(&[0.5 * t * t, t]);
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let p = solve_dare(&a, &b, &q, 0.1).unwrap();
        assert!(relative_residual(&a, &b, &q, 0.1, &p) < 1e-12);
        let k = lqr_gain(&a, &b, 0.1, &p);
        let closed = &a - &b * k.transpose();
        let radius = super::super::spectral::spectral_radius(&closed);
        assert!(radius < 1.0, "closed-loop spectral radius {radius}");
    }

    #[test]
    fn an_unseen_unstable_mode_has_no_stabilizing_solution() {
        // x2 is unstable, not controllable: no stabilizing solution exists.
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 1.5]);
        let b = DVector::from_column_slice(&[1.0, 0.0]);
        let q = DMatrix::identity(2, 2);
        let e = solve_dare(&a, &b, &q, 1.0).unwrap_err();
        assert!(e.to_string().contains("stabiliz"), "{e}");
    }
}
