//! The Dirichlet distribution over the probability simplex, and the [`Simplex`] value type.

use std::ops::Index;

use rand::RngExt;
use smallvec::SmallVec;

use super::Distribution;
use super::validate::{Indexed, invalid, shape};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;
use crate::value::{SiteValue, Value};

const NAME: &str = "Dirichlet";
/// How far a point's coordinates may sum from 1 and still be on the simplex.
const SIMPLEX_TOLERANCE: f64 = 1e-9;

/// A point of the probability simplex: non-negative coordinates summing to 1, the value of a
/// [`Dirichlet`] site. Up to 8 coordinates are stored without heap allocation.
///
/// A `Simplex` built with [`Simplex::from_slice`] or read back from a [`Value`] is not
/// checked; [`Dirichlet::log_prob`](Distribution::log_prob) is `-inf` at points off the
/// simplex.
///
/// ```
/// use cardespot::dist::Simplex;
/// let x = Simplex::from_slice(&[0.25, 0.75]);
/// assert_eq!((x.len(), x[1]), (2, 0.75));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Simplex<R: Real = f64>(SmallVec<[R; 8]>);

impl<R: Real> Simplex<R> {
    /// A point with the given coordinates (not checked).
    ///
    /// ```
    /// use cardespot::dist::Simplex;
    /// assert_eq!(Simplex::from_slice(&[0.5, 0.5]).as_slice(), &[0.5, 0.5]);
    /// ```
    pub fn from_slice(coords: &[R]) -> Self {
        Simplex(SmallVec::from_slice(coords))
    }

    /// The coordinates.
    pub fn as_slice(&self) -> &[R] {
        &self.0
    }

    /// The number of coordinates.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no coordinates.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<R: Real> Index<usize> for Simplex<R> {
    type Output = R;

    fn index(&self, i: usize) -> &R {
        &self.0[i]
    }
}

impl<R: Real> SiteValue for Simplex<R> {
    const TYPE_NAME: &'static str = "Simplex";

    fn to_value(&self) -> Value {
        Value::Vector(self.0.iter().map(|x| x.to_f64()).collect())
    }

    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Vector(v) => Some(Simplex(v.iter().map(|&x| R::from_f64(x)).collect())),
            _ => None,
        }
    }
}

/// How one coordinate is drawn: `ln G` with `G ~ Gamma(shape, 1)`, plus `ln(U) / alpha` when
/// `alpha < 1` was boosted to `shape = alpha + 1` (so tiny `alpha` cannot underflow `G` to 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coord {
    gamma: rand_distr::Gamma<f64>,
    alpha: f64,
    boosted: bool,
}

impl Coord {
    /// The sampler of a coordinate (built when sampling: a Dirichlet is built on every model
    /// run but sampled rarely, so it stores only its concentration).
    fn new(alpha: f64) -> std::result::Result<Coord, rand_distr::GammaError> {
        let boosted = alpha < 1.0;
        let shape = if boosted { alpha + 1.0 } else { alpha };
        Ok(Coord {
            gamma: rand_distr::Gamma::new(shape, 1.0)?,
            alpha,
            boosted,
        })
    }
}

/// The Dirichlet distribution with concentration `α = (α₁, …, α_k)`, over [`Simplex`]
/// points of dimension `k ≥ 2`. Up to 8 categories are stored without heap allocation.
///
/// ```
/// use cardespot::dist::{Dirichlet, Distribution, Simplex};
/// let d = Dirichlet::new(&[1.0, 1.0, 1.0])?;
/// // The flat Dirichlet on the 2-simplex has density 2.
/// let lp = d.log_prob(&Simplex::from_slice(&[0.2, 0.3, 0.5]));
/// assert!((lp - 2f64.ln()).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Dirichlet<R: Real = f64> {
    concentration: SmallVec<[R; 8]>,
}

impl Dirichlet<f64> {
    /// The Dirichlet distribution with the given concentration.
    ///
    /// ```
    /// use cardespot::dist::Dirichlet;
    /// assert_eq!(Dirichlet::new(&[0.5, 2.0])?.dim(), 2);
    /// assert!(Dirichlet::new(&[1.0]).is_err());
    /// assert!(Dirichlet::new(&[1.0, 0.0]).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when there are fewer than two entries or their sum overflows
    /// (`concentration`), or an entry is not positive and finite (`concentration[i]`).
    pub fn new(concentration: &[f64]) -> Result<Self, ParamError> {
        Self::with_concentration(concentration)
    }

    /// The flat Dirichlet on `k` categories (all concentrations 1): uniform on the simplex.
    ///
    /// ```
    /// use cardespot::dist::Dirichlet;
    /// assert_eq!(Dirichlet::uniform(3)?.concentration(), &[1.0, 1.0, 1.0]);
    /// assert!(Dirichlet::uniform(1).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] (`k`) when `k < 2` or `k >` [`MAX_CATEGORIES`](crate::dist::MAX_CATEGORIES).
    pub fn uniform(k: usize) -> Result<Self, ParamError> {
        crate::dist::validate::categories(NAME, "k", k)?;
        let ones: SmallVec<[f64; 8]> = smallvec::smallvec![1.0; k];
        Self::with_concentration(&ones)
    }
}

impl<R: Real> Dirichlet<R> {
    /// The symmetric Dirichlet with `k` categories, each of concentration `alpha`, for any
    /// scalar type (`symmetric(k, 1.0)` is uniform on the simplex).
    ///
    /// ```
    /// use cardespot::dist::{Dirichlet, Distribution};
    /// let d = Dirichlet::<f64>::symmetric(3, 1.0).unwrap();
    /// assert_eq!(d.dim(), 3);
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `k < 2`, `k >` [`MAX_CATEGORIES`](crate::dist::MAX_CATEGORIES), or
    /// `alpha` is not positive and finite.
    pub fn symmetric(k: usize, alpha: f64) -> Result<Self, ParamError> {
        crate::dist::validate::categories(NAME, "k", k)?;
        let conc: SmallVec<[R; 8]> = smallvec::smallvec![R::from_f64(alpha); k];
        Self::with_concentration(&conc)
    }

    /// The Dirichlet distribution with a concentration of any [`Real`] type (checked like
    /// [`Dirichlet::new`], on its `f64` values).
    ///
    /// ```
    /// use cardespot::dist::Dirichlet;
    /// assert_eq!(Dirichlet::<f64>::with_concentration(&[1.0, 2.0, 3.0])?.dim(), 3);
    /// assert!(Dirichlet::<f64>::with_concentration(&[1.0, f64::NAN]).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As for [`Dirichlet::new`].
    pub fn with_concentration(concentration: &[R]) -> Result<Self, ParamError> {
        let k = concentration.len();
        crate::dist::validate::categories(NAME, "concentration", k)?;
        let mut total = 0.0;
        for (i, a) in concentration.iter().enumerate() {
            let alpha = shape(NAME, Indexed("concentration", i), a.to_f64())?;
            total += alpha;
            Coord::new(alpha).map_err(|e| {
                invalid(
                    NAME,
                    Indexed("concentration", i),
                    format!("rejected by the sampler: {e}"),
                )
            })?;
        }
        if !total.is_finite() {
            return Err(invalid(
                NAME,
                "concentration",
                "the sum of the concentrations must be finite, got inf",
            ));
        }
        Ok(Dirichlet {
            concentration: SmallVec::from_slice(concentration),
        })
    }

    /// The concentration parameters.
    pub fn concentration(&self) -> &[R] {
        &self.concentration
    }

    /// The number of categories `k`.
    pub fn dim(&self) -> usize {
        self.concentration.len()
    }
}

impl<R: Real> Distribution<R> for Dirichlet<R> {
    type Value = Simplex<R>;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> Simplex<R> {
        // Independent Gamma(αᵢ, 1) draws, normalised; computed in log space so that small
        // concentrations (whose draws underflow) still give a point on the simplex.
        let coords: SmallVec<[Coord; 8]> = self
            .concentration
            .iter()
            .filter_map(|a| Coord::new(a.to_f64()).ok())
            .collect();
        let mut logs: SmallVec<[f64; 8]> = SmallVec::with_capacity(coords.len());
        let mut max = f64::NEG_INFINITY;
        for c in &coords {
            let mut l: f64 = rand_distr::Distribution::<f64>::sample(&c.gamma, rng).ln();
            if c.boosted {
                // U in (0, 1], so ln U is finite and ln(1) / α = 0 even for subnormal α.
                let u: f64 = 1.0 - rng.random::<f64>();
                l += f64::ln(u) / c.alpha;
            }
            max = max.max(l);
            logs.push(l);
        }
        if max == f64::NEG_INFINITY {
            // Every draw underflowed, which only happens for vanishing concentrations; as
            // α → 0 the Dirichlet tends to the vertex i with probability αᵢ / Σα (drawn just
            // inside the simplex, as below).
            let total: f64 = coords.iter().map(|c| c.alpha).sum();
            let u = rng.random::<f64>() * total;
            let mut acc = 0.0;
            let mut vertex = coords.len() - 1;
            for (i, c) in coords.iter().enumerate() {
                acc += c.alpha;
                if u < acc {
                    vertex = i;
                    break;
                }
            }
            return Simplex(
                (0..coords.len())
                    .map(|i| {
                        if i == vertex {
                            R::one()
                        } else {
                            R::from_f64(f64::MIN_POSITIVE)
                        }
                    })
                    .collect(),
            );
        }
        // exp(l - max) is in [0, 1] and 1 at the maximum, so the sum is in [1, k].
        let mut sum = 0.0;
        for l in &mut logs {
            *l = (*l - max).exp();
            sum += *l;
        }
        // A coordinate that underflowed to 0 is moved to the least positive normal float: the
        // point stays on the simplex within rounding but inside its open interior, where the
        // density is finite.
        Simplex(
            logs.iter()
                .map(|&g| R::from_f64((g / sum).max(f64::MIN_POSITIVE)))
                .collect(),
        )
    }

    fn log_prob(&self, value: &Simplex<R>) -> R {
        if value.len() != self.concentration.len() {
            return R::neg_infinity();
        }
        let mut sum = 0.0;
        for x in value.as_slice() {
            let x = x.to_f64();
            if !(x >= 0.0 && x.is_finite()) {
                return R::neg_infinity();
            }
            sum += x;
        }
        if (sum - 1.0).abs() > SIMPLEX_TOLERANCE {
            return R::neg_infinity();
        }
        // On the boundary (xᵢ = 0) the factor xᵢ^(αᵢ-1) is 1 for αᵢ = 1, 0 for αᵢ > 1 and
        // unbounded for αᵢ < 1; a zero factor wins over an unbounded one.
        let mut unbounded = false;
        // The log normaliser lnΓ(Σα) − Σ lnΓ(αᵢ), computed here rather than at construction:
        // models build their priors on every run but score them once per learner step.
        let mut sum = R::zero();
        let mut lp = R::zero();
        for &a in &self.concentration {
            sum += a;
            lp -= a.ln_gamma();
        }
        lp += sum.ln_gamma();
        for (&a, &x) in self.concentration.iter().zip(value.as_slice()) {
            if x.to_f64() == 0.0 {
                let alpha = a.to_f64();
                if alpha > 1.0 {
                    return R::neg_infinity();
                }
                unbounded |= alpha < 1.0;
            } else {
                lp += (a - 1.0) * x.ln();
            }
        }
        if unbounded {
            R::from_f64(f64::INFINITY)
        } else {
            lp
        }
    }

    fn support(&self) -> Option<crate::dist::Support> {
        Some(crate::dist::Support::Simplex(self.dim()))
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<Simplex<R>> {
        (flat.len() == self.dim()).then(|| Simplex::from_slice(flat))
    }

    fn init_flat(&self) -> Option<SmallVec<[f64; 8]>> {
        let total: f64 = self.concentration().iter().map(|a| a.to_f64()).sum();
        Some(
            self.concentration()
                .iter()
                .map(|a| a.to_f64() / total)
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::ln_gamma;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn pt(xs: &[f64]) -> Simplex {
        Simplex::from_slice(xs)
    }

    #[test]
    fn flat_density_is_two_everywhere() {
        let d = Dirichlet::new(&[1.0, 1.0, 1.0]).unwrap();
        let u = Dirichlet::uniform(3).unwrap();
        for x in [
            [0.2, 0.3, 0.5],
            [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
            [0.98, 0.01, 0.01],
            [0.0, 0.4, 0.6],
            [1.0, 0.0, 0.0],
        ] {
            assert!((d.log_prob(&pt(&x)) - 2f64.ln()).abs() < 1e-12, "{x:?}");
            assert!((u.log_prob(&pt(&x)) - 2f64.ln()).abs() < 1e-12, "{x:?}");
        }
        assert_eq!(d.name(), "Dirichlet");
    }

    #[test]
    fn log_prob_closed_form() {
        // Dirichlet(2, 3, 4): Γ(9) / (Γ(2) Γ(3) Γ(4)) = 40320 / 12 = 3360.
        let d = Dirichlet::new(&[2.0, 3.0, 4.0]).unwrap();
        let x = [0.2, 0.3, 0.5];
        let want = (3360.0 * 0.2 * 0.3f64.powi(2) * 0.5f64.powi(3)).ln();
        assert!((d.log_prob(&pt(&x)) - want).abs() < 1e-11);
        // Two categories: Dirichlet(a, b) at (x, 1 - x) is Beta(a, b) at x.
        let (a, b) = (0.7, 2.5);
        let d2 = Dirichlet::new(&[a, b]).unwrap();
        let x = 0.35f64;
        let beta = (a - 1.0) * x.ln() + (b - 1.0) * (1.0 - x).ln() - ln_gamma(a) - ln_gamma(b)
            + ln_gamma(a + b);
        assert!((d2.log_prob(&pt(&[x, 1.0 - x])) - beta).abs() < 1e-12);
    }

    #[test]
    fn off_simplex_is_impossible() {
        let d = Dirichlet::new(&[2.0, 3.0, 4.0]).unwrap();
        for x in [
            vec![0.2, 0.3],
            vec![0.2, 0.3, 0.4, 0.1],
            vec![0.2, 0.3, 0.6],
            vec![-0.1, 0.6, 0.5],
            vec![0.2, 0.3, 0.5 + 1e-8],
            vec![0.2, f64::NAN, 0.5],
            vec![f64::INFINITY, 0.0, 0.0],
        ] {
            assert_eq!(d.log_prob(&pt(&x)), f64::NEG_INFINITY, "{x:?}");
        }
        // Within the tolerance it is on the simplex.
        assert!(d.log_prob(&pt(&[0.2, 0.3, 0.5 + 1e-12])).is_finite());
    }

    #[test]
    fn boundary_points() {
        // αᵢ > 1 at xᵢ = 0: density zero.
        let d = Dirichlet::new(&[2.0, 1.0, 0.5]).unwrap();
        assert_eq!(d.log_prob(&pt(&[0.0, 0.5, 0.5])), f64::NEG_INFINITY);
        // αᵢ < 1 at xᵢ = 0: unbounded density, but never NaN.
        assert_eq!(d.log_prob(&pt(&[0.5, 0.5, 0.0])), f64::INFINITY);
        assert_eq!(d.log_prob(&pt(&[0.0, 1.0, 0.0])), f64::NEG_INFINITY);
        // αᵢ = 1 at xᵢ = 0: the factor is 1.
        let want = ln_gamma(3.5) - ln_gamma(2.0) - ln_gamma(0.5) + 0.5f64.ln() - 0.5 * 0.5f64.ln();
        assert!((d.log_prob(&pt(&[0.5, 0.0, 0.5])) - want).abs() < 1e-12);
    }

    #[test]
    fn sample_means() {
        for alpha in [[2.0, 3.0, 5.0], [0.1, 0.2, 0.3]] {
            let d = Dirichlet::new(&alpha).unwrap();
            let a0: f64 = alpha.iter().sum();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
            let n = 20_000;
            let mut sums = [0.0; 3];
            for _ in 0..n {
                let x = d.sample(&mut rng);
                assert_eq!(x.len(), 3);
                let total: f64 = x.as_slice().iter().sum();
                assert!((total - 1.0).abs() < 1e-12, "{x:?}");
                assert!(x.as_slice().iter().all(|&v| v >= 0.0));
                assert!(!d.log_prob(&x).is_nan(), "{x:?}");
                for (s, v) in sums.iter_mut().zip(x.as_slice()) {
                    *s += v;
                }
            }
            for (i, &a) in alpha.iter().enumerate() {
                let mean = sums[i] / n as f64;
                let m = a / a0;
                let sd = (m * (1.0 - m) / (a0 + 1.0)).sqrt();
                assert!(
                    (mean - m).abs() <= 4.0 * sd / (n as f64).sqrt(),
                    "α = {alpha:?}, coordinate {i}: {mean} vs {m}"
                );
            }
        }
    }

    #[test]
    fn tiny_concentrations_give_vertices_not_nan() {
        let d = Dirichlet::new(&[1e-310, 3e-310]).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let n = 20_000;
        let mut second = 0;
        let tiny = f64::MIN_POSITIVE;
        for _ in 0..n {
            let x = d.sample(&mut rng);
            // A vertex, just inside the simplex, where the density is finite.
            assert!(
                x.as_slice() == [1.0, tiny] || x.as_slice() == [tiny, 1.0],
                "{x:?}"
            );
            assert!(d.log_prob(&x).is_finite(), "{x:?}");
            second += (x[1] == 1.0) as usize;
        }
        // The vertex probabilities tend to αᵢ / Σα = (1/4, 3/4).
        let freq = second as f64 / n as f64;
        let se = (0.75f64 * 0.25 / n as f64).sqrt();
        assert!((freq - 0.75).abs() <= 4.0 * se, "{freq}");
    }

    #[test]
    fn small_dirichlets_stay_inline() {
        let d = Dirichlet::uniform(8).unwrap();
        assert!(!d.concentration.spilled());
        let x = d.sample(&mut Xoshiro256PlusPlus::seed_from_u64(1));
        assert!(!x.0.spilled());
        let big = Dirichlet::uniform(12).unwrap();
        let x = big.sample(&mut Xoshiro256PlusPlus::seed_from_u64(1));
        assert_eq!(x.len(), 12);
        assert!(big.log_prob(&x).is_finite());
    }

    #[test]
    fn simplex_site_value_round_trip() {
        let x = pt(&[0.25, 0.5, 0.25]);
        let v = x.to_value();
        assert_eq!(v, Value::Vector(vec![0.25, 0.5, 0.25].into()));
        assert_eq!(Simplex::<f64>::from_value(&v), Some(x.clone()));
        assert_eq!(Simplex::<f64>::from_value(&Value::Real(0.5)), None);
        assert_eq!(<Simplex as SiteValue>::TYPE_NAME, "Simplex");
        assert_eq!(x.as_slice(), &[0.25, 0.5, 0.25]);
        assert_eq!((x.len(), x.is_empty(), x[2]), (3, false, 0.25));
    }

    #[test]
    fn constructor_errors() {
        let e = Dirichlet::new(&[]).unwrap_err().to_string();
        assert!(
            e.contains("`concentration`") && e.contains("at least 2"),
            "{e}"
        );
        let e = Dirichlet::new(&[2.0]).unwrap_err().to_string();
        assert!(e.contains("`concentration`") && e.contains("got 1"), "{e}");
        let e = Dirichlet::new(&[1.0, -1.0]).unwrap_err().to_string();
        assert!(
            e.contains("`concentration[1]`") && e.contains("positive"),
            "{e}"
        );
        let e = Dirichlet::new(&[f64::NAN, 1.0]).unwrap_err().to_string();
        assert!(e.contains("`concentration[0]`"), "{e}");
        let e = Dirichlet::new(&[1.0, f64::INFINITY])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`concentration[1]`"), "{e}");
        let e = Dirichlet::new(&[f64::MAX, f64::MAX])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`concentration[0]`") && e.contains("1e10"),
            "{e}"
        );
        let e = Dirichlet::uniform(0).unwrap_err().to_string();
        assert!(e.contains("`k`") && e.contains("at least 2"), "{e}");
        let e = Dirichlet::<f64>::with_concentration(&[0.0, 1.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`concentration[0]`"), "{e}");
    }
}
