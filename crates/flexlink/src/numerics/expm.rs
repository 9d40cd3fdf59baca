//! nalgebra's matrix exponential (Higham's scaling and squaring with Padé 13) behind a
//! check of its input: on an infinite norm it squares `u64::MAX` times (its squaring
//! count is the norm's `log2` cast to an integer), so no door may hand it one.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, DimMin, DimMinimum, OMatrix};

use super::discretize::{DiscretizeError, MAX_SQUARINGS};

/// `e^m`, refused when `m` has a NaN or an infinity, or when `||m||_1` is beyond the
/// norm whose squarings `MAX_SQUARINGS` (64) bounds (the same limit as the controllers'
/// own ZOH). Below it the result is nalgebra's, bit for bit.
pub fn checked_exp<D>(m: &OMatrix<f64, D, D>) -> Result<OMatrix<f64, D, D>, DiscretizeError>
where
    D: DimMin<D, Output = D>,
    DefaultAllocator: Allocator<D, D> + Allocator<DimMinimum<D, D>> + Allocator<D>,
{
    if !m.iter().all(|v| v.is_finite()) {
        return Err(DiscretizeError::NonFinite);
    }
    let norm = (0..m.ncols())
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let max = 0.5 * 2f64.powi(MAX_SQUARINGS as i32);
    // f64::max skips NaN, so a NaN entry is looked for itself.
    if norm > max || m.iter().any(|v| !v.is_finite()) {
        return Err(DiscretizeError::TooStiff { norm, max });
    }
    Ok(m.exp())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix2};

    #[test]
    fn equals_nalgebra_below_the_limit() {
        let m = Matrix2::new(0.0, 1.0, -4.0, -0.2) * 0.3;
        assert_eq!(checked_exp(&m).unwrap(), m.exp());
    }

    #[test]
    fn refuses_what_would_loop_or_overflow() {
        // An infinite entry sends nalgebra's squaring count to u64::MAX.
        let inf = DMatrix::from_row_slice(2, 2, &[0.0, f64::INFINITY, 0.0, 0.0]);
        assert_eq!(checked_exp(&inf), Err(DiscretizeError::NonFinite));
        let huge = DMatrix::from_row_slice(2, 2, &[0.0, 1e300, -1e300, 0.0]);
        assert!(matches!(
            checked_exp(&huge),
            Err(DiscretizeError::TooStiff { .. })
        ));
    }
}
