//! The categorical distribution over `0..k` or over the values of a [`Category`] type.

use std::fmt;
use std::marker::PhantomData;
use std::sync::OnceLock;

use rand::RngExt;
use smallvec::SmallVec;

use super::Distribution;
use super::validate::{Indexed, invalid, non_negative};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;
use crate::rng::unit_bits::{below_threshold, top_bits};
use crate::value::Category;

const NAME: &str = "Categorical";
/// How far the probabilities given to [`Categorical::new`] may sum from 1.
const SUM_TOLERANCE: f64 = 1e-6;

/// A categorical distribution: value `T::from_index(i)` with probability `probs[i]`.
///
/// `T` is `usize` (values `0..k`) or a type implementing [`Category`] (usually a
/// `#[derive(Category)]` enum, whose number of values must match the number of
/// probabilities). Up to 8 categories are stored without heap allocation.
///
/// ```
/// use cardespot::dist::{Categorical, Distribution};
/// let d: Categorical = Categorical::new(&[0.25, 0.75])?;
/// assert_eq!(d.support_size(), Some(2));
/// assert!((d.log_prob(&1) - 0.75f64.ln()).abs() < 1e-15);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone)]
pub struct Categorical<T: Category = usize, R: Real = f64> {
    probs: SmallVec<[R; 8]>,
    /// The value of the last index with nonzero probability: what a draw returns when rounding
    /// leaves the cumulative scan short of the uniform draw (and should `from_index` fail,
    /// which the constructors checked it never does, so that drawing has no panic path).
    last_value: T,
    /// ln `probs[i]`, filled by the first [`Distribution::log_prob`] when `R` is a plain number
    /// ([`Real::PLAIN`]): a categorical built once and scored many times (evidence in a query
    /// of thousands of particles) takes one logarithm per category, not one per score.
    log_probs: OnceLock<SmallVec<[f64; 8]>>,
    /// `⌈cᵢ · 2⁵³⌉` for the cumulative probabilities cᵢ (summed in index order, as the scan
    /// of a float draw sums them): a uniform `u = m · 2⁻⁵³` from the 53 top bits `m` of a
    /// draw has `u < cᵢ` exactly when `m < ⌈cᵢ · 2⁵³⌉`, so a draw is compared as an integer,
    /// with neither a float made of it nor a chain of additions.
    thresholds: SmallVec<[u64; 8]>,
    _values: PhantomData<fn() -> T>,
}

impl<T: Category, R: Real> PartialEq for Categorical<T, R> {
    /// Equal probabilities (the cache of logarithms is not compared).
    fn eq(&self, other: &Self) -> bool {
        self.probs == other.probs
    }
}

impl<T: Category, R: Real> fmt::Debug for Categorical<T, R> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Categorical")
            .field("probs", &self.probs)
            .finish()
    }
}

/// Checks the number of categories against `T`.
fn check_len<T: Category>(param: &str, len: usize) -> Result<(), ParamError> {
    if len == 0 {
        return Err(invalid(
            NAME,
            param,
            "must have at least one category, got an empty slice",
        ));
    }
    if let Some(n) = T::COUNT
        && n != len
    {
        return Err(invalid(
            NAME,
            param,
            format!(
                "a Categorical over `{}` needs exactly {n} entries (one per value of `{}`), got {len}",
                T::TYPE_NAME,
                T::TYPE_NAME
            ),
        ));
    }
    if let Some(i) = (0..len).find(|&i| T::from_index(i).is_none()) {
        return Err(invalid(
            NAME,
            param,
            format!(
                "`{}::from_index({i})` returned None, so `{}` has fewer than {len} values",
                T::TYPE_NAME,
                T::TYPE_NAME
            ),
        ));
    }
    Ok(())
}

/// Checks that `probs` (as `f64`) is a probability vector.
/// Checks the probabilities and returns their sum (within the tolerance of 1).
fn check_probs<T: Category>(
    probs: impl Iterator<Item = f64>,
    len: usize,
) -> Result<f64, ParamError> {
    check_len::<T>("probs", len)?;
    let mut sum = 0.0;
    for (i, p) in probs.enumerate() {
        sum += non_negative(NAME, Indexed("probs", i), p)?;
    }
    if (sum - 1.0).abs() > SUM_TOLERANCE {
        return Err(invalid(
            NAME,
            "probs",
            format!(
                "probabilities must sum to 1 (within {SUM_TOLERANCE:e}), got a sum of {sum}; \
                 use `Categorical::from_weights` to normalise unnormalised weights"
            ),
        ));
    }
    Ok(sum)
}

impl<T: Category> Categorical<T, f64> {
    /// A categorical distribution with the given probabilities.
    ///
    /// ```
    /// use cardespot::dist::Categorical;
    /// let d = Categorical::<usize>::new(&[0.5, 0.0, 0.5])?;
    /// assert_eq!(d.prob(2), 0.5);
    /// assert!(Categorical::<usize>::new(&[0.5, 0.6]).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `probs` is empty, has the wrong length for `T`, has an entry that is
    /// negative or not finite (`probs[i]`), or does not sum to 1 within 1e-6 (`probs`).
    pub fn new(probs: &[f64]) -> Result<Self, ParamError> {
        Self::with_probs(probs)
    }

    /// A categorical distribution with probabilities proportional to `weights`.
    ///
    /// ```
    /// use cardespot::dist::Categorical;
    /// let d = Categorical::<usize>::from_weights(&[1.0, 3.0])?;
    /// assert_eq!(d.probs(), &[0.25, 0.75]);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `weights` is empty, has the wrong length for `T`, has an entry that is
    /// negative or not finite (`weights[i]`), or is all zero (`weights`).
    pub fn from_weights(weights: &[f64]) -> Result<Self, ParamError> {
        check_len::<T>("weights", weights.len())?;
        let mut max = 0.0f64;
        for (i, &w) in weights.iter().enumerate() {
            max = max.max(non_negative(NAME, Indexed("weights", i), w)?);
        }
        if max <= 0.0 {
            return Err(invalid(
                NAME,
                "weights",
                "the weights must have a positive sum, but they are all zero",
            ));
        }
        // Dividing by the largest weight first keeps the sum finite (it is in [1, len]).
        let sum: f64 = weights.iter().map(|w| w / max).sum();
        let probs = weights.iter().map(|w| w / max / sum).collect();
        Self::from_checked(probs)
    }

    /// A categorical distribution with probabilities `softmax(logits)`.
    ///
    /// A logit of `-inf` gives that category probability zero.
    ///
    /// ```
    /// use cardespot::dist::Categorical;
    /// let d = Categorical::<usize>::from_logits(&[0.0, 2f64.ln()])?;
    /// assert!((d.prob(1) - 2.0 / 3.0).abs() < 1e-15);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `logits` is empty, has the wrong length for `T`, has an entry that is
    /// NaN or `+inf` (`logits[i]`), or has no finite entry (`logits`).
    pub fn from_logits(logits: &[f64]) -> Result<Self, ParamError> {
        check_len::<T>("logits", logits.len())?;
        let mut max = f64::NEG_INFINITY;
        for (i, &x) in logits.iter().enumerate() {
            if x.is_nan() || x == f64::INFINITY {
                return Err(invalid(
                    NAME,
                    Indexed("logits", i),
                    format!("must be finite or -inf, got {x}"),
                ));
            }
            max = max.max(x);
        }
        if max == f64::NEG_INFINITY {
            return Err(invalid(
                NAME,
                "logits",
                "at least one logit must be finite, but all are -inf",
            ));
        }
        // exp(x - max) is in [0, 1] and is 1 at the maximum, so the sum is in [1, len].
        let sum: f64 = logits.iter().map(|x| (x - max).exp()).sum();
        let probs = logits.iter().map(|x| (x - max).exp() / sum).collect();
        Self::from_checked(probs)
    }
}

impl<T: Category, R: Real> Categorical<T, R> {
    /// A categorical distribution with probabilities of any [`Real`] type (checked like
    /// [`Categorical::new`], on their `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Categorical;
    /// let d = Categorical::<bool, f64>::with_probs(&[0.9, 0.1])?;
    /// assert_eq!(d.prob(true), 0.1);
    /// // `bool` has two values, so three probabilities are rejected.
    /// assert!(Categorical::<bool, f64>::with_probs(&[0.5, 0.25, 0.25]).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Categorical::new`].
    pub fn with_probs(probs: &[R]) -> Result<Self, ParamError> {
        let sum = check_probs::<T>(probs.iter().map(|p| p.to_f64()), probs.len())?;
        let mut probs = SmallVec::from_slice(probs);
        // Within the tolerance but visibly off 1 (more than rounding): renormalise, so that
        // the probabilities the distribution reports, scores and samples by sum to 1. The
        // division is in `R`, so a learner's gradient sees it.
        if (sum - 1.0).abs() > 1e-12 {
            let total = probs.iter().fold(R::zero(), |acc, &p| acc + p);
            for p in &mut probs {
                *p = *p / total;
            }
        }
        Self::from_checked(probs)
    }

    /// Wraps probabilities already known to be valid.
    ///
    /// # Errors
    /// [`ParamError`] should `T::from_index` refuse an index it accepted in the checks (an
    /// inconsistent [`Category`] impl).
    fn from_checked(probs: SmallVec<[R; 8]>) -> Result<Self, ParamError> {
        let last_nonzero = probs.iter().rposition(|p| p.to_f64() > 0.0).unwrap_or(0);
        let Some(last_value) = T::from_index(last_nonzero) else {
            return Err(invalid(
                NAME,
                "probs",
                format!(
                    "`{}::from_index({last_nonzero})` returned None after accepting it",
                    T::TYPE_NAME
                ),
            ));
        };
        let mut acc = 0.0;
        // Only for plain numbers: a learner's categoricals (of dual numbers) are built anew at
        // every step and scored, seldom drawn from, so they keep the float scan.
        let thresholds = probs
            .iter()
            .take(if R::PLAIN { probs.len() } else { 0 })
            .map(|p| {
                acc += p.to_f64();
                below_threshold(acc)
            })
            .collect();
        Ok(Categorical {
            probs,
            last_value,
            log_probs: OnceLock::new(),
            thresholds,
            _values: PhantomData,
        })
    }

    /// A draw by the float scan (what the thresholds of plain numbers stand for): the first
    /// index whose cumulative probability exceeds a uniform `rng.random::<f64>()`.
    fn sample_by_scan<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> T {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut index = self.last_value.index();
        for (i, p) in self.probs.iter().enumerate() {
            acc += p.to_f64();
            if u < acc {
                index = i;
                break;
            }
        }
        T::from_index(index).unwrap_or(self.last_value)
    }

    /// The probabilities, in index order.
    pub fn probs(&self) -> &[R] {
        &self.probs
    }

    /// The probability of `v` (zero when its index is past the end).
    pub fn prob(&self, v: T) -> R {
        self.probs.get(v.index()).copied().unwrap_or_else(R::zero)
    }
}

impl<T: Category, R: Real> Distribution<R> for Categorical<T, R> {
    type Value = T;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> T {
        if !R::PLAIN {
            return self.sample_by_scan(rng);
        }
        // The draw `rng.random::<f64>()` makes, (x >> 11) · 2⁻⁵³, kept as its integer.
        let m = top_bits(rng.next_u64());
        let mut index = self.last_value.index();
        // The first index whose cumulative probability exceeds the uniform has nonzero
        // probability: the cumulative sum only grows at such indices.
        for (i, &t) in self.thresholds.iter().enumerate() {
            if m < t {
                index = i;
                break;
            }
        }
        // The constructors checked that `from_index` accepts every index below `len`.
        T::from_index(index).unwrap_or(self.last_value)
    }

    #[inline]
    fn log_prob(&self, value: &T) -> R {
        let i = value.index();
        if R::PLAIN {
            let logs = self
                .log_probs
                .get_or_init(|| self.probs.iter().map(|p| p.to_f64().ln()).collect());
            return logs.get(i).map_or(R::neg_infinity(), |&l| R::from_f64(l));
        }
        match self.probs.get(i) {
            Some(&p) => p.ln(),
            None => R::neg_infinity(),
        }
    }

    fn support_size(&self) -> Option<usize> {
        Some(self.probs.len())
    }

    fn support_point(&self, i: usize) -> Option<T> {
        if i < self.probs.len() {
            T::from_index(i)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::{FiniteType, SiteValue, Value};
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Action {
        Up,
        Down,
        Left,
    }

    static ACTION: FiniteType = FiniteType {
        name: "Action",
        labels: &["Up", "Down", "Left"],
    };

    impl SiteValue for Action {
        const TYPE_NAME: &'static str = "Action";
        fn to_value(&self) -> Value {
            Value::Finite {
                index: self.index() as u32,
                ty: &ACTION,
            }
        }
        fn from_value(value: &Value) -> Option<Self> {
            match value {
                Value::Finite { index, ty } if *ty == &ACTION => Self::from_index(*index as usize),
                _ => None,
            }
        }
    }

    impl Category for Action {
        const COUNT: Option<usize> = Some(3);
        fn index(self) -> usize {
            self as usize
        }
        fn from_index(i: usize) -> Option<Self> {
            [Action::Up, Action::Down, Action::Left].get(i).copied()
        }
    }

    /// A broken `Category` whose `from_index` rejects an index below `COUNT`.
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Broken;

    impl SiteValue for Broken {
        const TYPE_NAME: &'static str = "Broken";
        fn to_value(&self) -> Value {
            Value::Int(0)
        }
        fn from_value(_: &Value) -> Option<Self> {
            None
        }
    }

    impl Category for Broken {
        const COUNT: Option<usize> = Some(2);
        fn index(self) -> usize {
            0
        }
        fn from_index(i: usize) -> Option<Self> {
            (i == 0).then_some(Broken)
        }
    }

    fn err_string<T: std::fmt::Debug>(r: Result<T, super::ParamError>) -> String {
        r.unwrap_err().to_string()
    }

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(7)
    }

    #[test]
    fn log_prob_is_ln_prob() {
        let d: Categorical = Categorical::new(&[0.2, 0.0, 0.5, 0.3]).unwrap();
        assert!((d.log_prob(&0) - 0.2f64.ln()).abs() < 1e-15);
        assert_eq!(d.log_prob(&1), f64::NEG_INFINITY);
        assert!((d.log_prob(&2) - 0.5f64.ln()).abs() < 1e-15);
        assert_eq!(d.log_prob(&4), f64::NEG_INFINITY);
        assert_eq!(d.log_prob(&usize::MAX), f64::NEG_INFINITY);
        assert_eq!(d.prob(3), 0.3);
        assert_eq!(d.prob(9), 0.0);
        assert_eq!(d.name(), "Categorical");
    }

    #[test]
    fn support_sums_to_one() {
        let d: Categorical = Categorical::new(&[0.1, 0.2, 0.3, 0.15, 0.25]).unwrap();
        let n = d.support_size().unwrap();
        assert_eq!(n, 5);
        let total: f64 = (0..n)
            .map(|i| d.log_prob(&d.support_point(i).unwrap()).exp())
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(d.support_point(4), Some(4));
        assert_eq!(d.support_point(5), None);

        let e = Categorical::<Action>::new(&[0.5, 0.25, 0.25]).unwrap();
        let pts: Vec<_> = (0..3).map(|i| e.support_point(i).unwrap()).collect();
        assert_eq!(pts, [Action::Up, Action::Down, Action::Left]);
        assert_eq!(e.support_point(3), None);
        let total: f64 = pts.iter().map(|a| e.log_prob(a).exp()).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn frequencies_match_probabilities() {
        let probs = [0.1, 0.0, 0.35, 0.05, 0.5];
        let d: Categorical = Categorical::new(&probs).unwrap();
        let mut rng = rng();
        let n = 20_000;
        let mut counts = [0usize; 5];
        for _ in 0..n {
            counts[d.sample(&mut rng)] += 1;
        }
        assert_eq!(counts[1], 0, "a zero-probability category was sampled");
        for (i, &p) in probs.iter().enumerate() {
            let freq = counts[i] as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!(
                (freq - p).abs() <= 4.0 * se,
                "category {i}: frequency {freq}, probability {p}"
            );
        }
    }

    /// An RNG whose every word is the same: `u64::MAX` makes a uniform `f64` draw `1 - 2^-53`,
    /// `0` makes it `0`.
    struct ConstRng(u64);

    impl rand::TryRng for ConstRng {
        type Error = std::convert::Infallible;
        fn try_next_u32(&mut self) -> std::result::Result<u32, Self::Error> {
            Ok(self.0 as u32)
        }
        fn try_next_u64(&mut self) -> std::result::Result<u64, Self::Error> {
            Ok(self.0)
        }
        fn try_fill_bytes(&mut self, dst: &mut [u8]) -> std::result::Result<(), Self::Error> {
            dst.fill(self.0 as u8);
            Ok(())
        }
    }

    #[test]
    fn the_integer_draw_is_the_float_scan_s_for_every_draw() {
        // At each threshold and its neighbours (in the draw's top 53 bits, with every low-bit
        // pattern), at the ends, and at random draws: the same category as the float scan.
        let cases: [&[f64]; 5] = [
            &[0.25, 0.75],
            &[0.0, 0.5, 0.4999999, 0.0],
            &[0.1, 0.2, 0.3, 0.4],
            &[1e-17, 0.3, 0.0, 0.7 - 1e-17],
            &[0.1; 10],
        ];
        let mut rng = rng();
        for probs in cases {
            let d: Categorical = Categorical::new(probs).unwrap();
            let mut draws = vec![0, u64::MAX, 1 << 11, (1 << 11) - 1];
            for &t in &d.thresholds {
                for m in [t.saturating_sub(1), t, t + 1] {
                    draws.extend([m << 11, (m << 11) | 0x7ff]);
                }
            }
            draws.extend((0..10_000).map(|_| rand::Rng::next_u64(&mut rng)));
            for x in draws {
                assert_eq!(
                    d.sample(&mut ConstRng(x)),
                    d.sample_by_scan(&mut ConstRng(x)),
                    "{probs:?} at {x:#x}"
                );
            }
        }
    }

    #[test]
    fn rounding_falls_back_to_the_last_nonzero_category() {
        // The probabilities sum to slightly less than 1, so a draw near 1 ends the scan without
        // a hit: the fallback must be the last nonzero category, not the trailing zero one.
        let d: Categorical = Categorical::new(&[0.0, 0.5, 0.4999999, 0.0]).unwrap();
        assert_eq!(d.sample(&mut ConstRng(u64::MAX)), 2);
        let one: Categorical = Categorical::new(&[0.0, 0.0, 1.0, 0.0]).unwrap();
        assert_eq!(one.sample(&mut ConstRng(u64::MAX)), 2);
        // A draw of exactly 0 must skip the leading zero-probability categories.
        assert_eq!(d.sample(&mut ConstRng(0)), 1);
        assert_eq!(one.sample(&mut ConstRng(0)), 2);
        let mut rng = rng();
        for _ in 0..1000 {
            assert_eq!(one.sample(&mut rng), 2);
        }
    }

    #[test]
    fn samples_a_custom_enum() {
        let d = Categorical::<Action>::new(&[0.0, 0.3, 0.7]).unwrap();
        let mut rng = rng();
        let n = 20_000;
        let left = (0..n)
            .filter(|_| {
                let a = d.sample(&mut rng);
                assert_ne!(a, Action::Up);
                a == Action::Left
            })
            .count();
        let freq = left as f64 / n as f64;
        let se = (0.7 * 0.3 / n as f64).sqrt();
        assert!((freq - 0.7).abs() <= 4.0 * se, "{freq}");
        assert_eq!(d.log_prob(&Action::Up), f64::NEG_INFINITY);
        assert!((d.log_prob(&Action::Down) - 0.3f64.ln()).abs() < 1e-15);
    }

    #[test]
    fn custom_enum_needs_one_probability_per_value() {
        let e = err_string(Categorical::<Action>::new(&[0.5, 0.5]));
        assert!(e.contains("`probs`") && e.contains("Action"), "{e}");
        assert!(e.contains("exactly 3") && e.contains("got 2"), "{e}");
        let e = err_string(Categorical::<Action>::from_weights(&[1.0; 4]));
        assert!(e.contains("`weights`") && e.contains("Action"), "{e}");
        let e = err_string(Categorical::<Action>::from_logits(&[0.0]));
        assert!(e.contains("`logits`") && e.contains("Action"), "{e}");
        let e = err_string(Categorical::<Action, f64>::with_probs(&[1.0]));
        assert!(e.contains("`probs`") && e.contains("Action"), "{e}");
        let e = err_string(Categorical::<Broken>::new(&[0.5, 0.5]));
        assert!(e.contains("Broken::from_index(1)"), "{e}");
    }

    #[test]
    fn constructor_errors_name_the_parameter() {
        let e = err_string(Categorical::<usize>::new(&[]));
        assert!(e.contains("`probs`") && e.contains("empty"), "{e}");
        let e = err_string(Categorical::<usize>::new(&[0.5, -0.5, 1.0]));
        assert!(e.contains("`probs[1]`") && e.contains("got -0.5"), "{e}");
        let e = err_string(Categorical::<usize>::new(&[0.5, f64::NAN]));
        assert!(e.contains("`probs[1]`") && e.contains("NaN"), "{e}");
        let e = err_string(Categorical::<usize>::new(&[f64::INFINITY, 0.0]));
        assert!(e.contains("`probs[0]`"), "{e}");
        let e = err_string(Categorical::<usize>::new(&[0.5, 0.6]));
        assert!(
            e.contains("`probs`") && e.contains("sum") && e.contains("from_weights"),
            "{e}"
        );
        let e = err_string(Categorical::<usize, f64>::with_probs(&[0.5, 0.2]));
        assert!(e.contains("`probs`") && e.contains("from_weights"), "{e}");

        let e = err_string(Categorical::<usize>::from_weights(&[]));
        assert!(e.contains("`weights`") && e.contains("empty"), "{e}");
        let e = err_string(Categorical::<usize>::from_weights(&[1.0, -2.0]));
        assert!(e.contains("`weights[1]`"), "{e}");
        let e = err_string(Categorical::<usize>::from_weights(&[1.0, f64::INFINITY]));
        assert!(e.contains("`weights[1]`"), "{e}");
        let e = err_string(Categorical::<usize>::from_weights(&[0.0, 0.0]));
        assert!(e.contains("`weights`") && e.contains("all zero"), "{e}");

        let e = err_string(Categorical::<usize>::from_logits(&[]));
        assert!(e.contains("`logits`") && e.contains("empty"), "{e}");
        let e = err_string(Categorical::<usize>::from_logits(&[0.0, f64::NAN]));
        assert!(e.contains("`logits[1]`") && e.contains("NaN"), "{e}");
        let e = err_string(Categorical::<usize>::from_logits(&[f64::INFINITY, 0.0]));
        assert!(e.contains("`logits[0]`"), "{e}");
        let e = err_string(Categorical::<usize>::from_logits(&[f64::NEG_INFINITY; 2]));
        assert!(e.contains("`logits`") && e.contains("finite"), "{e}");
    }

    #[test]
    fn from_weights_normalises() {
        let d: Categorical = Categorical::from_weights(&[2.0, 0.0, 6.0]).unwrap();
        assert_eq!(d.probs(), &[0.25, 0.0, 0.75]);
        // Huge weights do not overflow the sum.
        let d: Categorical = Categorical::from_weights(&[f64::MAX, f64::MAX]).unwrap();
        assert_eq!(d.probs(), &[0.5, 0.5]);
        // Tiny ones do not underflow it.
        let d: Categorical = Categorical::from_weights(&[5e-324, 5e-324]).unwrap();
        assert_eq!(d.probs(), &[0.5, 0.5]);
    }

    #[test]
    fn from_logits_equals_new_of_softmax() {
        let logits = [1.0, -2.0, 0.5, 3.0];
        let z: f64 = logits.iter().map(|x: &f64| x.exp()).sum();
        let softmax: Vec<f64> = logits.iter().map(|x| x.exp() / z).collect();
        let a: Categorical = Categorical::from_logits(&logits).unwrap();
        let b: Categorical = Categorical::new(&softmax).unwrap();
        for (p, q) in a.probs().iter().zip(b.probs()) {
            assert!((p - q).abs() < 1e-15, "{p} vs {q}");
        }
        for i in 0..4 {
            assert!((a.log_prob(&i) - b.log_prob(&i)).abs() < 1e-12);
        }
        // Large logits are stable, and -inf means probability zero.
        let c: Categorical =
            Categorical::from_logits(&[1000.0, 1000.0, f64::NEG_INFINITY]).unwrap();
        assert_eq!(c.probs(), &[0.5, 0.5, 0.0]);
    }

    #[test]
    fn small_supports_stay_inline() {
        let d: Categorical = Categorical::new(&[0.125; 8]).unwrap();
        assert!(!d.probs.spilled());
        let d: Categorical = Categorical::from_weights(&[1.0; 8]).unwrap();
        assert!(!d.probs.spilled());
        let d: Categorical = Categorical::from_weights(&[1.0; 9]).unwrap();
        assert_eq!(d.support_size(), Some(9));
    }

    #[test]
    fn bool_categories() {
        let d = Categorical::<bool>::new(&[0.25, 0.75]).unwrap();
        assert!((d.log_prob(&true) - 0.75f64.ln()).abs() < 1e-15);
        assert_eq!(d.support_point(0), Some(false));
        assert!(Categorical::<bool>::new(&[1.0]).is_err());
    }
}
