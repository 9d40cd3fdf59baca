//! The core's ZOH against closed forms, a long series, and itself in `f32`.

use flexlink_core::discretize::{
    Balancing, Discretization, DiscretizeError, SERIES_COEFFICIENTS, ZohPlan, balance,
    discretize_with, taylor_order,
};
use nalgebra::{SMatrix, SVector};

type Pair<const N: usize> = (SMatrix<f64, N, N>, SVector<f64, N>);

fn discretize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
) -> Result<Pair<N>, DiscretizeError> {
    discretize_with::<N, false, f64>(a, b, t, method, None)
}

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

/// The former evaluation: order-20 Horner at `||A h|| <= 1/2`.
fn reference(a: &SMatrix<f64, 6, 6>, b: &SVector<f64, 6>, t: f64) -> Pair<6> {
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

fn test_matrix(scale: f64) -> (SMatrix<f64, 6, 6>, SVector<f64, 6>) {
    let mut a = SMatrix::<f64, 6, 6>::from_fn(|r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0);
    let n = (0..6)
        .map(|r| a.row(r).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    a *= scale / n;
    (a, SVector::<f64, 6>::from_fn(|r, _| 1.0 / (r as f64 + 1.0)))
}

const SCALES: [f64; 5] = [0.001, 0.14, 0.5, 3.0, 266.0];

#[test]
fn lower_orders_and_paterson_stockmeyer_equal_a_long_series() {
    assert_eq!(taylor_order(0.14f64), 9);
    assert!(taylor_order(0.5f64) <= 13);
    for scale in SCALES {
        let (a, b) = test_matrix(scale);
        for fma in [false, true] {
            let (ad, bd) = if fma {
                discretize_with::<6, true, f64>(&a, &b, 1.0, Discretization::Zoh, None)
            } else {
                discretize(&a, &b, 1.0, Discretization::Zoh)
            }
            .unwrap();
            let (ad0, bd0) = reference(&a, &b, 1.0);
            // Truncation below the unit roundoff per series; squarings amplify rounding
            // like the reference's, by up to ||E||^s: relative 1e-12.
            let rel = |x: f64, y: f64| x / (1.0 + y);
            assert!(rel((ad - ad0).norm(), ad0.norm()) < 1e-12, "scale {scale}");
            assert!(rel((bd - bd0).norm(), bd0.norm()) < 1e-12, "scale {scale}");
        }
    }
}

/// In `f32` the series stops at `f32`'s roundoff (a lower order) and the result is the
/// `f64` one to what `f32` can hold: the input's rounding (`eps32 ||A T||`) grown by
/// the squarings like any rounding, `2^s` at most.
#[test]
fn the_f32_zoh_is_the_f64_one_to_single_precision() {
    assert!(taylor_order(0.14f32) < taylor_order(0.14f64));
    for scale in SCALES {
        let (a, b) = test_matrix(scale);
        let (ad, bd) = discretize(&a, &b, 1.0, Discretization::Zoh).unwrap();
        let (a32, b32) = (a.map(|v| v as f32), b.map(|v| v as f32));
        let (ad32, bd32) =
            discretize_with::<6, false, f32>(&a32, &b32, 1.0, Discretization::Zoh, None).unwrap();
        let plan = ZohPlan::of(&a, 1.0).unwrap();
        let bound = 64.0 * f32::EPSILON as f64 * 2f64.powi(plan.squarings as i32);
        let rel = |x: f64, y: f64| x / (1.0 + y);
        let ad_err = (ad32.map(|v| v as f64) - ad).norm();
        let bd_err = (bd32.map(|v| v as f64) - bd).norm();
        assert!(rel(ad_err, ad.norm()) < bound, "scale {scale}: {ad_err:e}");
        assert!(rel(bd_err, bd.norm()) < bound, "scale {scale}: {bd_err:e}");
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
    // In f32 the same refusal (the bound is the same number).
    let a32 = a.map(|v| v as f32);
    let b32 = b.map(|v| v as f32);
    assert!(matches!(
        discretize_with::<2, false, f32>(&a32, &b32, 1e-3, Discretization::Zoh, None),
        Err(DiscretizeError::TooStiff { .. } | DiscretizeError::NonFinite)
    ));
}
