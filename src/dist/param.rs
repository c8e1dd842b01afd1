//! [`Param`]: a learnable parameter without a prior (`param!`).

use smallvec::SmallVec;

use crate::dist::ParamError;
use crate::dist::{Distribution, Support};
use crate::error::Result;
use crate::real::Real;

/// A parameter site with no prior (an improper flat density, log-prob 0): the MAP learner
/// optimises it like any continuous site; every other runner sees a point mass at its current
/// value (the initial value, or the fitted one plugged in with `WithParams`).
///
/// Written in a model as `param!(init)` (real), or `param!(init, Support::Positive)` /
/// `param!(init, Support::Interval { low, high })` for a constrained one.
///
/// ```
/// use cardespot::dist::{Distribution, Param, Support};
/// let p = Param::<f64>::new(0.5, Support::Positive).unwrap();
/// assert_eq!(p.log_prob(&2.0), 0.0);
/// assert_eq!(p.support_point(0), Some(0.5));
/// assert!(Param::<f64>::new(-1.0, Support::Positive).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param<R: Real = f64> {
    init: R,
    support: Support,
}

impl<R: Real> Param<R> {
    /// A parameter starting at `init`, constrained to `support` (real, positive or an interval).
    ///
    /// # Errors
    /// [`ParamError`] when `init` is not finite, lies outside the support, or the support is a
    /// simplex (use a Dirichlet-prior site for a probability vector).
    pub fn new(init: f64, support: Support) -> Result<Self, ParamError> {
        let bad = |reason: String| ParamError {
            dist: "Param",
            param: "init".into(),
            reason,
        };
        if !init.is_finite() {
            return Err(bad(format!("must be finite, got {init}")));
        }
        match support {
            Support::Real => {}
            Support::Positive if init > 0.0 => {}
            Support::Interval { low, high } if low < init && init < high => {}
            Support::Simplex(_) => {
                return Err(bad(
                    "a simplex parameter needs a Dirichlet prior: param!(prior = Dirichlet::symmetric(k, 1.0)?)"
                        .into(),
                ));
            }
            Support::Vector(_) => {
                return Err(bad(
                    "a vector parameter is one `param!` per coordinate, or a \
                     MultivariateNormal-prior site"
                        .into(),
                ));
            }
            other => return Err(bad(format!("{init} lies outside the support {other:?}"))),
        }
        Ok(Param {
            init: R::from_f64(init),
            support,
        })
    }

    /// A real parameter starting at `init`.
    ///
    /// # Errors
    /// As [`Param::new`].
    pub fn real(init: f64) -> Result<Self, ParamError> {
        Self::new(init, Support::Real)
    }
}

impl<R: Real> Distribution<R> for Param<R> {
    type Value = R;

    fn name(&self) -> &'static str {
        "Param"
    }

    fn sample<G: rand::Rng + ?Sized>(&self, _rng: &mut G) -> R {
        self.init
    }

    fn log_prob(&self, value: &R) -> R {
        let x = value.to_f64();
        let inside = match self.support {
            Support::Real => x.is_finite(),
            Support::Positive => x > 0.0 && x.is_finite(),
            Support::Interval { low, high } => low < x && x < high,
            Support::Simplex(_) | Support::Vector(_) => false,
        };
        if inside { R::zero() } else { R::neg_infinity() }
    }

    fn support_size(&self) -> Option<usize> {
        Some(1)
    }

    fn support_point(&self, i: usize) -> Option<R> {
        (i == 0).then_some(self.init)
    }

    fn support(&self) -> Option<Support> {
        Some(self.support)
    }

    fn value_from_flat(&self, flat: &[R]) -> Option<R> {
        (flat.len() == 1).then(|| flat[0])
    }

    fn init_flat(&self) -> Option<SmallVec<[f64; 8]>> {
        Some(smallvec::smallvec![self.init.to_f64()])
    }
}
