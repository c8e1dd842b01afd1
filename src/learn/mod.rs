//! Learning: reverse-mode gradients ([`tape`]), support bijections ([`transform`]), Adam, data
//! sets, the MAP learner and fitted parameter sets.
//!
//! A model written generic over its scalar (`#[model] fn m<R: Real>(..)`) runs with `f64` for
//! sampling and inference and with the tape's [`Var`](tape::Var) for learning: the same code, no
//! hand-written gradients.
//!
//! ```
//! use cardespot::prelude::*;
//! use cardespot::learn::{fit_map, Dataset, MapConfig};
//! use cardespot::learn::tape::Var;
//!
//! /// A coin with a Beta(2, 2) prior on its bias.
//! #[model]
//! fn coin<R: Real>() -> bool {
//!     let p = param!(prior = Beta::with_params(R::from_f64(2.0), R::from_f64(2.0))?);
//!     let flip = sample!(Bernoulli::with_prob(p)?);
//!     flip
//! }
//!
//! let mut data = Dataset::new(&["flip"])?;
//! for i in 0..10 {
//!     data.push_values([i < 7])?;
//! }
//! let fit = fit_map(&coin::<Var>(), &data.group(), &MapConfig::default().steps(3000))?;
//! // MAP of Beta(2,2) with 7 heads of 10: (7 + 1) / (10 + 2).
//! let p = fit.params.get("p").unwrap()[0];
//! assert!((p - 8.0 / 12.0).abs() < 1e-3, "{p}");
//! # Ok::<(), cardespot::Error>(())
//! ```

mod adam;
mod data;
pub mod episodes;
mod map;
mod objective;
mod params;
pub mod tape;
pub mod transform;

pub use adam::{Adam, AdamConfig};
pub use data::{Dataset, Grouped};
pub use map::{Fit, MAX_BATCH, MAX_STEPS, MapConfig, fit_map, fit_map_with_progress};
pub use params::{FittedParam, ParamValues, Params, SupportKind, WithParams};
