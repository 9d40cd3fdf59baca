//! Why a model cannot be built or evaluated, and the checks that name the parameter.

use thiserror::Error;

/// Errors of model construction and evaluation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("invalid parameter `{name}`: {reason}")]
    /// A physical parameter is out of range.
    InvalidParameter {
        /// The parameter.
        name: String,
        /// Why.
        reason: String,
    },
    #[error(
        "mass matrix is singular or not positive definite at this state (Schur complement {schur:e}); check `rigid_inertia` against `coupling`^2/`modal_mass`"
    )]
    /// The mass matrix is not positive definite at this state.
    SingularMassMatrix {
        /// The Schur complement that should be positive.
        schur: f64,
    },
    #[error("state has a non-finite entry at index {index}")]
    /// A state component is NaN or infinite.
    NonFiniteState {
        /// Which component.
        index: usize,
    },
    #[error("state has length {got}, expected {expected}")]
    /// A state vector of the wrong length.
    StateLength {
        /// Its length.
        got: usize,
        /// The model's state count.
        expected: usize,
    },
}

/// The core's evaluation errors are the model's.
impl From<flexlink_core::link::LinkError> for ModelError {
    fn from(e: flexlink_core::link::LinkError) -> Self {
        use flexlink_core::link::LinkError;
        match e {
            LinkError::SingularMassMatrix { schur } => ModelError::SingularMassMatrix { schur },
            LinkError::NonFiniteState { index } => ModelError::NonFiniteState { index },
            LinkError::StateLength { got, expected } => ModelError::StateLength { got, expected },
        }
    }
}

pub(crate) fn invalid(name: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::InvalidParameter {
        name: name.into(),
        reason: reason.into(),
    }
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn require_positive(name: &str, value: f64) -> Result<(), ModelError> {
    if !value.is_finite() {
        return Err(invalid(name, format!("must be finite, got {value:?}")));
    }
    if value <= 0.0 {
        return Err(invalid(name, format!("must be positive, got {value:?}")));
    }
    Ok(())
}

/// Of the factors `(name, value, power)` of a product `prod value^power` that overflowed
/// or vanished, the one whose order of magnitude contributes most, `|power log10|value||`:
/// the key to blame when no single input is out of range but their product is.
/// Returns its name and value.
pub(crate) fn blame<'a>(factors: &[(&'a str, f64, f64)]) -> (&'a str, f64) {
    factors
        .iter()
        .filter(|(_, v, _)| *v != 0.0)
        .max_by(|a, b| {
            let weight = |(_, v, power): &(&str, f64, f64)| (power * v.abs().log10()).abs();
            weight(a).total_cmp(&weight(b))
        })
        .or(factors.first())
        .map_or(("", f64::NAN), |(name, v, _)| (*name, *v))
}

/// Check that `value` is finite and not negative.
pub(crate) fn require_non_negative(name: &str, value: f64) -> Result<(), ModelError> {
    if !value.is_finite() {
        return Err(invalid(name, format!("must be finite, got {value:?}")));
    }
    if value < 0.0 {
        return Err(invalid(
            name,
            format!("must not be negative, got {value:?}"),
        ));
    }
    Ok(())
}
