//! A range sensor (sonar, lidar beam, ultrasound) with a maximum range and dropouts, reporting
//! cells: the beam model of a discrete planner.

use rand::RngExt;
use rand_distr::{Distribution as _, StandardNormal};

use super::Distribution;
use super::rounded_normal::interval_mass;
use super::validate::{invalid, non_negative, positive, probability, scale as valid_scale};
use crate::dist::{MAX_CATEGORIES, ParamError};
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "RangeSensor";

/// The reading of a range sensor at true distance `range`: with probability `dropout` the beam
/// returns nothing and the sensor reports its maximum; otherwise the reading is
/// N(`range`, `noise`²) clipped to [0, `max_range`]. Readings are reported in cells of
/// `width`: cell `k < K` holds [k·width, (k+1)·width) (the last of them ends at `max_range`),
/// and cell K = ⌈`max_range` / `width`⌉ is the maximum reading, which takes the dropouts and
/// every reading at or past `max_range`. The support `0..=K` is finite, so the exact queries
/// enumerate it and a discrete planner branches on it.
///
/// A target beyond the maximum range is allowed (`range > max_range`): its hits mostly read
/// the maximum, as a real sensor's do.
///
/// ```
/// use cardespot::dist::{Distribution, RangeSensor};
/// // A wall 2.0 m away, σ = 0.1 m, 4 m maximum range, 5% dropouts, 0.5 m cells.
/// let sonar = RangeSensor::new(2.0, 0.1, 4.0, 0.05, 0.5)?;
/// assert_eq!(sonar.max_cell(), 8);
/// let p = |k: usize| -> f64 { sonar.log_prob(&k).exp() };
/// // The wall is on the edge of cells 3 and 4: each takes half of the 95% of hits.
/// assert!((p(3) - 0.475).abs() < 1e-6 && (p(4) - 0.475).abs() < 1e-6);
/// assert!((p(8) - 0.05).abs() < 1e-12);
/// let total: f64 = (0..=8).map(p).sum();
/// assert!((total - 1.0).abs() < 1e-12);
/// # Ok::<(), cardespot::dist::ParamError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeSensor<R: Real = f64> {
    range: R,
    noise: R,
    max_range: f64,
    dropout: R,
    width: f64,
    /// ⌈max_range / width⌉: the cell of the maximum reading.
    max_cell: usize,
}

impl RangeSensor<f64> {
    /// A sensor at true distance `range` with Gaussian `noise` (its standard deviation), a
    /// `max_range`, a `dropout` probability, reporting cells of `width`.
    ///
    /// # Errors
    /// [`ParamError`] when `range` is negative or not finite, `noise` is not a positive
    /// normal number, `max_range` or `width` is not positive and finite, `dropout` is outside
    /// [0, 1], or there would be more than [`MAX_CATEGORIES`]
    /// cells.
    pub fn new(
        range: f64,
        noise: f64,
        max_range: f64,
        dropout: f64,
        width: f64,
    ) -> Result<Self, ParamError> {
        Self::with_params(range, noise, max_range, dropout, width)
    }
}

impl<R: Real> RangeSensor<R> {
    /// [`RangeSensor::new`] with a range, noise and dropout of any [`Real`] type (a learner
    /// fits them), checked on their `f64` values.
    ///
    /// # Errors
    /// As [`RangeSensor::new`].
    pub fn with_params(
        range: R,
        noise: R,
        max_range: f64,
        dropout: R,
        width: f64,
    ) -> Result<Self, ParamError> {
        non_negative(NAME, "range", range.to_f64())?;
        valid_scale(NAME, "noise", noise.to_f64())?;
        positive(NAME, "max_range", max_range)?;
        positive(NAME, "width", width)?;
        probability(NAME, "dropout", dropout.to_f64())?;
        // Both positive and finite: the ratio is positive, +∞ at worst.
        let cells = (max_range / width).ceil();
        if cells > MAX_CATEGORIES as f64 {
            return Err(invalid(
                NAME,
                "width",
                format!(
                    "{max_range} / {width} gives {cells} cells, more than {MAX_CATEGORIES} \
                     (`dist::MAX_CATEGORIES`): use wider cells"
                ),
            ));
        }
        // An integer at most 2²⁰.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let max_cell = cells as usize;
        Ok(RangeSensor {
            range,
            noise,
            max_range,
            dropout,
            width,
            max_cell,
        })
    }

    /// The cell of the maximum reading, K = ⌈max_range / width⌉ (the support is `0..=K`).
    pub fn max_cell(&self) -> usize {
        self.max_cell
    }

    /// The true distance.
    pub fn range(&self) -> R {
        self.range
    }

    /// The lower edge of cell `k` (`k ≤ K`; cell K starts at the maximum range).
    fn edge(&self, k: usize) -> f64 {
        if k >= self.max_cell {
            self.max_range
        } else {
            #[allow(clippy::cast_precision_loss)] // k < 2²⁰: exact
            let e = k as f64 * self.width;
            e.min(self.max_range)
        }
    }
}

impl<R: Real> Distribution<R> for RangeSensor<R> {
    type Value = usize;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> usize {
        if rng.random::<f64>() < self.dropout.to_f64() {
            return self.max_cell;
        }
        let z: f64 = StandardNormal.sample(rng);
        let x = self.range.to_f64() + self.noise.to_f64() * z;
        if x >= self.max_range {
            return self.max_cell;
        }
        // x / width < max_cell ≤ 2²⁰ here (and 0 for x < 0).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let k = (x.max(0.0) / self.width).floor() as usize;
        k.min(self.max_cell - 1)
    }

    fn log_prob(&self, k: &usize) -> R {
        let k = *k;
        if k > self.max_cell {
            return R::neg_infinity();
        }
        let std = |e: f64| (R::from_f64(e) - self.range) / self.noise;
        let a = (k > 0).then(|| std(self.edge(k)));
        let b = (k < self.max_cell).then(|| std(self.edge(k + 1)));
        let hit = interval_mass(a, b) * (R::one() - self.dropout);
        let mass = if k == self.max_cell {
            hit + self.dropout
        } else {
            hit
        };
        if mass.to_f64() > 0.0 {
            mass.ln()
        } else {
            R::neg_infinity()
        }
    }

    fn support_size(&self) -> Option<usize> {
        Some(self.max_cell + 1)
    }

    fn support_point(&self, i: usize) -> Option<usize> {
        (i <= self.max_cell).then_some(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::normal_cdf;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn p(d: &RangeSensor, k: usize) -> f64 {
        Distribution::<f64>::log_prob(d, &k).exp()
    }

    #[test]
    fn cells_are_the_clipped_gaussian_plus_the_dropouts() {
        // 3.7 m range in 0.5 m cells: cells 0..=6 of 0.5 m, cell 7 is [3.5, 3.7), cell 8 max.
        let d = RangeSensor::new(3.2, 0.4, 3.7, 0.1, 0.5).unwrap();
        assert_eq!(d.max_cell(), 8);
        let phi = |x: f64| normal_cdf((x - 3.2) / 0.4);
        assert!((p(&d, 0) - 0.9 * phi(0.5)).abs() < 1e-15);
        assert!((p(&d, 6) - 0.9 * (phi(3.5) - phi(3.0))).abs() < 1e-15);
        assert!((p(&d, 7) - 0.9 * (phi(3.7) - phi(3.5))).abs() < 1e-15);
        assert!((p(&d, 8) - (0.9 * (1.0 - phi(3.7)) + 0.1)).abs() < 1e-15);
        let total: f64 = (0..=8).map(|k| p(&d, k)).sum();
        assert!((total - 1.0).abs() < 1e-14, "{total}");
        assert_eq!(p(&d, 9), 0.0);
    }

    #[test]
    fn draws_follow_the_cell_probabilities() {
        let d = RangeSensor::new(5.5, 1.0, 6.0, 0.2, 1.0).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let n = 100_000;
        let mut counts = vec![0usize; d.max_cell() + 1];
        for _ in 0..n {
            counts[Distribution::<f64>::sample(&d, &mut rng)] += 1;
        }
        for (k, c) in counts.iter().enumerate() {
            let q = p(&d, k);
            let se = (q * (1.0 - q) / n as f64).sqrt();
            assert!(
                (*c as f64 / n as f64 - q).abs() < 4.0 * se + 1e-12,
                "cell {k}"
            );
        }
    }

    #[test]
    fn a_target_past_the_maximum_mostly_reads_the_maximum() {
        let d = RangeSensor::new(10.0, 0.5, 4.0, 0.0, 1.0).unwrap();
        assert!(p(&d, d.max_cell()) > 1.0 - 1e-15);
        let lp: f64 = Distribution::<f64>::log_prob(&d, &3);
        // Φ((4 − 10) / 0.5) − Φ((3 − 10) / 0.5): tiny but not zero.
        assert!(lp.is_finite() && lp < -60.0, "{lp}");
    }

    #[test]
    fn bad_parameters_name_themselves() {
        let param = |r: Result<RangeSensor, ParamError>| r.unwrap_err().param;
        assert_eq!(param(RangeSensor::new(-1.0, 0.1, 4.0, 0.0, 0.5)), "range");
        assert_eq!(
            param(RangeSensor::new(f64::NAN, 0.1, 4.0, 0.0, 0.5)),
            "range"
        );
        assert_eq!(param(RangeSensor::new(1.0, 0.0, 4.0, 0.0, 0.5)), "noise");
        assert_eq!(
            param(RangeSensor::new(1.0, 0.1, 0.0, 0.0, 0.5)),
            "max_range"
        );
        assert_eq!(param(RangeSensor::new(1.0, 0.1, 4.0, 1.5, 0.5)), "dropout");
        assert_eq!(
            param(RangeSensor::new(1.0, 0.1, 4.0, f64::NAN, 0.5)),
            "dropout"
        );
        assert_eq!(param(RangeSensor::new(1.0, 0.1, 4.0, 0.0, 0.0)), "width");
        assert_eq!(param(RangeSensor::new(1.0, 0.1, 4.0, 0.0, 1e-9)), "width");
        // A certain dropout reads the maximum, always.
        let d = RangeSensor::new(1.0, 0.1, 4.0, 1.0, 0.5).unwrap();
        assert_eq!(p(&d, d.max_cell()), 1.0);
        assert_eq!(p(&d, 2), 0.0);
    }
}
