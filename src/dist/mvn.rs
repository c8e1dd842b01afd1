//! The multivariate normal distribution on `ℝᴺ`, for a fixed dimension `N`, generic over the
//! scalar type so that its mean and Cholesky factor can be learned.

use nalgebra::{SMatrix, SVector};
use rand_distr::{Distribution as _, StandardNormal};
use smallvec::SmallVec;

use super::validate::invalid;
use super::{Distribution, Support};
use crate::dist::ParamError;
use crate::error::Result;
use crate::real::Real;

const NAME: &str = "MultivariateNormal";
/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;
/// How far `cov[(i, j)]` and `cov[(j, i)]` may differ, relative to the largest entry.
const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// The multivariate normal distribution with mean `μ` and covariance `Σ = L Lᵀ`, over
/// `SVector<R, N>`.
///
/// It holds the lower-triangular Cholesky factor `L` (Pyro's `scale_tril`); sampling and
/// `log_prob` work on the stack, with no heap allocation. With a scalar type other than
/// `f64` (the learner's tape variable) its mean and `L` can be parameters of a model and be
/// fitted by gradient ([`MultivariateNormal::with_cholesky`]).
///
/// ```
/// use cardespot::dist::{Distribution, MultivariateNormal};
/// use nalgebra::{Matrix2, Vector2};
/// let d = MultivariateNormal::new(Vector2::zeros(), Matrix2::identity())?;
/// let lp = d.log_prob(&Vector2::zeros());
/// assert!((lp + (2.0 * std::f64::consts::PI).ln()).abs() < 1e-14);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultivariateNormal<const N: usize, R: Real = f64> {
    mean: SVector<R, N>,
    scale_tril: SMatrix<R, N, N>,
    /// ½ N ln(2π) + Σ ln Lᵢᵢ.
    log_norm: R,
}

/// Checks that every entry of `mean` is finite.
fn check_mean<R: Real, const N: usize>(mean: &SVector<R, N>) -> Result<(), ParamError> {
    match mean.iter().position(|x| !x.to_f64().is_finite()) {
        Some(i) => Err(invalid(
            NAME,
            "mean",
            format!("entry {i} must be finite, got {:?}", mean[i].to_f64()),
        )),
        None => Ok(()),
    }
}

impl<const N: usize> MultivariateNormal<N, f64> {
    /// The multivariate normal with the given mean and covariance matrix.
    ///
    /// The covariance must be symmetric (within 1e-12 relative to its largest entry) and
    /// positive definite; its lower triangle is factorised.
    ///
    /// ```
    /// use cardespot::dist::MultivariateNormal;
    /// use nalgebra::{Matrix2, Vector2};
    /// let cov = Matrix2::new(4.0, 1.0, 1.0, 2.0);
    /// let d = MultivariateNormal::new(Vector2::new(1.0, -1.0), cov)?;
    /// assert!((d.covariance() - cov).abs().max() < 1e-12);
    /// assert!(MultivariateNormal::new(Vector2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0)).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `mean` has a non-finite entry (`mean`), or the covariance has a
    /// non-finite entry, is not symmetric, or is not positive definite (`covariance`).
    pub fn new(mean: SVector<f64, N>, covariance: SMatrix<f64, N, N>) -> Result<Self, ParamError> {
        check_mean(&mean)?;
        let mut max_abs = 0.0f64;
        for i in 0..N {
            for j in 0..N {
                let c = covariance[(i, j)];
                if !c.is_finite() {
                    return Err(invalid(
                        NAME,
                        "covariance",
                        format!("entry ({i}, {j}) must be finite, got {c}"),
                    ));
                }
                max_abs = max_abs.max(c.abs());
            }
        }
        for i in 0..N {
            for j in 0..i {
                let (a, b) = (covariance[(i, j)], covariance[(j, i)]);
                if (a - b).abs() > SYMMETRY_TOLERANCE * max_abs {
                    return Err(invalid(
                        NAME,
                        "covariance",
                        format!(
                            "must be symmetric, but entry ({i}, {j}) = {a} and entry ({j}, {i}) = {b}"
                        ),
                    ));
                }
            }
        }
        let not_pd = || {
            invalid(
                NAME,
                "covariance",
                "must be positive definite, but its Cholesky factorisation failed",
            )
        };
        let l = nalgebra::Cholesky::new(covariance).ok_or_else(not_pd)?.l();
        if !(0..N).all(|i| l[(i, i)] > 0.0) || !l.iter().all(|x| x.is_finite()) {
            return Err(not_pd());
        }
        Ok(Self::from_checked(mean, l))
    }

    /// The multivariate normal with the given mean and lower-triangular Cholesky factor `L`
    /// of the covariance (`Σ = L Lᵀ`).
    ///
    /// ```
    /// use cardespot::dist::MultivariateNormal;
    /// use nalgebra::{Matrix2, Vector2};
    /// let l = Matrix2::new(2.0, 0.0, 0.5, 1.0);
    /// let d = MultivariateNormal::from_cholesky(Vector2::zeros(), l)?;
    /// assert_eq!(d.covariance(), Matrix2::new(4.0, 1.0, 1.0, 1.25));
    /// assert!(MultivariateNormal::from_cholesky(Vector2::zeros(), l.transpose()).is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As [`with_cholesky`](Self::with_cholesky).
    pub fn from_cholesky(mean: SVector<f64, N>, l: SMatrix<f64, N, N>) -> Result<Self, ParamError> {
        Self::with_cholesky(mean, l)
    }
}

impl<const N: usize, R: Real> MultivariateNormal<N, R> {
    /// The multivariate normal with a mean and a lower-triangular Cholesky factor `L` of any
    /// [`Real`] type (checked on their `f64` values): how a model generic over the scalar
    /// makes its mean and covariance learnable. Give `L`'s diagonal a positive support
    /// (`param!(1.0, Support::Positive)`) and its lower entries a real one.
    ///
    /// ```
    /// use cardespot::dist::{Distribution, MultivariateNormal};
    /// use nalgebra::{Matrix2, Vector2};
    /// let d = MultivariateNormal::<2, f64>::with_cholesky(Vector2::new(1.0, 0.0), Matrix2::identity())?;
    /// assert!((d.log_prob(&Vector2::new(1.0, 0.0)) + (2.0 * std::f64::consts::PI).ln()).abs() < 1e-14);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ParamError`] when `mean` has a non-finite entry (`mean`), or `l` has a nonzero entry above
    /// the diagonal, a non-finite entry, or a diagonal entry that is not positive (`scale_tril`).
    pub fn with_cholesky(mean: SVector<R, N>, l: SMatrix<R, N, N>) -> Result<Self, ParamError> {
        check_mean(&mean)?;
        for i in 0..N {
            for j in 0..N {
                let x = l[(i, j)].to_f64();
                let reason = if !x.is_finite() {
                    format!("entry ({i}, {j}) must be finite, got {x}")
                } else if j > i && x != 0.0 {
                    format!(
                        "must be lower triangular, but entry ({i}, {j}) above the diagonal is {x}"
                    )
                } else if i == j && x <= 0.0 {
                    format!("diagonal entry ({i}, {i}) must be positive, got {x}")
                } else {
                    continue;
                };
                return Err(invalid(NAME, "scale_tril", reason));
            }
        }
        Ok(Self::from_checked(mean, l))
    }

    fn from_checked(mean: SVector<R, N>, scale_tril: SMatrix<R, N, N>) -> Self {
        let mut log_norm = R::from_f64(0.5 * N as f64 * LN_2PI);
        for i in 0..N {
            log_norm += scale_tril[(i, i)].ln();
        }
        MultivariateNormal {
            mean,
            scale_tril,
            log_norm,
        }
    }

    /// The mean `μ`.
    pub fn mean(&self) -> &SVector<R, N> {
        &self.mean
    }

    /// The lower-triangular Cholesky factor `L` of the covariance.
    pub fn scale_tril(&self) -> &SMatrix<R, N, N> {
        &self.scale_tril
    }

    /// The covariance `Σ = L Lᵀ`.
    pub fn covariance(&self) -> SMatrix<R, N, N> {
        let l = &self.scale_tril;
        SMatrix::from_fn(|i, j| {
            let mut s = R::zero();
            for k in 0..=i.min(j) {
                s += l[(i, k)] * l[(j, k)];
            }
            s
        })
    }
}

impl<const N: usize, R: Real> Distribution<R> for MultivariateNormal<N, R> {
    type Value = SVector<R, N>;

    fn name(&self) -> &'static str {
        NAME
    }

    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> SVector<R, N> {
        let z: [f64; N] = std::array::from_fn(|_| StandardNormal.sample(&mut *rng));
        SVector::from_fn(|i, _| {
            let mut x = self.mean[i];
            for (k, zk) in z.iter().enumerate().take(i + 1) {
                x += self.scale_tril[(i, k)] * *zk;
            }
            x
        })
    }

    fn log_prob(&self, value: &SVector<R, N>) -> R {
        if !value.iter().all(|x| x.to_f64().is_finite()) {
            return R::neg_infinity();
        }
        // Forward substitution: y = L⁻¹ (x − μ), and q = |y|².
        let mut y: [R; N] = [R::zero(); N];
        let mut q = R::zero();
        for i in 0..N {
            let mut s = value[i] - self.mean[i];
            for (j, yj) in y.iter().enumerate().take(i) {
                s -= self.scale_tril[(i, j)] * *yj;
            }
            y[i] = s / self.scale_tril[(i, i)];
            q += y[i] * y[i];
        }
        if q.to_f64().is_nan() {
            return R::neg_infinity();
        }
        -(q * 0.5) - self.log_norm
    }

    fn support(&self) -> Option<Support> {
        Some(Support::Vector(N))
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<SVector<R, N>> {
        (flat.len() == N).then(|| SVector::from_fn(|i, _| flat[i]))
    }

    fn init_flat(&self) -> Option<SmallVec<[f64; 8]>> {
        Some(self.mean.iter().map(|m| m.to_f64()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;
    use std::f64::consts::PI;

    fn cov2() -> Matrix2<f64> {
        Matrix2::new(2.0, 0.6, 0.6, 1.0)
    }

    #[test]
    fn log_prob_matches_explicit_2d_formula() {
        let mu = Vector2::new(1.0, -1.0);
        let d = MultivariateNormal::new(mu, cov2()).unwrap();
        let (s11, s12, s22) = (2.0, 0.6, 1.0);
        let det = s11 * s22 - s12 * s12;
        for x in [
            Vector2::new(0.5, 0.3),
            Vector2::new(1.0, -1.0),
            Vector2::new(-3.0, 4.0),
        ] {
            let (d1, d2) = (x[0] - mu[0], x[1] - mu[1]);
            let quad = (s22 * d1 * d1 - 2.0 * s12 * d1 * d2 + s11 * d2 * d2) / det;
            let want = -(2.0 * PI).ln() - 0.5 * det.ln() - 0.5 * quad;
            assert!((d.log_prob(&x) - want).abs() < 1e-12, "{x:?}");
        }
        assert_eq!(d.name(), "MultivariateNormal");
        assert_eq!(d.support_size(), None);
    }

    #[test]
    fn diagonal_3d_is_a_product_of_normals() {
        let mu = Vector3::new(0.0, 1.0, -2.0);
        let sd = [1.0, 0.5, 3.0];
        let cov = Matrix3::from_diagonal(&Vector3::new(1.0, 0.25, 9.0));
        let d = MultivariateNormal::new(mu, cov).unwrap();
        let x = Vector3::new(0.3, 0.2, 1.0);
        let want: f64 = (0..3)
            .map(|i| {
                let z = (x[i] - mu[i]) / sd[i];
                -0.5 * z * z - sd[i].ln() - 0.5 * (2.0 * PI).ln()
            })
            .sum();
        assert!((d.log_prob(&x) - want).abs() < 1e-12);
    }

    #[test]
    fn from_cholesky_agrees_with_new() {
        let mu = Vector2::new(0.5, 2.0);
        let a = MultivariateNormal::new(mu, cov2()).unwrap();
        let b = MultivariateNormal::from_cholesky(mu, *a.scale_tril()).unwrap();
        let x = Vector2::new(-0.4, 1.7);
        assert!((a.log_prob(&x) - b.log_prob(&x)).abs() < 1e-14);
        assert!((b.covariance() - cov2()).abs().max() < 1e-12);
        assert_eq!(b.mean(), &mu);
        // L is lower triangular with L Lᵀ = Σ.
        assert_eq!(a.scale_tril()[(0, 1)], 0.0);
    }

    #[test]
    fn non_finite_values_are_impossible() {
        let d = MultivariateNormal::new(Vector2::zeros(), cov2()).unwrap();
        for x in [
            Vector2::new(f64::INFINITY, f64::INFINITY),
            Vector2::new(f64::NAN, 0.0),
            Vector2::new(0.0, f64::NEG_INFINITY),
        ] {
            assert_eq!(d.log_prob(&x), f64::NEG_INFINITY, "{x:?}");
        }
    }

    #[test]
    fn sample_mean_and_covariance() {
        let mu = Vector2::new(1.0, -1.0);
        let cov = cov2();
        let d = MultivariateNormal::new(mu, cov).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
        let n = 20_000;
        let xs: Vec<Vector2<f64>> = (0..n)
            .map(|_| Distribution::<f64>::sample(&d, &mut rng))
            .collect();
        let mean = xs.iter().sum::<Vector2<f64>>() / n as f64;
        for i in 0..2 {
            let se = (cov[(i, i)] / n as f64).sqrt();
            assert!((mean[i] - mu[i]).abs() <= 4.0 * se, "{mean:?}");
        }
        let c01 = xs
            .iter()
            .map(|x| (x[0] - mean[0]) * (x[1] - mean[1]))
            .sum::<f64>()
            / (n - 1) as f64;
        // Var of the product of centred jointly normal variables is σ₁₁σ₂₂ + σ₁₂².
        let se = ((cov[(0, 0)] * cov[(1, 1)] + cov[(0, 1)].powi(2)) / n as f64).sqrt();
        assert!((c01 - cov[(0, 1)]).abs() <= 4.0 * se, "{c01}");
    }

    #[test]
    fn constructor_errors() {
        let z = Vector2::zeros();
        let e = MultivariateNormal::new(Vector2::new(0.0, f64::NAN), cov2())
            .unwrap_err()
            .to_string();
        assert!(e.contains("`mean`") && e.contains("entry 1"), "{e}");
        let e = MultivariateNormal::from_cholesky(
            Vector2::new(f64::INFINITY, 0.0),
            Matrix2::identity(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`mean`"), "{e}");
        let e = MultivariateNormal::new(z, Matrix2::new(1.0, f64::NAN, f64::NAN, 1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`covariance`") && e.contains("finite"), "{e}");
        let e = MultivariateNormal::new(z, Matrix2::new(2.0, 0.5, 0.4, 1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`covariance`") && e.contains("symmetric"), "{e}");
        // Asymmetry below the relative tolerance is accepted.
        assert!(MultivariateNormal::new(z, Matrix2::new(2.0, 0.5, 0.5 + 1e-14, 1.0)).is_ok());
        for bad in [
            Matrix2::new(1.0, 2.0, 2.0, 1.0),
            Matrix2::new(1.0, 1.0, 1.0, 1.0),
            Matrix2::new(-1.0, 0.0, 0.0, 1.0),
            Matrix2::zeros(),
        ] {
            let e = MultivariateNormal::new(z, bad).unwrap_err().to_string();
            assert!(
                e.contains("`covariance`") && e.contains("positive definite"),
                "{e}"
            );
        }
        let e = MultivariateNormal::from_cholesky(z, Matrix2::new(1.0, 0.5, 0.0, 1.0))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`scale_tril`") && e.contains("lower triangular"),
            "{e}"
        );
        for diag in [0.0, -1.0] {
            let e = MultivariateNormal::from_cholesky(z, Matrix2::new(1.0, 0.0, 0.5, diag))
                .unwrap_err()
                .to_string();
            assert!(e.contains("`scale_tril`") && e.contains("positive"), "{e}");
        }
        let e = MultivariateNormal::from_cholesky(z, Matrix2::new(1.0, 0.0, f64::NAN, 1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`scale_tril`") && e.contains("finite"), "{e}");
    }
}
