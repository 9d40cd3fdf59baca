//! What a converged fit says about its parameters: the covariance `s^2 (J'J)^-1` of the
//! estimates, their correlations, the conditioning of the problem and whether the data
//! determine every parameter at all.

use nalgebra::DMatrix;

/// A direction of the parameters the data determine this many times worse than the
/// best-determined one (in column-normalized coordinates) counts as undetermined: its
/// standard error would be a million times the best one's, and a true null direction
/// (a scaling family) shows up near `1e-7` here, the accuracy of the difference-quotient
/// sensitivities, ten times beyond it.
pub const MAX_CONDITION_NUMBER: f64 = 1e6;

/// A parameter is named in the reason when it moves along the undetermined direction
/// by at least this share of the unknown that moves most.
const NAMED_SHARE: f64 = 0.2;

/// What the normal matrix says about the parameters.
pub struct Covariance {
    /// `s^2 (J'J)^-1` for the first `p` unknowns (`None` when not identifiable).
    pub covariance: Option<DMatrix<f64>>,
    /// `sigma_max / sigma_min` of the column-normalized Jacobian.
    pub condition_number: f64,
    /// Why the parameters are not identifiable, when they are not.
    pub unidentifiable: Option<String>,
}

/// The covariance and the diagnosis of a fit from its normal matrix `normal = J'J`
/// (weighted residuals by the unknowns `z`, parameter `j` being `z_j scales[j]`, now
/// at `at[j]`; its first `p` rows the reported parameters, the rest nuisance unknowns
/// like initial states, or none when they were eliminated beforehand), `residuals`
/// residuals and `unknowns` unknowns in all, at residual sum of squares `ssr`.
#[allow(clippy::too_many_arguments)]
pub fn covariance(
    normal: &DMatrix<f64>,
    residuals: usize,
    unknowns: usize,
    scales: &[f64],
    at: &[f64],
    ssr: f64,
    p: usize,
    names: &[String],
) -> Covariance {
    let n = normal.nrows();
    let norms: Vec<f64> = (0..n).map(|c| normal[(c, c)].max(0.0).sqrt()).collect();
    if let Some(c) = norms.iter().position(|v| *v == 0.0 || !v.is_finite()) {
        return Covariance {
            covariance: None,
            condition_number: f64::INFINITY,
            unidentifiable: Some(format!(
                "`{}` does not change the simulated measurements at all",
                names[c]
            )),
        };
    }
    // The normal matrix of the column-normalized Jacobian: unit diagonal, its
    // eigenvalues the squared singular values.
    let normalized = DMatrix::from_fn(n, n, |a, b| normal[(a, b)] / (norms[a] * norms[b]));
    let Some(eig) = crate::numerics::symmetric_eigen(&normalized) else {
        return Covariance {
            covariance: None,
            condition_number: f64::INFINITY,
            unidentifiable: Some(
                "the normal matrix's eigenvalues could not be found (its iteration did not \
                 converge): the sensitivities are numerically pathological"
                    .into(),
            ),
        };
    };
    let (mut lo, mut hi) = (0, 0);
    for i in 0..n {
        if eig.eigenvalues[i] < eig.eigenvalues[lo] {
            lo = i;
        }
        if eig.eigenvalues[i] > eig.eigenvalues[hi] {
            hi = i;
        }
    }
    let ratio = eig.eigenvalues[hi] / eig.eigenvalues[lo].max(0.0);
    let condition_number = ratio.sqrt();
    if condition_number.is_nan() || condition_number > MAX_CONDITION_NUMBER {
        let v: Vec<f64> = eig.eigenvectors.column(lo).iter().copied().collect();
        let list = undetermined(&v, &norms, scales, at, p, names);
        return Covariance {
            covariance: None,
            condition_number,
            unidentifiable: Some(format!(
                "the data do not determine {list} separately: changing them together along \
                 one direction leaves the fit unchanged (condition number {condition_number:.2e} \
                 > {MAX_CONDITION_NUMBER:e}); fix one of them, or calibrate it, and fit the rest"
            )),
        };
    }
    let dof = residuals.saturating_sub(unknowns).max(1) as f64;
    let s2 = ssr / dof;
    // (J'J)^-1 = D^-1 (normal)^-1 D^-1.
    let inv = eig.eigenvectors.clone()
        * DMatrix::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l))
        * eig.eigenvectors.transpose();
    let cov = DMatrix::from_fn(p, p, |a, b| {
        s2 * inv[(a, b)] / (norms[a] * norms[b]) * scales[a] * scales[b]
    });
    Covariance {
        covariance: Some(cov),
        condition_number,
        unidentifiable: None,
    }
}

/// The unknowns that move along the undetermined direction `v` (of the normalized
/// normal matrix, `norms` its columns' norms), largest first, as a list of names: the
/// parameters' moves relative to their estimate `at` (absolute for the nuisance unknowns
/// after the first `p`).
fn undetermined(
    v: &[f64],
    norms: &[f64],
    scales: &[f64],
    at: &[f64],
    p: usize,
    names: &[String],
) -> String {
    let n = v.len();
    // The undetermined direction as relative changes of the parameters at the
    // estimate (absolute ones for the nuisance unknowns): who moves along it.
    let moves: Vec<f64> = (0..n)
        .map(|i| {
            let relative = if i < p && at[i] != 0.0 {
                scales[i] / at[i].abs()
            } else {
                1.0
            };
            (v[i] / norms[i] * relative).abs()
        })
        .collect();
    let largest = moves.iter().copied().fold(0.0, f64::max);
    let mut named: Vec<(f64, &str)> = (0..n)
        .filter(|&i| moves[i] >= NAMED_SHARE * largest)
        .map(|i| (moves[i], names[i].as_str()))
        .collect();
    named.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    named
        .iter()
        .map(|(_, k)| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// MATLAB's fit: `100 (1 - |y - y_hat| / |y - mean(y)|)` (%).
pub fn fit_percent(y: &[f64], y_hat: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let err: f64 = y.iter().zip(y_hat).map(|(a, b)| (a - b).powi(2)).sum();
    let spread: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    if spread == 0.0 {
        return if err == 0.0 { 100.0 } else { f64::NEG_INFINITY };
    }
    100.0 * (1.0 - (err / spread).sqrt())
}

/// Root mean square.
pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|a| a * a).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The normalized autocorrelation of `r` at lags `0..=lags` (lag 0 is 1).
pub fn autocorrelation(r: &[f64], lags: usize) -> Vec<f64> {
    let n = r.len();
    let mean = r.iter().sum::<f64>() / n.max(1) as f64;
    let c0: f64 = r.iter().map(|a| (a - mean).powi(2)).sum();
    (0..=lags.min(n.saturating_sub(1)))
        .map(|l| {
            if c0 == 0.0 {
                return 0.0;
            }
            (0..n - l)
                .map(|k| (r[k] - mean) * (r[k + l] - mean))
                .sum::<f64>()
                / c0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_regression_covariance_matches_the_textbook() {
        // y = a + b t with unit-variance residuals: cov = s^2 (X'X)^-1 in closed form.
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let j = DMatrix::from_fn(10, 2, |r, c| if c == 0 { 1.0 } else { t[r] });
        let names = ["a".to_string(), "b".to_string()];
        let c = covariance(
            &j.tr_mul(&j),
            10,
            2,
            &[1.0, 1.0],
            &[1.0, 1.0],
            8.0,
            2,
            &names,
        );
        let cov = c.covariance.unwrap();
        // X'X = [[10, 45], [45, 285]], det 825; s^2 = 8 / 8 = 1.
        assert!((cov[(0, 0)] - 285.0 / 825.0).abs() < 1e-12);
        assert!((cov[(0, 1)] + 45.0 / 825.0).abs() < 1e-12);
        assert!((cov[(1, 1)] - 10.0 / 825.0).abs() < 1e-12);
    }

    #[test]
    fn a_scaling_family_is_named() {
        let j = DMatrix::from_fn(10, 3, |r, c| match c {
            0 => r as f64,
            1 => 2.0 * r as f64, // the same direction as column 0
            _ => 1.0,
        });
        let names = ["a".to_string(), "b".to_string(), "c".to_string()];
        let c = covariance(&j.tr_mul(&j), 10, 3, &[1.0; 3], &[1.0; 3], 1.0, 3, &names);
        let why = c.unidentifiable.unwrap();
        assert!(
            why.contains("`a`") && why.contains("`b`") && !why.contains("`c`"),
            "{why}"
        );
    }

    #[test]
    fn fit_percent_is_matlabs() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(fit_percent(&y, &y), 100.0);
        assert!((fit_percent(&y, &[2.0, 2.0, 2.0]) - 0.0).abs() < 1e-12);
        let ac = autocorrelation(&[1.0, -1.0, 1.0, -1.0], 1);
        assert!((ac[0] - 1.0).abs() < 1e-12 && ac[1] < -0.7);
    }
}
