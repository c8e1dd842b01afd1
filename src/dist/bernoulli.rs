//! The Bernoulli distribution over `bool`.

use rand::RngExt;

use super::Distribution;
use super::validate::{invalid, probability};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "Bernoulli";

/// A Bernoulli distribution: `true` with probability `p`, `false` with probability `1 - p`.
///
/// ```
/// use cardespot::dist::{Bernoulli, Distribution};
/// let d = Bernoulli::new(0.3)?;
/// assert!((d.log_prob(&true) - 0.3f64.ln()).abs() < 1e-15);
/// assert_eq!(d.support_point(1), Some(true));
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bernoulli<R: Real = f64> {
    /// P(true).
    p: R,
    /// P(false), kept separately so that it is accurate when `p` is close to 1.
    q: R,
}

/// 1 / (1 + e^-x), without overflow and accurate in both tails.
fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

impl Bernoulli<f64> {
    /// A Bernoulli distribution with `P(true) = p`.
    ///
    /// ```
    /// use cardespot::dist::Bernoulli;
    /// assert_eq!(Bernoulli::new(0.25)?.prob(), 0.25);
    /// assert!(Bernoulli::new(1.5).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] (`p`) when `p` is not in `[0, 1]`.
    pub fn new(p: f64) -> Result<Self, ParamError> {
        Self::with_prob(p)
    }

    /// A Bernoulli distribution with `P(true) = 1 / (1 + e^-logit)`.
    ///
    /// Both probabilities are computed directly from the logit, so `log_prob` stays accurate
    /// for large `|logit|`. A logit of `±inf` gives probability 1 or 0.
    ///
    /// ```
    /// use cardespot::dist::{Bernoulli, Distribution};
    /// assert_eq!(Bernoulli::from_logit(0.0)?.prob(), 0.5);
    /// // ln P(false) = -ln(1 + e^50) ≈ -50, even though P(true) rounds to 1.
    /// assert!((Bernoulli::from_logit(50.0)?.log_prob(&false) + 50.0).abs() < 1e-12);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] (`logit`) when `logit` is NaN.
    pub fn from_logit(logit: f64) -> Result<Self, ParamError> {
        if logit.is_nan() {
            return Err(invalid(NAME, "logit", "must be a number, got NaN"));
        }
        Ok(Bernoulli {
            p: sigmoid(logit),
            q: sigmoid(-logit),
        })
    }
}

impl<R: Real> Bernoulli<R> {
    /// A Bernoulli distribution with a probability of any [`Real`] type (checked like
    /// [`Bernoulli::new`], on its `f64` value).
    ///
    /// ```
    /// use cardespot::dist::Bernoulli;
    /// assert_eq!(Bernoulli::<f64>::with_prob(0.5)?.prob(), 0.5);
    /// assert!(Bernoulli::<f64>::with_prob(-0.1).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Bernoulli::new`].
    pub fn with_prob(p: R) -> Result<Self, ParamError> {
        probability(NAME, "p", p.to_f64())?;
        Ok(Bernoulli { p, q: R::one() - p })
    }

    /// The probability of `true`.
    pub fn prob(&self) -> R {
        self.p
    }
}

impl<R: Real> Distribution<R> for Bernoulli<R> {
    type Value = bool;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> bool {
        // u is in [0, 1): p = 0 never gives `true`, p = 1 always does.
        rng.random::<f64>() < self.p.to_f64()
    }

    fn log_prob(&self, value: &bool) -> R {
        if *value { self.p.ln() } else { self.q.ln() }
    }

    fn support_size(&self) -> Option<usize> {
        Some(2)
    }

    fn support_point(&self, i: usize) -> Option<bool> {
        match i {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn log_prob_closed_form() {
        let d = Bernoulli::new(0.3).unwrap();
        assert!((d.log_prob(&true) - 0.3f64.ln()).abs() < 1e-15);
        assert!((d.log_prob(&false) - 0.7f64.ln()).abs() < 1e-15);
        assert_eq!(d.name(), "Bernoulli");
        let zero = Bernoulli::new(0.0).unwrap();
        assert_eq!(zero.log_prob(&true), f64::NEG_INFINITY);
        assert_eq!(zero.log_prob(&false), 0.0);
    }

    #[test]
    fn support_sums_to_one() {
        for p in [0.0, 0.1, 0.5, 0.999, 1.0] {
            let d = Bernoulli::new(p).unwrap();
            let n = d.support_size().unwrap();
            assert_eq!(n, 2);
            let total: f64 = (0..n)
                .map(|i| d.log_prob(&d.support_point(i).unwrap()).exp())
                .sum();
            assert!((total - 1.0).abs() < 1e-12, "p = {p}: {total}");
        }
        let d = Bernoulli::new(0.5).unwrap();
        assert_eq!(d.support_point(0), Some(false));
        assert_eq!(d.support_point(2), None);
    }

    #[test]
    fn from_logit_matches_sigmoid() {
        for x in [-3.0, -0.5, 0.0, 0.7, 4.0] {
            let p = 1.0 / (1.0 + f64::exp(-x));
            let d = Bernoulli::from_logit(x).unwrap();
            let e = Bernoulli::new(p).unwrap();
            assert!((d.prob() - p).abs() < 1e-15);
            assert!((d.log_prob(&true) - e.log_prob(&true)).abs() < 1e-12);
            assert!((d.log_prob(&false) - e.log_prob(&false)).abs() < 1e-12);
        }
        // Tails: ln σ(-100) = -100 - ln(1 + e^-100).
        let d = Bernoulli::from_logit(-100.0).unwrap();
        assert!((d.log_prob(&true) + 100.0).abs() < 1e-12);
        assert!(d.log_prob(&false).abs() < 1e-40);
        let d = Bernoulli::from_logit(100.0).unwrap();
        assert!((d.log_prob(&false) + 100.0).abs() < 1e-12);
        assert_eq!(Bernoulli::from_logit(f64::INFINITY).unwrap().prob(), 1.0);
        assert_eq!(
            Bernoulli::from_logit(f64::NEG_INFINITY).unwrap().prob(),
            0.0
        );
    }

    #[test]
    fn sample_frequency() {
        let p = 0.3;
        let d = Bernoulli::new(p).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let n = 20_000;
        let hits = (0..n).filter(|_| d.sample(&mut rng)).count();
        let freq = hits as f64 / n as f64;
        let se = (p * (1.0 - p) / n as f64).sqrt();
        assert!((freq - p).abs() <= 4.0 * se, "{freq}");
        let always = Bernoulli::new(1.0).unwrap();
        let never = Bernoulli::new(0.0).unwrap();
        for _ in 0..1000 {
            assert!(always.sample(&mut rng));
            assert!(!never.sample(&mut rng));
        }
    }

    #[test]
    fn constructor_errors() {
        for p in [-0.1, 1.1, f64::NAN, f64::INFINITY] {
            let e = Bernoulli::new(p).unwrap_err().to_string();
            assert!(e.contains("`p`") && e.contains("Bernoulli"), "{e}");
        }
        let e = Bernoulli::<f64>::with_prob(2.0).unwrap_err().to_string();
        assert!(e.contains("`p`"), "{e}");
        let e = Bernoulli::from_logit(f64::NAN).unwrap_err().to_string();
        assert!(e.contains("`logit`") && e.contains("NaN"), "{e}");
    }
}
