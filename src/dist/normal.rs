//! The normal (Gaussian) distribution.

use rand_distr::{Distribution as _, StandardNormal};

use super::Distribution;
use super::validate::{finite, scale as valid_scale};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "Normal";
/// ½ ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The normal distribution with mean `loc` and standard deviation `scale`.
///
/// ```
/// use cardespot::dist::{Distribution, Normal};
/// let d = Normal::new(0.0, 1.0)?;
/// assert!((d.log_prob(&0.0) + 0.5 * (2.0 * std::f64::consts::PI).ln()).abs() < 1e-15);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normal<R: Real = f64> {
    loc: R,
    scale: R,
    /// ln(scale) + ½ ln(2π).
    log_norm: R,
}

impl Normal<f64> {
    /// The normal distribution with mean `loc` and standard deviation `scale`.
    ///
    /// ```
    /// use cardespot::dist::Normal;
    /// let d = Normal::new(1.0, 2.0)?;
    /// assert_eq!((d.loc(), d.scale()), (1.0, 2.0));
    /// assert!(Normal::new(0.0, 0.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `loc` is not finite (`loc`) or `scale` is not positive, finite and at
    /// least `f64::MIN_POSITIVE` (`scale`; below it the density overflows).
    pub fn new(loc: f64, scale: f64) -> Result<Self, ParamError> {
        Self::with_params(loc, scale)
    }
}

impl<R: Real> Normal<R> {
    /// The normal distribution with parameters of any [`Real`] type (checked like
    /// [`Normal::new`], on their `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Normal;
    /// assert_eq!(Normal::<f64>::with_params(-1.0, 0.5)?.scale(), 0.5);
    /// assert!(Normal::<f64>::with_params(f64::NAN, 1.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Normal::new`].
    pub fn with_params(loc: R, scale: R) -> Result<Self, ParamError> {
        finite(NAME, "loc", loc.to_f64())?;
        valid_scale(NAME, "scale", scale.to_f64())?;
        Ok(Normal {
            loc,
            scale,
            log_norm: scale.ln() + HALF_LN_2PI,
        })
    }

    /// The mean.
    pub fn loc(&self) -> R {
        self.loc
    }

    /// The standard deviation.
    pub fn scale(&self) -> R {
        self.scale
    }
}

impl<R: Real> Distribution<R> for Normal<R> {
    type Value = R;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> R {
        let z: f64 = StandardNormal.sample(rng);
        self.loc + self.scale * z
    }

    fn log_prob(&self, value: &R) -> R {
        if value.to_f64().is_nan() {
            return R::neg_infinity();
        }
        let z = (*value - self.loc) / self.scale;
        -(z * z) * 0.5 - self.log_norm
    }

    fn support(&self) -> Option<crate::dist::Support> {
        Some(crate::dist::Support::Real)
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<R> {
        (flat.len() == 1).then(|| flat[0])
    }

    fn init_flat(&self) -> Option<smallvec::SmallVec<[f64; 8]>> {
        Some(smallvec::smallvec![self.loc().to_f64()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;
    use std::f64::consts::PI;

    #[test]
    fn log_prob_closed_form() {
        let d = Normal::new(1.0, 2.0).unwrap();
        for x in [0.5, 1.0, -3.0, 10.0] {
            let want = -((x - 1.0) / 2.0).powi(2) / 2.0 - 2f64.ln() - 0.5 * (2.0 * PI).ln();
            assert!((d.log_prob(&x) - want).abs() < 1e-13, "x = {x}");
        }
        // Normal(1, 2) at 0.5: density exp(-1/32) / (2 √(2π)).
        let want = ((-1.0f64 / 32.0).exp() / (2.0 * (2.0 * PI).sqrt())).ln();
        assert!((d.log_prob(&0.5) - want).abs() < 1e-14);
        assert_eq!(d.log_prob(&f64::INFINITY), f64::NEG_INFINITY);
        assert_eq!(d.log_prob(&f64::NAN), f64::NEG_INFINITY);
        assert_eq!(d.name(), "Normal");
        assert_eq!(d.support_size(), None);
        // Extreme but valid parameters give no NaN.
        let wide = Normal::new(f64::MAX, 1e-300).unwrap();
        assert_eq!(wide.log_prob(&-f64::MAX), f64::NEG_INFINITY);
    }

    #[test]
    fn sample_mean_and_variance() {
        let (mu, sigma) = (1.5, 2.0);
        let d = Normal::new(mu, sigma).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 20_000;
        let xs: Vec<f64> = (0..n)
            .map(|_| Distribution::<f64>::sample(&d, &mut rng))
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        assert!(
            (mean - mu).abs() <= 4.0 * sigma / (n as f64).sqrt(),
            "{mean}"
        );
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // The sample variance has standard error σ² √(2 / (n - 1)).
        let se = sigma * sigma * (2.0 / (n - 1) as f64).sqrt();
        assert!((var - sigma * sigma).abs() <= 4.0 * se, "{var}");
    }

    #[test]
    fn constructor_errors() {
        for loc in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = Normal::new(loc, 1.0).unwrap_err().to_string();
            assert!(e.contains("`loc`") && e.contains("finite"), "{e}");
        }
        for scale in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Normal::new(0.0, scale).unwrap_err().to_string();
            assert!(e.contains("`scale`") && e.contains("positive"), "{e}");
        }
        let e = Normal::<f64>::with_params(0.0, -2.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`scale`") && e.contains("got -2"), "{e}");
    }
}
