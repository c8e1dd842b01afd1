//! The distributions as `rand` distributions, for code that draws with `rand`'s own calls:
//! `rng.sample(&Normal::new(0.0, 1.0)?)` or `dist.sample_iter(rng)` draws exactly what a site
//! of that distribution draws from the same generator.
//!
//! ```
//! use cardespot::dist::{Categorical, Normal};
//! use cardespot::rand::RngExt;
//! use cardespot::rng::stream;
//!
//! let mut rng = stream(7, 0, 0);
//! let x: f64 = rng.sample(Normal::new(1.0, 0.5)?);
//! let k: usize = rng.sample(Categorical::new(&[0.25, 0.75])?);
//! assert!(x.is_finite() && k < 2);
//! // The same draws as the crate's own `Distribution::sample`, from the same stream.
//! use cardespot::dist::Distribution;
//! let again = Normal::new(1.0, 0.5)?.sample(&mut stream(7, 0, 0));
//! assert_eq!(x.to_bits(), again.to_bits());
//! # Ok::<(), cardespot::dist::ParamError>(())
//! ```

use crate::dist::{
    Bernoulli, Beta, Categorical, Delta, Dirichlet, Distribution, Gamma, Normal, Param,
    RangeSensor, RoundedNormal, Simplex, Uniform, UniformInt,
};
use crate::value::{Category, SiteValue};

/// `rand::distr::Distribution` for each `(generics) type => value`, by the crate's own draw.
macro_rules! rand_distribution {
    ($([$($g:tt)*] $ty:ty => $value:ty),* $(,)?) => {$(
        impl<$($g)*> rand::distr::Distribution<$value> for $ty {
            #[inline]
            fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> $value {
                <Self as Distribution<f64>>::sample(self, rng)
            }
        }
    )*};
}

rand_distribution! {
    [] Bernoulli<f64> => bool,
    [] Beta<f64> => f64,
    [T: Category] Categorical<T, f64> => T,
    [T: SiteValue + PartialEq] Delta<T> => T,
    [] Dirichlet<f64> => Simplex<f64>,
    [] Gamma<f64> => f64,
    [] Normal<f64> => f64,
    [] Param<f64> => f64,
    [] RangeSensor<f64> => usize,
    [] RoundedNormal<f64> => i64,
    [] Uniform<f64> => f64,
    [] UniformInt => usize,
}

#[cfg(feature = "nalgebra")]
rand_distribution! {
    [const N: usize] crate::dist::MultivariateNormal<N, f64> => nalgebra::SVector<f64, N>,
}
