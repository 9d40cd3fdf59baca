//! The core's Cholesky solve against independent truths: its backward error is the
//! textbook bound (Higham, *Accuracy and Stability*, Thm. 10.4: `|dH| <= c n eps |L||L'|`,
//! here taken as `4 n^2 eps ||H||`), it agrees with nalgebra's factorization to the
//! forward bound `kappa(H)` times that, and the f32 solve stays within the same bound
//! at f32's epsilon of the f64 one.

use flexlink_core::Real;
use flexlink_core::cholesky::{cholesky_in_place, cholesky_solve};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// `H = A A' + n I / 10` (symmetric positive definite, condition at most a few
/// hundred for entries of `A` in [-1, 1]) and a right-hand side.
fn system() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>)> {
    (1usize..=12).prop_flat_map(|n| {
        (
            Just(n),
            prop::collection::vec(-1.0f64..1.0, n * n),
            prop::collection::vec(-1.0f64..1.0, n),
        )
            .prop_map(|(n, a, g)| {
                let a = DMatrix::from_row_slice(n, n, &a);
                let h = &a * a.transpose() + DMatrix::identity(n, n) * (n as f64 / 10.0);
                let rows: Vec<f64> = (0..n * n).map(|k| h[(k / n, k % n)]).collect();
                (n, rows, g)
            })
    })
}

fn solve<R: Real>(h: &[f64], g: &[f64], n: usize) -> Vec<R> {
    let mut l: Vec<R> = h.iter().map(|v| R::from_f64(*v)).collect();
    let mut x: Vec<R> = g.iter().map(|v| R::from_f64(*v)).collect();
    cholesky_in_place(&mut l, n).expect("positive definite");
    cholesky_solve(&l, n, &mut x);
    x
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn condition(h: &DMatrix<f64>) -> f64 {
    let e = h.clone().symmetric_eigen().eigenvalues;
    e.max() / e.min()
}

proptest! {
    #[test]
    fn the_f64_solve_is_backward_stable_and_agrees_with_nalgebra((n, h, g) in system()) {
        let x = solve::<f64>(&h, &g, n);
        let hm = DMatrix::from_row_slice(n, n, &h);
        let residual = &hm * DVector::from_column_slice(&x) - DVector::from_column_slice(&g);
        let bound = 4.0 * (n * n) as f64 * f64::EPSILON;
        let scale = hm.abs().row_sum().max() * inf_norm(&x);
        prop_assert!(residual.amax() <= bound * scale, "residual {} > {}", residual.amax(), bound * scale);
        let oracle = hm.clone().cholesky().expect("SPD").solve(&DVector::from_column_slice(&g));
        let diff: Vec<f64> = x.iter().zip(oracle.iter()).map(|(a, b)| a - b).collect();
        let kappa = condition(&hm);
        prop_assert!(inf_norm(&diff) <= 2.0 * kappa * bound * oracle.amax());
    }

    #[test]
    fn the_f32_solve_stays_within_its_forward_bound((n, h, g) in system()) {
        let x64 = solve::<f64>(&h, &g, n);
        let x32 = solve::<f32>(&h, &g, n);
        let hm = DMatrix::from_row_slice(n, n, &h);
        let kappa = condition(&hm);
        // The data's own rounding to f32 (one eps each) and the solve's backward error.
        let bound = kappa * (4.0 * (n * n) as f64 + 2.0) * f32::EPSILON as f64;
        let diff: Vec<f64> = x32.iter().zip(&x64).map(|(a, b)| a.to_f64() - b).collect();
        prop_assert!(inf_norm(&diff) <= bound * inf_norm(&x64), "{} > {}", inf_norm(&diff), bound * inf_norm(&x64));
    }
}

#[test]
fn a_singular_or_non_finite_matrix_is_refused_with_its_row() {
    // Rank one: the second pivot is all rounding.
    let mut rank_one = [1.0, 2.0, 2.0, 4.0];
    assert_eq!(
        cholesky_in_place(&mut rank_one, 2).map_err(|(row, _)| row),
        Err(1)
    );
    let mut nan = [f32::NAN, 0.0, 0.0, 1.0];
    assert_eq!(
        cholesky_in_place(&mut nan, 2).map_err(|(row, _)| row),
        Err(0)
    );
    let mut negative = [1.0, 0.0, 0.0, -1.0];
    assert_eq!(
        cholesky_in_place(&mut negative, 2).map_err(|(row, _)| row),
        Err(1)
    );
}
