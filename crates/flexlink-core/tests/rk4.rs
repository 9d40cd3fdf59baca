//! RK4 against an analytic truth: on `x'' = -x` its error falls as `dt^4` (halving the
//! step divides it by 16, within 1: the next term of the expansion), in f64 and f32.

use flexlink_core::rk4::Rk4;

fn error_at_one(dt: f64) -> f64 {
    let mut rk = Rk4::<f64>::new(2);
    let mut x = [1.0, 0.0];
    let steps = (1.0 / dt).round() as usize;
    for _ in 0..steps {
        rk.step(&mut x, dt, |s, d| {
            d[0] = s[1];
            d[1] = -s[0];
            Ok::<(), ()>(())
        })
        .unwrap();
    }
    (x[0] - 1f64.cos()).abs()
}

#[test]
fn integrates_a_harmonic_oscillator_to_fourth_order() {
    let ratio = error_at_one(0.02) / error_at_one(0.01);
    assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
}

#[test]
fn f32_follows_f64_to_its_own_precision() {
    let (mut a, mut b) = (Rk4::<f64>::new(2), Rk4::<f32>::new(2));
    let (mut x, mut y) = ([1.0f64, 0.0], [1.0f32, 0.0]);
    for _ in 0..100 {
        a.step(&mut x, 0.01, |s, d| {
            d[0] = s[1];
            d[1] = -s[0];
            Ok::<(), ()>(())
        })
        .unwrap();
        b.step(&mut y, 0.01, |s, d| {
            d[0] = s[1];
            d[1] = -s[0];
            Ok::<(), ()>(())
        })
        .unwrap();
    }
    // 100 steps of a few roundings each at f32's epsilon: 1e-5 covers 100 x 8 x 1.2e-7.
    assert!((x[0] - y[0] as f64).abs() < 1e-5, "{} vs {}", x[0], y[0]);
    assert_eq!(a.dim(), 2);
    assert_eq!(Rk4::<f64>::new(99).dim(), flexlink_core::rk4::MAX_DIM);
}
