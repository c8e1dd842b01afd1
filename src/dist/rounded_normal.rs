//! A Gaussian reading rounded to cells: the sensor model of a discrete planner.

use rand_distr::{Distribution as _, StandardNormal};

use super::Distribution;
use super::validate::{finite, invalid, positive, scale as valid_scale};
use crate::dist::{MAX_CATEGORIES, ParamError};
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "RoundedNormal";

/// The largest cell index a reading may reach, 2⁵²: below it every cell edge is an exact
/// `f64`, so neighbouring cells never share an edge.
const MAX_CELL_INDEX: u64 = 1 << 52;
/// [`MAX_CELL_INDEX`] as an `f64` (exact: a power of two).
#[allow(clippy::cast_precision_loss)]
const MAX_CELL: f64 = MAX_CELL_INDEX as f64;

/// A normal reading N(`loc`, `scale`²) reported as the cell it falls in: value `k` means the
/// reading lay in [(k − ½)·`width`, (k + ½)·`width`), so P(k) = Φ(b) − Φ(a) with a and b the
/// cell's edges in standard units (computed in the tail where a cell lies, so a reading 30 σ
/// out still has its probability, about 10⁻¹⁹⁸). A discrete planner (DESPOT, POMCP) can then
/// branch on readings that a continuous sensor makes.
///
/// [`clamped`](Self::clamped) makes the sensor saturate at cells `lo..=hi` (readings beyond
/// them report the end cell, which takes the tail's mass): the support is then finite, and
/// the exact queries can enumerate it.
///
/// ```
/// use cardespot::dist::{Distribution, RoundedNormal};
/// // A GPS fix of a position 1.2 m east, σ = 0.5 m, reported in 1 m cells.
/// let gps = RoundedNormal::new(1.2, 0.5, 1.0)?;
/// let p1: f64 = gps.log_prob(&1).exp();
/// // Φ((1.5 − 1.2) / 0.5) − Φ((0.5 − 1.2) / 0.5)
/// assert!((p1 - (0.725_746_882_249_926_5 - 0.080_756_659_233_771_08)).abs() < 1e-12);
/// // Saturating at cells 0..=3: cell 3 holds every reading past 2.5 m.
/// let clamped = RoundedNormal::clamped(1.2, 0.5, 1.0, 0, 3)?;
/// assert_eq!(Distribution::<f64>::support_size(&clamped), Some(4));
/// # Ok::<(), cardespot::dist::ParamError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundedNormal<R: Real = f64> {
    loc: R,
    scale: R,
    width: f64,
    /// The saturating cells `lo..=hi`, if any.
    cells: Option<(i64, i64)>,
}

impl RoundedNormal<f64> {
    /// A reading N(`loc`, `scale`²) rounded to cells of `width`.
    ///
    /// # Errors
    /// [`ParamError`] when `loc` is not finite, `scale` is not a positive normal number,
    /// `width` is not positive and finite, or readings within 40 σ of `loc` fall in cells past
    /// 2⁵² (use wider cells).
    pub fn new(loc: f64, scale: f64, width: f64) -> Result<Self, ParamError> {
        Self::with_params(loc, scale, width)
    }

    /// [`new`](Self::new) saturating at cells `lo..=hi`: readings below cell `lo` report `lo`,
    /// readings above `hi` report `hi`.
    ///
    /// # Errors
    /// As [`new`](Self::new), and when `lo > hi`, the range has more than
    /// [`MAX_CATEGORIES`] cells, or a bound lies past 2⁵².
    pub fn clamped(loc: f64, scale: f64, width: f64, lo: i64, hi: i64) -> Result<Self, ParamError> {
        Self::with_params(loc, scale, width)?.saturating(lo, hi)
    }
}

impl<R: Real> RoundedNormal<R> {
    /// [`RoundedNormal::new`] with a mean and a scale of any [`Real`] type (a learner fits
    /// them through Φ), checked on their `f64` values.
    ///
    /// # Errors
    /// As [`RoundedNormal::new`].
    pub fn with_params(loc: R, scale: R, width: f64) -> Result<Self, ParamError> {
        let (l, s) = (loc.to_f64(), scale.to_f64());
        finite(NAME, "loc", l)?;
        valid_scale(NAME, "scale", s)?;
        positive(NAME, "width", width)?;
        if (l.abs() + 40.0 * s) / width > MAX_CELL {
            return Err(invalid(
                NAME,
                "width",
                format!(
                    "readings within 40 σ of loc = {l} (σ = {s}) fall in cells of width {width} \
                     past 2⁵², where cell edges are no longer exact: use wider cells or \
                     measure from a nearer origin"
                ),
            ));
        }
        Ok(RoundedNormal {
            loc,
            scale,
            width,
            cells: None,
        })
    }

    /// The same sensor saturating at cells `lo..=hi`.
    ///
    /// # Errors
    /// As [`RoundedNormal::clamped`].
    pub fn saturating(self, lo: i64, hi: i64) -> Result<Self, ParamError> {
        if lo > hi {
            return Err(invalid(
                NAME,
                "lo",
                format!("the lowest cell {lo} is above the highest {hi}"),
            ));
        }
        for (name, b) in [("lo", lo), ("hi", hi)] {
            if b.unsigned_abs() > MAX_CELL_INDEX {
                return Err(invalid(NAME, name, format!("cell {b} lies past 2⁵²")));
            }
        }
        if hi.abs_diff(lo) >= MAX_CATEGORIES as u64 {
            return Err(invalid(
                NAME,
                "hi",
                format!(
                    "{} cells exceed the limit of {MAX_CATEGORIES} (`dist::MAX_CATEGORIES`): use \
                     wider cells",
                    u128::from(hi.abs_diff(lo)) + 1
                ),
            ));
        }
        Ok(RoundedNormal {
            cells: Some((lo, hi)),
            ..self
        })
    }

    /// The mean of the reading before rounding.
    pub fn loc(&self) -> R {
        self.loc
    }

    /// Its standard deviation.
    pub fn scale(&self) -> R {
        self.scale
    }

    /// The cell width.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The saturating cells, if any.
    pub fn cells(&self) -> Option<(i64, i64)> {
        self.cells
    }

    /// The cell a reading `x` reports.
    fn cell_of(&self, x: f64) -> i64 {
        // Saturating cast: within the validated range every cell index is exact.
        #[allow(clippy::cast_possible_truncation)]
        let k = (x / self.width + 0.5).floor() as i64;
        match self.cells {
            Some((lo, hi)) => k.clamp(lo, hi),
            None => k,
        }
    }
}

/// Φ(b) − Φ(a) for standard-unit edges `a < b` (`None`: ∓∞), from the tail the interval lies
/// in, so that a far cell keeps its small probability instead of a difference of two ones.
pub(crate) fn interval_mass<R: Real>(a: Option<R>, b: Option<R>) -> R {
    match (a, b) {
        (None, None) => R::one(),
        (None, Some(b)) => b.normal_cdf(),
        (Some(a), None) => (-a).normal_cdf(),
        (Some(a), Some(b)) if a.to_f64() > 0.0 => (-a).normal_cdf() - (-b).normal_cdf(),
        (Some(a), Some(b)) => b.normal_cdf() - a.normal_cdf(),
    }
}

impl<R: Real> Distribution<R> for RoundedNormal<R> {
    type Value = i64;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> i64 {
        let z: f64 = StandardNormal.sample(rng);
        self.cell_of(self.loc.to_f64() + self.scale.to_f64() * z)
    }

    fn log_prob(&self, k: &i64) -> R {
        let k = *k;
        if let Some((lo, hi)) = self.cells
            && !(lo..=hi).contains(&k)
        {
            return R::neg_infinity();
        }
        if k.unsigned_abs() > MAX_CELL_INDEX {
            return R::neg_infinity();
        }
        #[allow(clippy::cast_precision_loss)] // |k| ≤ 2⁵²: exact
        let kf = k as f64;
        let edge = |e: f64| (R::from_f64(e * self.width) - self.loc) / self.scale;
        let a = (self.cells.is_none_or(|(lo, _)| k > lo)).then(|| edge(kf - 0.5));
        let b = (self.cells.is_none_or(|(_, hi)| k < hi)).then(|| edge(kf + 0.5));
        let mass = interval_mass(a, b);
        if mass.to_f64() > 0.0 {
            mass.ln()
        } else {
            R::neg_infinity()
        }
    }

    fn support_size(&self) -> Option<usize> {
        self.cells
            .and_then(|(lo, hi)| usize::try_from(hi.abs_diff(lo)).ok())
            .map(|n| n + 1)
    }

    fn support_point(&self, i: usize) -> Option<i64> {
        let (lo, hi) = self.cells?;
        let k = lo.checked_add(i64::try_from(i).ok()?)?;
        (k <= hi).then_some(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::normal_cdf;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn p(d: &RoundedNormal, k: i64) -> f64 {
        Distribution::<f64>::log_prob(d, &k).exp()
    }

    #[test]
    fn cell_masses_are_differences_of_phi_and_sum_to_one() {
        let d = RoundedNormal::new(0.3, 0.8, 0.5).unwrap();
        let mut total = 0.0;
        for k in -40..=40 {
            let (a, b) = ((k as f64 - 0.5) * 0.5, (k as f64 + 0.5) * 0.5);
            let want = normal_cdf((b - 0.3) / 0.8) - normal_cdf((a - 0.3) / 0.8);
            assert!((p(&d, k) - want).abs() < 1e-15, "cell {k}");
            total += p(&d, k);
        }
        assert!((total - 1.0).abs() < 1e-14, "{total}");
    }

    #[test]
    fn a_far_cell_keeps_its_tail_probability() {
        // 30 σ above: Φ(−29.5) − Φ(−30.5) by the upper tail, not 1 − 1.
        let d = RoundedNormal::new(0.0, 1.0, 1.0).unwrap();
        let lp: f64 = Distribution::<f64>::log_prob(&d, &30);
        let want = (normal_cdf(-29.5) - normal_cdf(-30.5)).ln();
        assert!(lp.is_finite() && (lp - want).abs() < 1e-9, "{lp} vs {want}");
        let below: f64 = Distribution::<f64>::log_prob(&d, &-30);
        assert!((below - want).abs() < 1e-9);
    }

    #[test]
    fn a_clamped_sensor_puts_the_tails_on_its_end_cells() {
        let d = RoundedNormal::clamped(1.2, 0.5, 1.0, 0, 3).unwrap();
        assert!((p(&d, 0) - normal_cdf((0.5 - 1.2) / 0.5)).abs() < 1e-15);
        assert!((p(&d, 3) - normal_cdf(-(2.5 - 1.2) / 0.5)).abs() < 1e-15);
        let total: f64 = (0..4).map(|k| p(&d, k)).sum();
        assert!((total - 1.0).abs() < 1e-15);
        assert_eq!(p(&d, 4), 0.0);
        let points: Vec<i64> = (0..5)
            .filter_map(|i| Distribution::<f64>::support_point(&d, i))
            .collect();
        assert_eq!(points, [0, 1, 2, 3]);
    }

    #[test]
    fn draws_land_in_cells_with_their_probabilities() {
        let d = RoundedNormal::clamped(-0.4, 1.1, 0.7, -3, 2).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 100_000;
        let mut counts = [0usize; 6];
        for _ in 0..n {
            let k = Distribution::<f64>::sample(&d, &mut rng);
            counts[usize::try_from(k + 3).unwrap()] += 1;
        }
        for (i, c) in counts.iter().enumerate() {
            let q = p(&d, i as i64 - 3);
            let se = (q * (1.0 - q) / n as f64).sqrt();
            assert!(
                (*c as f64 / n as f64 - q).abs() < 4.0 * se + 1e-12,
                "cell {i}"
            );
        }
    }

    #[test]
    fn bad_parameters_name_themselves() {
        let param = |r: Result<RoundedNormal, ParamError>| r.unwrap_err().param;
        assert_eq!(param(RoundedNormal::new(f64::NAN, 1.0, 1.0)), "loc");
        assert_eq!(param(RoundedNormal::new(0.0, 0.0, 1.0)), "scale");
        assert_eq!(param(RoundedNormal::new(0.0, 1e-320, 1.0)), "scale");
        assert_eq!(param(RoundedNormal::new(0.0, 1.0, 0.0)), "width");
        assert_eq!(param(RoundedNormal::new(0.0, 1.0, f64::INFINITY)), "width");
        assert_eq!(param(RoundedNormal::new(1e300, 1.0, 1.0)), "width");
        assert_eq!(param(RoundedNormal::clamped(0.0, 1.0, 1.0, 3, 2)), "lo");
        assert_eq!(
            param(RoundedNormal::clamped(0.0, 1.0, 1.0, 0, i64::MAX)),
            "hi"
        );
        assert_eq!(
            param(RoundedNormal::clamped(0.0, 1.0, 1.0, 0, 1 << 21)),
            "hi"
        );
        // Out-of-range values have probability zero, never NaN.
        let d = RoundedNormal::new(0.0, 1.0, 1.0).unwrap();
        let lp: f64 = Distribution::<f64>::log_prob(&d, &i64::MIN);
        assert_eq!(lp, f64::NEG_INFINITY);
    }
}
