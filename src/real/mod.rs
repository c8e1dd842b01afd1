//! The scalar type that distributions, log-densities and handler weights are generic over.
//!
//! `f64` implements [`Real`]; the learner adds a reverse-mode gradient type that implements it
//! too, so one model body runs for sampling and planning (`f64`) and for learning (gradients).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

mod cdf;
mod special;
pub use special::{digamma, erf, erfc, ln_gamma, normal_cdf};

/// A real number: the small set of operations `log_prob` and weights need.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + Send
    + Sync
    + crate::value::SiteValue
    + 'static
{
    /// Whether this type is a plain number (no gradient): a value derived from parameters of
    /// this type, such as a log-probability, can then be computed once and cached as an `f64`.
    const PLAIN: bool = false;
    /// A constant (no gradient).
    fn from_f64(x: f64) -> Self;
    /// The plain value.
    fn to_f64(self) -> f64;
    /// e^x.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// ln(1 + x), accurate near 0.
    fn ln_1p(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// ln Γ(x) for x > 0.
    fn ln_gamma(self) -> Self;
    /// Φ(x), the standard normal distribution function (for sensors that round a Gaussian
    /// reading). The default evaluates it with this type's own arithmetic, so a gradient type
    /// differentiates through it; `f64` and the learner's `Var` evaluate it directly.
    fn normal_cdf(self) -> Self {
        cdf::normal_cdf_of(self)
    }
    /// Zero.
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// One.
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// Negative infinity (the log of probability zero).
    fn neg_infinity() -> Self {
        Self::from_f64(f64::NEG_INFINITY)
    }
}

impl Real for f64 {
    const PLAIN: bool = true;
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn ln_1p(self) -> Self {
        f64::ln_1p(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn ln_gamma(self) -> Self {
        ln_gamma(self)
    }
    #[inline]
    fn normal_cdf(self) -> Self {
        normal_cdf(self)
    }
}

/// ln(Σ exp(xᵢ)) computed stably; `-inf` for an empty slice or all `-inf`.
pub fn log_sum_exp(xs: impl IntoIterator<Item = f64> + Clone) -> f64 {
    let m = xs.clone().into_iter().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + xs.into_iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}
