//! The statistics of returns: a histogram, the mean with its standard error, and the paired
//! difference of two evaluations over the same episode seeds.

use std::fmt;

/// A histogram of returns over equal-width bins.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Histogram {
    /// The lower edge of the first bin.
    pub lo: f64,
    /// The upper edge of the last bin.
    pub hi: f64,
    /// Counts per bin.
    pub counts: Vec<usize>,
}

impl Histogram {
    /// Bins `values` into `bins` equal bins spanning their range (`bins` is taken into 1 to
    /// [`MAX_HISTOGRAM_BINS`](crate::pomdp::MAX_HISTOGRAM_BINS)).
    pub fn new(values: &[f64], bins: usize) -> Self {
        let bins = bins.clamp(1, crate::pomdp::MAX_HISTOGRAM_BINS);
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut counts = vec![0; bins];
        if values.is_empty() {
            return Self {
                lo: 0.0,
                hi: 0.0,
                counts,
            };
        }
        let width = (hi - lo) / bins as f64;
        // (v − lo) / width is finite and in [0, bins] (lo and hi are the finite extremes), so
        // the float-to-integer cast neither wraps nor loses a sign.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        for &v in values {
            let k = if width > 0.0 {
                (((v - lo) / width) as usize).min(bins - 1)
            } else {
                0
            };
            counts[k] += 1;
        }
        Self { lo, hi, counts }
    }
}

impl fmt::Display for Histogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.counts.len();
        let width = (self.hi - self.lo) / n as f64;
        let max = self.counts.iter().copied().max().unwrap_or(0).max(1);
        for (k, &c) in self.counts.iter().enumerate() {
            let a = self.lo + width * k as f64;
            let bar = "#".repeat((c * 40).div_ceil(max));
            writeln!(f, "[{:>9.2}, {:>9.2}) {:>5} {}", a, a + width, c, bar)?;
        }
        Ok(())
    }
}

/// The mean of paired differences of two evaluations over the same episode seeds (common
/// random numbers), with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PairedDifference {
    /// Episodes paired.
    pub pairs: usize,
    /// Mean of (this − other).
    pub mean: f64,
    /// Its standard error (sample std of the differences / √n).
    pub std_error: f64,
}

impl PairedDifference {
    /// The 95% confidence interval of the mean difference (normal approximation).
    pub fn ci95(&self) -> (f64, f64) {
        (
            self.mean - 1.96 * self.std_error,
            self.mean + 1.96 * self.std_error,
        )
    }
}

/// The mean and its standard error, of at least two values (the evaluations check the count).
pub(crate) fn mean_and_se(xs: &[f64]) -> (f64, f64) {
    debug_assert!(xs.len() >= 2, "a standard error needs two values");
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n.max(1.0);
    if xs.len() < 2 {
        return (mean, f64::INFINITY);
    }
    let var = xs.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}
