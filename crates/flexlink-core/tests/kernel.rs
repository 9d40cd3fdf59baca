//! The core's products against nalgebra's, in both roundings and both precisions.

use flexlink_core::kernel::{mul, mul_vec, symmetric_sandwich};
use nalgebra::SMatrix;

fn sample<const R: usize, const C: usize>(seed: usize) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| (((i * 7 + j * 3 + seed * 5) % 11) as f64 - 5.0) / 7.0)
}

/// Both copies equal nalgebra's product to rounding: each entry is a sum of `K`
/// products, so `K` ulps of the sum of magnitudes bound the difference.
fn check_mul<const FMA: bool>() {
    let (a, b) = (sample::<5, 7>(1), sample::<7, 3>(2));
    let bound = 7.0 * f64::EPSILON * (a.abs() * b.abs()).max();
    assert!((mul::<FMA, 5, 7, 3, f64>(&a, &b) - a * b).amax() <= bound);
    let x = sample::<7, 1>(3);
    assert!((mul_vec::<FMA, 5, 7, f64>(&a, &x) - a * x).amax() <= bound);
}

#[test]
fn products_equal_nalgebra() {
    check_mul::<false>();
    check_mul::<true>();
}

#[test]
fn the_f32_product_is_within_its_own_rounding() {
    let (a, b) = (sample::<5, 7>(1), sample::<7, 3>(2));
    let (a32, b32) = (a.map(|v| v as f32), b.map(|v| v as f32));
    // The inputs' own rounding (one f32 ulp each) and K roundings of the sums.
    let bound = 9.0 * f32::EPSILON as f64 * (a.abs() * b.abs()).max();
    let product = mul::<false, 5, 7, 3, f32>(&a32, &b32).map(|v| v as f64);
    assert!((product - a * b).amax() <= bound);
}

#[test]
fn sandwich_is_symmetric_and_right() {
    let p = sample::<6, 6>(4);
    let g0 = sample::<6, 6>(5);
    let g = g0 + g0.transpose();
    let s = symmetric_sandwich::<false, 6, f64>(&p, &g);
    assert_eq!(s, s.transpose());
    let exact = p.transpose() * g * p;
    // Two products of 6 terms each: 12 roundings of entries below |P|'|G||P|.
    let bound = 12.0 * f64::EPSILON * (p.abs().transpose() * g.abs() * p.abs()).max();
    assert!((s - exact).amax() <= bound);
}
