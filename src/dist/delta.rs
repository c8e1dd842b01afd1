//! The point mass at one value.

use super::Distribution;
use crate::real::Real;
use crate::value::SiteValue;

const NAME: &str = "Delta";

/// The point mass at a value: every sample is that value.
///
/// It has no real parameters, so it implements [`Distribution<R>`] for every [`Real`] `R`;
/// outside a model, name the scalar type when calling the trait's methods.
///
/// ```
/// use cardespot::dist::{Delta, Distribution};
/// let d = Delta::new(3usize);
/// let at: f64 = d.log_prob(&3);
/// let off: f64 = d.log_prob(&4);
/// assert_eq!((at, off), (0.0, f64::NEG_INFINITY));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Delta<T> {
    value: T,
}

impl<T: SiteValue + PartialEq> Delta<T> {
    /// The point mass at `value`.
    ///
    /// ```
    /// use cardespot::dist::Delta;
    /// assert_eq!(Delta::new(true).value(), &true);
    /// ```
    pub fn new(value: T) -> Self {
        Delta { value }
    }

    /// The value.
    pub fn value(&self) -> &T {
        &self.value
    }
}

impl<T: SiteValue + PartialEq, R: Real> Distribution<R> for Delta<T> {
    type Value = T;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, _rng: &mut G) -> T {
        self.value.clone()
    }

    fn log_prob(&self, value: &T) -> R {
        if *value == self.value {
            R::zero()
        } else {
            R::neg_infinity()
        }
    }

    fn support_size(&self) -> Option<usize> {
        Some(1)
    }

    fn support_point(&self, i: usize) -> Option<T> {
        (i == 0).then(|| self.value.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn lp<T: SiteValue + PartialEq>(d: &Delta<T>, v: &T) -> f64 {
        Distribution::<f64>::log_prob(d, v)
    }

    #[test]
    fn point_mass() {
        let d = Delta::new(2.5f64);
        assert_eq!(lp(&d, &2.5), 0.0);
        assert_eq!(lp(&d, &2.5000001), f64::NEG_INFINITY);
        assert_eq!(Distribution::<f64>::name(&d), "Delta");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        for _ in 0..10 {
            assert_eq!(Distribution::<f64>::sample(&d, &mut rng), 2.5);
        }
        let e = Delta::new(crate::models::gridworld::Pos::new(1, -2));
        assert_eq!(lp(&e, &crate::models::gridworld::Pos::new(1, -2)), 0.0);
        assert_eq!(
            lp(&e, &crate::models::gridworld::Pos::new(1, 2)),
            f64::NEG_INFINITY
        );
    }

    #[test]
    fn support_sums_to_one() {
        let d = Delta::new(false);
        let n = Distribution::<f64>::support_size(&d).unwrap();
        assert_eq!(n, 1);
        let total: f64 = (0..n)
            .map(|i| lp(&d, &Distribution::<f64>::support_point(&d, i).unwrap()).exp())
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(Distribution::<f64>::support_point(&d, 1), None);
    }
}
