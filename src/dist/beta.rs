//! The beta distribution on `(0, 1)`.

use rand_distr::Distribution as _;

use super::Distribution;
use super::validate::{invalid, shape};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "Beta";

/// The beta distribution with shape parameters `alpha` and `beta`, on the open interval
/// `(0, 1)`.
///
/// ```
/// use cardespot::dist::{Beta, Distribution};
/// let d = Beta::new(2.0, 3.0)?;
/// // Density 12 x (1 - x)².
/// assert!((d.log_prob(&0.5) - 1.5f64.ln()).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beta<R: Real = f64> {
    alpha: R,
    beta: R,
    /// ln B(alpha, beta) = lnΓ(alpha) + lnΓ(beta) - lnΓ(alpha + beta).
    log_beta_fn: R,
    sampler: rand_distr::Beta<f64>,
}

impl Beta<f64> {
    /// The beta distribution with shapes `alpha` and `beta`.
    ///
    /// ```
    /// use cardespot::dist::Beta;
    /// let d = Beta::new(0.5, 0.5)?;
    /// assert_eq!((d.alpha(), d.beta()), (0.5, 0.5));
    /// assert!(Beta::new(1.0, 0.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `alpha` (`alpha`) or `beta` (`beta`) is not positive and finite.
    pub fn new(alpha: f64, beta: f64) -> Result<Self, ParamError> {
        Self::with_params(alpha, beta)
    }
}

impl<R: Real> Beta<R> {
    /// The beta distribution with shapes of any [`Real`] type (checked like [`Beta::new`],
    /// on their `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Beta;
    /// assert_eq!(Beta::<f64>::with_params(2.0, 3.0)?.alpha(), 2.0);
    /// assert!(Beta::<f64>::with_params(-1.0, 3.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Beta::new`].
    pub fn with_params(alpha: R, beta: R) -> Result<Self, ParamError> {
        let a = shape(NAME, "alpha", alpha.to_f64())?;
        let b = shape(NAME, "beta", beta.to_f64())?;
        let sampler = rand_distr::Beta::new(a, b)
            .map_err(|e| invalid(NAME, "alpha", format!("rejected by the sampler: {e}")))?;
        Ok(Beta {
            alpha,
            beta,
            log_beta_fn: alpha.ln_gamma() + beta.ln_gamma() - (alpha + beta).ln_gamma(),
            sampler,
        })
    }

    /// The first shape parameter.
    pub fn alpha(&self) -> R {
        self.alpha
    }

    /// The second shape parameter.
    pub fn beta(&self) -> R {
        self.beta
    }
}

impl<R: Real> Distribution<R> for Beta<R> {
    type Value = R;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> R {
        // A draw rounded onto 0 or 1 (small shapes) is moved just inside the support (0, 1),
        // so that it has a finite density.
        R::from_f64(
            self.sampler
                .sample(rng)
                .clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0),
        )
    }

    fn log_prob(&self, value: &R) -> R {
        let x = value.to_f64();
        if !(x > 0.0 && x < 1.0) {
            return R::neg_infinity();
        }
        let x = *value;
        (self.alpha - 1.0) * x.ln() + (self.beta - 1.0) * (-x).ln_1p() - self.log_beta_fn
    }

    fn support(&self) -> Option<crate::dist::Support> {
        Some(crate::dist::Support::Interval {
            low: 0.0,
            high: 1.0,
        })
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<R> {
        (flat.len() == 1).then(|| flat[0])
    }

    fn init_flat(&self) -> Option<smallvec::SmallVec<[f64; 8]>> {
        let (a, b) = (self.alpha().to_f64(), self.beta().to_f64());
        Some(smallvec::smallvec![a / (a + b)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn log_prob_closed_form() {
        let d = Beta::new(2.0, 3.0).unwrap();
        // B(2, 3) = 1/12, so the density is 12 x (1 - x)².
        for x in [0.3, 0.01, 0.5, 0.99] {
            let want = (12.0 * x * (1.0 - x) * (1.0 - x)).ln();
            assert!((d.log_prob(&x) - want).abs() < 1e-12, "x = {x}");
        }
        assert!((d.log_prob(&0.3) - (12.0f64 * 0.3 * 0.7 * 0.7).ln()).abs() < 1e-12);
        // Beta(0.5, 0.5) is the arcsine law: 1 / (π √(x (1 - x))).
        let arcsine = Beta::new(0.5, 0.5).unwrap();
        let want = -(std::f64::consts::PI * (0.2f64 * 0.8).sqrt()).ln();
        assert!((arcsine.log_prob(&0.2) - want).abs() < 1e-12);
        // Beta(1, 1) is uniform.
        let flat = Beta::new(1.0, 1.0).unwrap();
        assert!(flat.log_prob(&0.7).abs() < 1e-12);
        for x in [0.0, 1.0, -0.1, 1.5, f64::NAN] {
            assert_eq!(d.log_prob(&x), f64::NEG_INFINITY, "x = {x}");
            assert_eq!(flat.log_prob(&x), f64::NEG_INFINITY, "x = {x}");
        }
        assert_eq!(d.name(), "Beta");
    }

    #[test]
    fn sample_mean() {
        for (a, b) in [(2.0, 3.0), (0.5, 0.7)] {
            let d = Beta::new(a, b).unwrap();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);
            let n = 20_000;
            let mut sum = 0.0;
            for _ in 0..n {
                let x = Distribution::<f64>::sample(&d, &mut rng);
                assert!((0.0..=1.0).contains(&x), "{x}");
                sum += x;
            }
            let mean = sum / n as f64;
            let s = a + b;
            let sd = (a * b / (s * s * (s + 1.0))).sqrt();
            assert!(
                (mean - a / s).abs() <= 4.0 * sd / (n as f64).sqrt(),
                "Beta({a}, {b}): {mean}"
            );
        }
    }

    #[test]
    fn constructor_errors() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Beta::new(bad, 1.0).unwrap_err().to_string();
            assert!(e.contains("`alpha`") && e.contains("positive"), "{e}");
            let e = Beta::new(1.0, bad).unwrap_err().to_string();
            assert!(e.contains("`beta`") && e.contains("positive"), "{e}");
        }
        let e = Beta::<f64>::with_params(1.0, -3.0).unwrap_err().to_string();
        assert!(e.contains("`beta`"), "{e}");
    }
}
