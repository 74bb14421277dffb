//! Checks of one number of a model file, each error naming its field.

use super::error::{ModelError, Problem};
use super::types::MAX_MAGNITUDE;

/// A model-loading result.
pub(super) type Result<T> = core::result::Result<T, ModelError>;

/// `x`, if finite and within [`MAX_MAGNITUDE`].
pub(super) fn finite(field: &str, x: f64) -> Result<f64> {
    if !x.is_finite() {
        Err(ModelError::invalid(field, Problem::NotFinite))
    } else if x.abs() > MAX_MAGNITUDE {
        Err(ModelError::invalid(field, Problem::TooLarge(x)))
    } else {
        Ok(x)
    }
}

/// Every entry of `xs` finite and within [`MAX_MAGNITUDE`]; an error names
/// the entry (`field[k]`).
pub(super) fn finite_all(field: &str, xs: &[f64]) -> Result<()> {
    for (k, x) in xs.iter().enumerate() {
        finite(&format!("{field}[{k}]"), *x)?;
    }
    Ok(())
}

/// `x`, if finite and strictly positive.
pub(super) fn positive(field: &str, x: f64) -> Result<f64> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(field, Problem::NotPositive(x)))
    }
}

/// `x`, if finite and not negative.
pub(super) fn non_negative(field: &str, x: f64) -> Result<f64> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(field, Problem::Negative(x)))
    }
}

/// `x`, if a relative uncertainty: in `[0, 1)`.
pub(super) fn relative(field: &str, x: f64) -> Result<f64> {
    non_negative(field, x)?;
    if x < 1.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(
            field,
            Problem::Other(format!(
                "is {x}; a relative uncertainty must be below 1 (1.0 = ±100 %)"
            )),
        ))
    }
}
