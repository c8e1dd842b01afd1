//! The discrete uniform distribution over `0..n`.

use rand::RngExt;

use super::Distribution;
use super::validate::invalid;
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "UniformInt";

/// The uniform distribution over the integers `0..n`.
///
/// It has no real parameters, so it implements [`Distribution<R>`] for every [`Real`] `R`;
/// outside a model, name the scalar type when calling the trait's methods.
///
/// ```
/// use cardespot::dist::{Distribution, UniformInt};
/// let d = UniformInt::new(4)?;
/// let lp: f64 = d.log_prob(&3);
/// assert!((lp + 4f64.ln()).abs() < 1e-15);
/// let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
/// let x = Distribution::<f64>::sample(&d, &mut rng);
/// assert!(x < 4);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UniformInt {
    n: usize,
}

impl UniformInt {
    /// The uniform distribution over `0..n`.
    ///
    /// ```
    /// use cardespot::dist::UniformInt;
    /// assert_eq!(UniformInt::new(6)?.n(), 6);
    /// assert!(UniformInt::new(0).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] (`n`) when `n == 0`.
    pub fn new(n: usize) -> Result<Self, ParamError> {
        if n == 0 {
            return Err(invalid(
                NAME,
                "n",
                "must be at least 1 (the support is 0..n), got 0",
            ));
        }
        Ok(UniformInt { n })
    }

    /// The number of values.
    pub fn n(&self) -> usize {
        self.n
    }
}

impl<R: Real> Distribution<R> for UniformInt {
    type Value = usize;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> usize {
        rng.random_range(0..self.n)
    }

    fn log_prob(&self, value: &usize) -> R {
        if *value < self.n {
            R::from_f64(-(self.n as f64).ln())
        } else {
            R::neg_infinity()
        }
    }

    fn support_size(&self) -> Option<usize> {
        Some(self.n)
    }

    fn support_point(&self, i: usize) -> Option<usize> {
        (i < self.n).then_some(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn lp(d: &UniformInt, v: &usize) -> f64 {
        Distribution::<f64>::log_prob(d, v)
    }

    #[test]
    fn log_prob_and_support() {
        let d = UniformInt::new(5).unwrap();
        assert!((lp(&d, &0) + 5f64.ln()).abs() < 1e-15);
        assert!((lp(&d, &4) + 5f64.ln()).abs() < 1e-15);
        assert_eq!(lp(&d, &5), f64::NEG_INFINITY);
        assert_eq!(Distribution::<f64>::name(&d), "UniformInt");
        let n = Distribution::<f64>::support_size(&d).unwrap();
        assert_eq!(n, 5);
        let total: f64 = (0..n)
            .map(|i| lp(&d, &Distribution::<f64>::support_point(&d, i).unwrap()).exp())
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(Distribution::<f64>::support_point(&d, 5), None);
        let one = UniformInt::new(1).unwrap();
        assert_eq!(lp(&one, &0), 0.0);
    }

    #[test]
    fn sample_mean_and_range() {
        let n = 7;
        let d = UniformInt::new(n).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let draws = 20_000;
        let mut sum = 0.0;
        for _ in 0..draws {
            let x = Distribution::<f64>::sample(&d, &mut rng);
            assert!(x < n);
            sum += x as f64;
        }
        let mean = sum / draws as f64;
        let true_mean = (n - 1) as f64 / 2.0;
        let sd = (((n * n - 1) as f64) / 12.0).sqrt();
        assert!(
            (mean - true_mean).abs() <= 4.0 * sd / (draws as f64).sqrt(),
            "{mean}"
        );
    }

    #[test]
    fn constructor_error() {
        let e = UniformInt::new(0).unwrap_err().to_string();
        assert!(e.contains("`n`") && e.contains("at least 1"), "{e}");
    }
}
