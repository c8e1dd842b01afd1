//! Distributions: sampling, `log_prob`, finite support where there is one, validated parameters.
//!
//! Every distribution is generic over the scalar type [`Real`] of its parameters and its
//! `log_prob` (default `f64`), so the same model body serves sampling, inference and learning.
//! Constructors validate their parameters and return a [`ParamError`] naming the parameter at
//! fault (it converts into [`Error::InvalidParameter`](crate::Error::InvalidParameter)).
//!
//! | distribution | value | support |
//! |---|---|---|
//! | [`Categorical`] | `usize` or a `#[derive(Category)]` enum | finite |
//! | [`Bernoulli`] | `bool` | finite |
//! | [`UniformInt`] | `usize` in `0..n` | finite |
//! | [`Delta`] | any [`SiteValue`] | one point |
//! | [`RoundedNormal`] | `i64`: the cell a normal reading falls in | countable; finite when clamped |
//! | [`RangeSensor`] | `usize`: the cell of a range reading with a maximum and dropouts | finite |
//! | [`Normal`], [`Uniform`], [`Beta`], [`Gamma`] | a real | continuous |
//! | [`Dirichlet`] | [`Simplex`] | continuous |
//! | [`MultivariateNormal`] | `SVector<R, N>` | continuous |
//! | [`Param`] | a real (`param!`: a parameter without a prior) | its current value |
//!
//! [`try_array`] builds a table of them (one per parent value) from a fallible constructor.
//!
//! Each also implements `rand::distr::Distribution` (with the crate's own draw), so
//! `rng.sample(&Normal::new(0.0, 1.0)?)` and `sample_iter` work as with `rand_distr`. The
//! crate's [`Distribution`] trait is not in the prelude, so it does not shadow `rand`'s; import
//! it (`use cardespot::dist::Distribution`) to call `log_prob` or `sample` on a distribution
//! outside a model. [`MultivariateNormal`] and the vector site values need the `nalgebra`
//! feature (on by default).

use smallvec::SmallVec;

use crate::real::Real;
use crate::value::SiteValue;

mod bernoulli;
mod beta;
mod categorical;
mod delta;
mod dirichlet;
mod error;
mod gamma;
#[cfg(feature = "nalgebra")]
mod mvn;
mod normal;
mod param;
mod rand_interop;
mod range_sensor;
mod rounded_normal;
mod table;
mod uniform;
mod uniform_int;
mod validate;
pub use validate::{MAX_CATEGORIES, MAX_SHAPE};

pub use bernoulli::Bernoulli;
pub use beta::Beta;
pub use categorical::Categorical;
pub use delta::Delta;
pub use dirichlet::{Dirichlet, Simplex};
pub use error::ParamError;
pub use gamma::Gamma;
#[cfg(feature = "nalgebra")]
pub use mvn::MultivariateNormal;
pub use normal::Normal;
pub use param::Param;
pub use range_sensor::RangeSensor;
pub use rounded_normal::RoundedNormal;
pub use table::try_array;
pub use uniform::Uniform;
pub use uniform_int::UniformInt;

/// A probability distribution over values of type [`Distribution::Value`].
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not a distribution",
    label = "a site needs a distribution here",
    note = "constructors such as `Normal::new(0.0, 1.0)` return a `Result`: add `?` after the \
            constructor, `sample!(Normal::new(0.0, 1.0)?)` (`?` works in every `#[model]`)"
)]
pub trait Distribution<R: Real = f64> {
    /// The type of a sampled value.
    type Value: SiteValue;

    /// The distribution's name, for error messages (`"Categorical"`).
    fn name(&self) -> &'static str;

    /// Draw one value.
    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> Self::Value;

    /// The log density (or log mass) at `value`; `-inf` outside the support.
    fn log_prob(&self, value: &Self::Value) -> R;

    /// The number of points in the support, when it is finite.
    fn support_size(&self) -> Option<usize> {
        None
    }

    /// The `i`-th support point (`0 <= i < support_size()`), when the support is finite.
    fn support_point(&self, i: usize) -> Option<Self::Value> {
        let _ = i;
        None
    }

    /// For a continuous distribution a learner can fit as a point estimate: the shape of its
    /// support, which picks the bijection from an unconstrained space. `None` otherwise.
    fn support(&self) -> Option<Support> {
        None
    }

    /// A value from its flat real coordinates (a vector's entries, or one number).
    fn value_from_flat(&self, flat: &[R]) -> Option<Self::Value> {
        let _ = flat;
        None
    }

    /// A central point of the support (the mean where it exists), as flat coordinates: where a
    /// learner starts.
    fn init_flat(&self) -> Option<SmallVec<[f64; 8]>> {
        None
    }
}

/// The support of a learnable continuous distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Support {
    /// All of ℝ.
    Real,
    /// (0, ∞).
    Positive,
    /// (low, high).
    Interval {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// The probability simplex of dimension `k` (k coordinates summing to 1).
    Simplex(usize),
    /// All of ℝᵏ: a vector of `k` unconstrained coordinates.
    Vector(usize),
}

impl<R: Real, D: Distribution<R> + ?Sized> Distribution<R> for &D {
    type Value = D::Value;
    #[inline]
    fn name(&self) -> &'static str {
        (**self).name()
    }
    #[inline]
    fn sample<G: rand::Rng + ?Sized>(&self, rng: &mut G) -> Self::Value {
        (**self).sample(rng)
    }
    #[inline]
    fn log_prob(&self, value: &Self::Value) -> R {
        (**self).log_prob(value)
    }
    #[inline]
    fn support_size(&self) -> Option<usize> {
        (**self).support_size()
    }
    #[inline]
    fn support_point(&self, i: usize) -> Option<Self::Value> {
        (**self).support_point(i)
    }
    #[inline]
    fn support(&self) -> Option<Support> {
        (**self).support()
    }
    #[inline]
    fn value_from_flat(&self, flat: &[R]) -> Option<Self::Value> {
        (**self).value_from_flat(flat)
    }
    #[inline]
    fn init_flat(&self) -> Option<SmallVec<[f64; 8]>> {
        (**self).init_flat()
    }
}
