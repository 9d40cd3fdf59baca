//! The emulator check's workload solves its system: each precision's solution of
//! `(H6 + I) x = (1..=6)` has a residual within the backward-error bound of a Cholesky
//! solve, `n eps |A| |x|` (infinity norms), so that the lines QEMU and the host compare
//! are a solve, not noise.

fn solutions(precision: &str, lines: &str) -> Vec<f64> {
    lines
        .lines()
        .filter(|l| l.starts_with(precision))
        .map(|l| l.rsplit(" = ").next().unwrap().parse::<f64>().unwrap())
        .collect()
}

#[test]
fn each_precision_solves_the_system_within_its_backward_error() {
    let mut out = String::new();
    flexlink_core::selfcheck::run(&mut out).unwrap();
    let n = 6;
    let a = |i: usize, j: usize| 1.0 / (i + j + 1) as f64 + if i == j { 1.0 } else { 0.0 };
    let norm_a = (0..n)
        .map(|i| (0..n).map(|j| a(i, j)).sum::<f64>())
        .fold(0.0, f64::max);
    for (precision, eps) in [("f64", f64::EPSILON), ("f32", f32::EPSILON as f64)] {
        let x = solutions(precision, &out);
        assert_eq!(x.len(), n, "{out}");
        let norm_x = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let r: f64 = (0..n).map(|j| a(i, j) * x[j]).sum::<f64>() - (i + 1) as f64;
            let bound = n as f64 * eps * norm_a * norm_x;
            assert!(r.abs() <= bound, "{precision} row {i}: {r} > {bound}");
        }
    }
}
