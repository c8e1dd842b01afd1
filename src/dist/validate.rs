//! Parameter checks shared by the distributions' constructors.
//!
//! Each helper returns the checked value or a [`ParamError`] naming the
//! distribution and parameter and saying what was expected and what was given.

use std::fmt;

use crate::dist::ParamError;
use crate::error::Result;

/// A parameter name with an index, displayed as `name[i]` (built only when an error is).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Indexed<'a>(pub(crate) &'a str, pub(crate) usize);

impl fmt::Display for Indexed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}]", self.0, self.1)
    }
}

/// A [`ParamError`].
pub(crate) fn invalid(
    dist: &'static str,
    param: impl fmt::Display,
    reason: impl Into<String>,
) -> ParamError {
    ParamError {
        dist,
        param: param.to_string(),
        reason: reason.into(),
    }
}

/// `x` must be finite (not NaN, not infinite).
pub(crate) fn finite(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(dist, param, format!("must be finite, got {x}")))
    }
}

/// `x` must be positive and finite.
pub(crate) fn positive(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    if x > 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(
            dist,
            param,
            format!("must be positive and finite, got {x}"),
        ))
    }
}

/// `x` must be a positive, finite, normal (not subnormal) number: a scale or a width. Below
/// `f64::MIN_POSITIVE` (2.2·10⁻³⁰⁸) the density, 1 / scale, overflows to +∞.
pub(crate) fn scale(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    let x = positive(dist, &param, x)?;
    if x < f64::MIN_POSITIVE {
        return Err(invalid(
            dist,
            param,
            format!(
                "must be at least 2.2e-308 (f64::MIN_POSITIVE), got {x:e}: below it the density \
                 is too large for an f64 (for a point mass, use Delta)"
            ),
        ));
    }
    Ok(x)
}

/// The largest shape or concentration parameter accepted (10¹⁰): the log-densities of Beta,
/// Gamma and Dirichlet subtract log-gamma terms of about shape · ln(shape), so in f64 their
/// absolute error grows with the shape (measured against 60-digit arithmetic: 3·10⁻⁵ at 10¹⁰,
/// 5·10⁻³ at 10¹², and meaningless past 10¹⁵).
pub const MAX_SHAPE: f64 = 1e10;

/// The most categories a Dirichlet may have (2²⁰): its parameter and every draw hold one
/// number per category, so a larger one would allocate megabytes per site, and a dimension
/// near `usize::MAX` could not be allocated at all.
pub const MAX_CATEGORIES: usize = 1 << 20;

/// `k` categories must be between 2 and [`MAX_CATEGORIES`].
pub(crate) fn categories(
    dist: &'static str,
    param: &'static str,
    k: usize,
) -> Result<usize, ParamError> {
    if k < 2 {
        return Err(invalid(
            dist,
            param,
            format!("a {dist} needs at least 2 categories, got {k}"),
        ));
    }
    if k > MAX_CATEGORIES {
        return Err(invalid(
            dist,
            param,
            format!(
                "a {dist} may have at most {MAX_CATEGORIES} categories (2²⁰, \
                 `dist::MAX_CATEGORIES`), got {k}: group the categories, or model them with a \
                 distribution over an index"
            ),
        ));
    }
    Ok(k)
}

/// `x` must be positive, finite and at most [`MAX_SHAPE`].
pub(crate) fn shape(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    let x = positive(dist, &param, x)?;
    if x > MAX_SHAPE {
        return Err(invalid(
            dist,
            param,
            format!(
                "must be at most 1e10, got {x:e}: above it the log-density cannot be computed \
                 accurately in f64 (the distribution is then nearly a point mass: use Delta, or \
                 a Normal with the same mean and variance)"
            ),
        ));
    }
    Ok(x)
}

/// `x` must be finite and non-negative.
pub(crate) fn non_negative(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    if x >= 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(
            dist,
            param,
            format!("must be non-negative and finite, got {x}"),
        ))
    }
}

/// `x` must be a probability: in `[0, 1]`.
pub(crate) fn probability(
    dist: &'static str,
    param: impl fmt::Display,
    x: f64,
) -> Result<f64, ParamError> {
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(invalid(
            dist,
            param,
            format!("must be a probability in [0, 1], got {x}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: &str = "Test";

    #[test]
    fn accepts_valid_values() {
        assert_eq!(finite(D, "x", -3.5), Ok(-3.5));
        assert_eq!(positive(D, "x", 1e-300), Ok(1e-300));
        assert_eq!(non_negative(D, "x", 0.0), Ok(0.0));
        assert_eq!(probability(D, "x", 0.0), Ok(0.0));
        assert_eq!(probability(D, "x", 1.0), Ok(1.0));
    }

    #[test]
    fn rejects_with_name_and_reason() {
        let e = positive(D, "scale", -1.0).unwrap_err().to_string();
        assert!(e.contains("`scale`"), "{e}");
        assert!(e.contains("Test"), "{e}");
        assert!(e.contains("must be positive and finite, got -1"), "{e}");

        let e = positive(D, "scale", 0.0).unwrap_err().to_string();
        assert!(e.contains("got 0"), "{e}");
        let e = positive(D, "scale", f64::INFINITY).unwrap_err().to_string();
        assert!(e.contains("got inf"), "{e}");
        let e = finite(D, "loc", f64::NAN).unwrap_err().to_string();
        assert!(
            e.contains("`loc`") && e.contains("must be finite, got NaN"),
            "{e}"
        );
        let e = non_negative(D, Indexed("w", 3), -0.5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`w[3]`") && e.contains("non-negative"), "{e}");
        let e = probability(D, "p", 1.5).unwrap_err().to_string();
        assert!(e.contains("`p`") && e.contains("[0, 1], got 1.5"), "{e}");
        let e = probability(D, "p", f64::NAN).unwrap_err().to_string();
        assert!(e.contains("got NaN"), "{e}");
    }
}
