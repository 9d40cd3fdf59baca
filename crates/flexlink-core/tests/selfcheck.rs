//! The emulator check's workload solves its system: each precision's solution of
//! `(H6 + I) x = (1..=6)` has a residual within the backward-error bound of a Cholesky
//! solve, `n eps |A| |x|` (infinity norms), so that the lines QEMU and the host compare
//! are a solve, not noise.

fn solutions(precision: &str, lines: &str) -> Vec<f64> {
    lines
        .lines()
        .filter(|l| l.starts_with(&format!("{precision} x[")))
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

/// The ZOH lines are the exact discretization: the top blocks of `exp([[A, B], [0, 0]] T)`
/// (nalgebra's Padé exponential, an independent method), to the rounding that the
/// squarings grow (by 2^s at most; `||A T|| ~ 9e3` before balancing, so s <= 15):
/// relative 1e-11 in f64, 1e-2 in f32 (whose inputs already round the 9e6 stiffness).
#[test]
fn the_zoh_lines_are_the_exponential_of_the_augmented_matrix() {
    use flexlink_core::selfcheck::{ZOH_STATES, ZOH_STEP_S, zoh_model};
    use nalgebra::DMatrix;
    let n = ZOH_STATES;
    let (a, b) = zoh_model::<f64>();
    let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = a[(i, j)] * ZOH_STEP_S;
        }
        m[(i, n)] = b[i] * ZOH_STEP_S;
    }
    let exact = m.exp();
    let mut out = String::new();
    flexlink_core::selfcheck::run(&mut out).unwrap();
    let scale = exact.amax();
    for (precision, tolerance) in [("f64", 1e-11), ("f32", 1e-2)] {
        for rounding in ["separate", "fused"] {
            let prefix = format!("{precision} zoh {rounding} ");
            let lines: Vec<&str> = out.lines().filter(|l| l.starts_with(&prefix)).collect();
            assert_eq!(lines.len(), n * n + n, "{out}");
            for line in lines {
                let (name, value) = line[prefix.len()..].split_once(" = ").unwrap();
                let value: f64 = value.parse().unwrap();
                let (i, j) = match name.strip_prefix("Ad[") {
                    Some(ij) => {
                        let (i, j) = ij.trim_end_matches(']').split_once(',').unwrap();
                        (i.parse().unwrap(), j.parse().unwrap())
                    }
                    None => (name[3..name.len() - 1].parse().unwrap(), n),
                };
                let err = (value - exact[(i, j)]).abs();
                assert!(
                    err <= tolerance * scale,
                    "{line}: exact {:e}",
                    exact[(i, j)]
                );
            }
        }
    }
}
