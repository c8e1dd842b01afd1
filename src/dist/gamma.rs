//! The gamma distribution, in the (shape, rate) parameterisation.

use rand_distr::Distribution as _;

use super::Distribution;
use super::validate::{invalid, positive};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "Gamma";

/// The gamma distribution with shape `shape` (Pyro's `concentration`) and rate `rate`, on
/// `(0, ∞)`: density `rate^shape x^(shape-1) e^(-rate x) / Γ(shape)`, mean `shape / rate`.
///
/// ```
/// use cardespot::dist::{Distribution, Gamma};
/// let d = Gamma::new(1.0, 2.0)?; // exponential with rate 2
/// assert!((d.log_prob(&1.0) - (2f64.ln() - 2.0)).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gamma<R: Real = f64> {
    shape: R,
    rate: R,
    /// shape · ln(rate) - lnΓ(shape).
    log_norm: R,
    sampler: rand_distr::Gamma<f64>,
}

impl Gamma<f64> {
    /// The gamma distribution with the given shape and rate.
    ///
    /// ```
    /// use cardespot::dist::Gamma;
    /// let d = Gamma::new(2.0, 3.0)?;
    /// assert_eq!((d.shape(), d.rate()), (2.0, 3.0));
    /// assert!(Gamma::new(2.0, -3.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `shape` (`shape`) or `rate` (`rate`) is not positive and finite, or
    /// `rate` is so small that `1 / rate` overflows (`rate`).
    pub fn new(shape: f64, rate: f64) -> Result<Self, ParamError> {
        Self::with_params(shape, rate)
    }
}

impl<R: Real> Gamma<R> {
    /// The gamma distribution with parameters of any [`Real`] type (checked like
    /// [`Gamma::new`], on their `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Gamma;
    /// assert_eq!(Gamma::<f64>::with_params(0.5, 1.0)?.shape(), 0.5);
    /// assert!(Gamma::<f64>::with_params(0.0, 1.0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Gamma::new`].
    pub fn with_params(shape: R, rate: R) -> Result<Self, ParamError> {
        let a = super::validate::shape(NAME, "shape", shape.to_f64())?;
        let b = positive(NAME, "rate", rate.to_f64())?;
        let scale = 1.0 / b;
        if !scale.is_finite() {
            return Err(invalid(
                NAME,
                "rate",
                format!(
                    "must be at least 1 / f64::MAX so that the scale 1 / rate is finite, got {b}"
                ),
            ));
        }
        let sampler = rand_distr::Gamma::new(a, scale)
            .map_err(|e| invalid(NAME, "shape", format!("rejected by the sampler: {e}")))?;
        Ok(Gamma {
            shape,
            rate,
            log_norm: shape * rate.ln() - shape.ln_gamma(),
            sampler,
        })
    }

    /// The shape (concentration).
    pub fn shape(&self) -> R {
        self.shape
    }

    /// The rate (inverse scale).
    pub fn rate(&self) -> R {
        self.rate
    }
}

impl<R: Real> Distribution<R> for Gamma<R> {
    type Value = R;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> R {
        // A draw that underflowed to 0 (small shapes) is moved to the least positive normal
        // float, inside the support (0, ∞), so that it has a finite density.
        R::from_f64(self.sampler.sample(rng).clamp(f64::MIN_POSITIVE, f64::MAX))
    }

    fn log_prob(&self, value: &R) -> R {
        let x = value.to_f64();
        if !(x > 0.0 && x.is_finite()) {
            return R::neg_infinity();
        }
        let x = *value;
        self.log_norm + (self.shape - 1.0) * x.ln() - self.rate * x
    }

    fn support(&self) -> Option<crate::dist::Support> {
        Some(crate::dist::Support::Positive)
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<R> {
        (flat.len() == 1).then(|| flat[0])
    }

    fn init_flat(&self) -> Option<smallvec::SmallVec<[f64; 8]>> {
        Some(smallvec::smallvec![
            self.shape().to_f64() / self.rate().to_f64()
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
        // Gamma(2, rate 3): density 9 x e^(-3x) (Γ(2) = 1).
        let d = Gamma::new(2.0, 3.0).unwrap();
        for x in [0.5, 0.01, 1.0, 7.0] {
            let want = (9.0 * x * f64::exp(-3.0 * x)).ln();
            assert!((d.log_prob(&x) - want).abs() < 1e-12, "x = {x}");
        }
        assert!((d.log_prob(&0.5) - (4.5f64.ln() - 1.5)).abs() < 1e-12);
        // Gamma(0.5, rate 2): density √2 x^(-1/2) e^(-2x) / √π.
        let h = Gamma::new(0.5, 2.0).unwrap();
        let x = 0.3f64;
        let want = (2f64.sqrt() / x.sqrt() * (-2.0 * x).exp() / std::f64::consts::PI.sqrt()).ln();
        assert!((h.log_prob(&x) - want).abs() < 1e-12);
        for x in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            assert_eq!(d.log_prob(&x), f64::NEG_INFINITY, "x = {x}");
        }
        assert_eq!(d.name(), "Gamma");
    }

    #[test]
    fn sample_mean() {
        for (a, b) in [(2.0, 3.0), (0.4, 0.5), (1.0, 1.0)] {
            let d = Gamma::new(a, b).unwrap();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
            let n = 20_000;
            let mut sum = 0.0;
            for _ in 0..n {
                let x = Distribution::<f64>::sample(&d, &mut rng);
                assert!(x >= 0.0 && x.is_finite(), "{x}");
                sum += x;
            }
            let mean = sum / n as f64;
            let sd = a.sqrt() / b;
            assert!(
                (mean - a / b).abs() <= 4.0 * sd / (n as f64).sqrt(),
                "Gamma({a}, {b}): {mean}"
            );
        }
    }

    #[test]
    fn constructor_errors() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Gamma::new(bad, 1.0).unwrap_err().to_string();
            assert!(e.contains("`shape`") && e.contains("positive"), "{e}");
            let e = Gamma::new(1.0, bad).unwrap_err().to_string();
            assert!(e.contains("`rate`") && e.contains("positive"), "{e}");
        }
        let e = Gamma::new(1.0, 1e-310).unwrap_err().to_string();
        assert!(e.contains("`rate`") && e.contains("1 / rate"), "{e}");
        let e = Gamma::<f64>::with_params(-2.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`shape`"), "{e}");
    }
}
