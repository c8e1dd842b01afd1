//! The continuous uniform distribution on `[low, high)`.

use rand::RngExt;

use super::Distribution;
use super::validate::{finite, invalid};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "Uniform";

/// The continuous uniform distribution on `[low, high)`.
///
/// ```
/// use cardespot::dist::{Distribution, Uniform};
/// let d = Uniform::new(-1.0, 3.0)?;
/// assert!((d.log_prob(&0.0) + 4f64.ln()).abs() < 1e-15);
/// assert_eq!(d.log_prob(&3.0), f64::NEG_INFINITY);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uniform<R: Real = f64> {
    low: R,
    high: R,
    /// ln(high - low).
    log_width: R,
}

impl Uniform<f64> {
    /// The uniform distribution on `[low, high)`.
    ///
    /// ```
    /// use cardespot::dist::Uniform;
    /// let d = Uniform::new(0.0, 2.0)?;
    /// assert_eq!((d.low(), d.high()), (0.0, 2.0));
    /// assert!(Uniform::new(1.0, 1.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `low` is not finite (`low`), `high` is not finite (`high`), `high <=
    /// low` (`high`), or `high - low` overflows (`high`).
    pub fn new(low: f64, high: f64) -> Result<Self, ParamError> {
        Self::with_bounds(low, high)
    }
}

impl<R: Real> Uniform<R> {
    /// The uniform distribution with bounds of any [`Real`] type (checked like
    /// [`Uniform::new`], on their `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Uniform;
    /// assert_eq!(Uniform::<f64>::with_bounds(-1.0, 1.0)?.high(), 1.0);
    /// assert!(Uniform::<f64>::with_bounds(2.0, 1.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Uniform::new`].
    pub fn with_bounds(low: R, high: R) -> Result<Self, ParamError> {
        let lo = finite(NAME, "low", low.to_f64())?;
        let hi = finite(NAME, "high", high.to_f64())?;
        if hi <= lo {
            return Err(invalid(
                NAME,
                "high",
                format!("must be greater than low = {lo}, got {hi}"),
            ));
        }
        if !(hi - lo).is_finite() {
            return Err(invalid(
                NAME,
                "high",
                format!("the width high - low must be finite, got {hi} - {lo} = inf"),
            ));
        }
        crate::dist::validate::scale(NAME, "high - low", hi - lo)?;
        Ok(Uniform {
            low,
            high,
            log_width: (high - low).ln(),
        })
    }

    /// The lower bound (included).
    pub fn low(&self) -> R {
        self.low
    }

    /// The upper bound (excluded).
    pub fn high(&self) -> R {
        self.high
    }
}

impl<R: Real> Distribution<R> for Uniform<R> {
    type Value = R;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> R {
        let high = self.high.to_f64();
        loop {
            let u: f64 = rng.random();
            let x = self.low + (self.high - self.low) * u;
            // Rounding can land on `high` when u is within an ulp of 1: draw again.
            if x.to_f64() < high {
                return x;
            }
        }
    }

    fn log_prob(&self, value: &R) -> R {
        let x = value.to_f64();
        if x >= self.low.to_f64() && x < self.high.to_f64() {
            -self.log_width
        } else {
            R::neg_infinity()
        }
    }

    fn support(&self) -> Option<crate::dist::Support> {
        Some(crate::dist::Support::Interval {
            low: self.low().to_f64(),
            high: self.high().to_f64(),
        })
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<R> {
        (flat.len() == 1).then(|| flat[0])
    }

    fn init_flat(&self) -> Option<smallvec::SmallVec<[f64; 8]>> {
        Some(smallvec::smallvec![
            0.5 * (self.low().to_f64() + self.high().to_f64())
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn log_prob_closed_form() {
        let d = Uniform::new(-2.0, 0.5).unwrap();
        for x in [-2.0, -1.0, 0.0, 0.49] {
            assert!(
                (d.log_prob(&x) - (1.0f64 / 2.5).ln()).abs() < 1e-15,
                "x = {x}"
            );
        }
        for x in [-2.0000001, 0.5, 3.0, f64::NAN, f64::INFINITY] {
            assert_eq!(d.log_prob(&x), f64::NEG_INFINITY, "x = {x}");
        }
        assert_eq!(d.name(), "Uniform");
    }

    #[test]
    fn sample_mean_and_range() {
        let (a, b) = (2.0, 5.0);
        let d = Uniform::new(a, b).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let n = 20_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = d.sample(&mut rng);
            assert!((a..b).contains(&x), "{x}");
            sum += x;
        }
        let mean = sum / n as f64;
        let sd = (b - a) / 12f64.sqrt();
        assert!(
            (mean - (a + b) / 2.0).abs() <= 4.0 * sd / (n as f64).sqrt(),
            "{mean}"
        );
    }

    #[test]
    fn sample_stays_below_high_on_tiny_intervals() {
        // One ulp wide: low + width·u rounds to high for about half of all u.
        let low = 1.0f64;
        let high = f64::from_bits(low.to_bits() + 1);
        let d = Uniform::new(low, high).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        for _ in 0..1000 {
            assert_eq!(d.sample(&mut rng), low);
        }
    }

    #[test]
    fn constructor_errors() {
        let e = Uniform::new(f64::NAN, 1.0).unwrap_err().to_string();
        assert!(e.contains("`low`") && e.contains("finite"), "{e}");
        let e = Uniform::new(0.0, f64::INFINITY).unwrap_err().to_string();
        assert!(e.contains("`high`") && e.contains("finite"), "{e}");
        let e = Uniform::new(1.0, 0.0).unwrap_err().to_string();
        assert!(
            e.contains("`high`") && e.contains("greater than low"),
            "{e}"
        );
        let e = Uniform::new(-f64::MAX, f64::MAX).unwrap_err().to_string();
        assert!(e.contains("`high`") && e.contains("width"), "{e}");
        let e = Uniform::<f64>::with_bounds(0.0, 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`high`"), "{e}");
    }
}
