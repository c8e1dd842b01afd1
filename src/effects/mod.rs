//! The effect system: site addresses, the [`Handler`] trait, the message a site sends, the
//! effects (condition, intervene, replay, trace, block, scale, seed) as model combinators, the
//! base runners (sampler, enumerator) and the [`Trace`]. The effects' own types and their
//! handlers, for authors of effects, are in [`handlers`]; the twin worlds of counterfactuals
//! are built by one crate-private function (`twin`) that `infer` and `causal` share.
//!
//! # Semantics (as in Pyro)
//!
//! A model's sites send a [`Msg`] through the stack of handlers, innermost (closest to the
//! model) first; the base runner at the end draws a value if none is set and scores it.
//!
//! - **condition**: the site takes the given value, marked as evidence; its `log_prob` enters
//!   the weight.
//! - **intervene** (`do`): the model receives the given value; the site is cut from its parents
//!   and adds nothing. A `condition` on the same site (inside or outside) still scores the
//!   site's *factual* value, as `pyro.condition` composed with `pyro.do` does.
//! - **replay**: latent sites take the values of a recorded trace.
//! - **block**: chosen sites are hidden from the handlers outside.
//! - **scale**: log-probs are multiplied by a factor.
//! - **seed**: latent values are drawn from a fixed seed.
//!
//! Handlers are strict: naming a site the model does not have, or never visits during a query,
//! and giving a value of the wrong type, are errors.
//!
//! ```
//! use cardespot::prelude::*;
//!
//! #[model]
//! fn confounded() -> bool {
//!     let u = sample!(Bernoulli::new(0.3)?);
//!     let a = sample!(Bernoulli::new(if u { 0.9 } else { 0.2 })?);
//!     let y = sample!(Bernoulli::new(match (u, a) {
//!         (true, true) => 0.9,
//!         (true, false) => 0.6,
//!         (false, true) => 0.5,
//!         (false, false) => 0.1,
//!     })?);
//!     y
//! }
//!
//! let seeing = confounded().condition(values! { a => true }).enumerate()?;
//! let doing = confounded().intervene(values! { a => true }).enumerate()?;
//! // P(y | a) mixes in the confounder's back-door path; P(y | do(a)) does not.
//! let p_see = seeing.probability(|y| *y);
//! let p_do = doing.probability(|y| *y);
//! assert!((p_do - (0.3 * 0.9 + 0.7 * 0.5)).abs() < 1e-12);
//! assert!((p_see - (0.3 * 0.9 * 0.9 + 0.7 * 0.2 * 0.5) / (0.3 * 0.9 + 0.7 * 0.2)).abs() < 1e-12);
//! # Ok::<(), cardespot::Error>(())
//! ```

pub(crate) mod addr;
mod assignment;
pub(crate) mod assignment_effect;
pub(crate) mod base;
mod block;
mod condition;
mod effect;
mod handler;
pub mod handlers;
mod intervene;
mod message;
pub(crate) mod model;
mod replay;
mod scale;
mod seed;
mod trace;
pub(crate) mod twin;
pub(crate) mod visits;

pub use addr::{Addr, AddrError, AddrKey, Graph, Index, SiteInfo, SiteKind};
pub use assignment::Assignment;
pub use base::{DEFAULT_MAX_SITES, Enumerator, Sampler};
pub use block::{Blocked, Hide};
pub use condition::Conditioned;
pub use effect::{Effect, With};
pub use handler::Handler;
pub use intervene::Intervened;
pub use message::{Msg, ValueSource};
pub use model::{Model, ModelInfo};
pub use replay::Replayed;
pub use scale::Scaled;
pub use seed::Seeded;
pub use trace::{EntryKind, Trace, TraceEntry};
pub use visits::{VisitLog, Visits};

/// The combinators that wrap a model in a handler; each returns a new model.
pub trait ModelExt: ModelInfo + Sized {
    /// Conditions the named sites on the given values (see [`Conditioned`]).
    fn condition(self, data: Assignment) -> Conditioned<Self> {
        Conditioned::new(self, data)
    }

    /// Intervenes on the named sites: `do(site = value)` (see [`Intervened`]).
    fn intervene(self, data: Assignment) -> Intervened<Self> {
        Intervened::new(self, data)
    }

    /// Replays the latent values of `trace` (see [`Replayed`]).
    fn replay(self, trace: Trace) -> Replayed<Self> {
        Replayed::new(self, trace)
    }

    /// Hides the named sites from handlers outside (see [`Blocked`]).
    fn block(self, sites: &[&str]) -> Blocked<Self> {
        Blocked::new(
            self,
            Hide::Only(sites.iter().map(std::string::ToString::to_string).collect()),
        )
    }

    /// Hides sites chosen by a [`Hide`] rule.
    fn block_with(self, hide: Hide) -> Blocked<Self> {
        Blocked::new(self, hide)
    }

    /// Multiplies every site's log-prob by `factor` (see [`Scaled`]).
    fn scale(self, factor: f64) -> Scaled<Self> {
        Scaled::new(self, factor)
    }

    /// Draws the latent sites from a fixed seed at every run (see [`Seeded`]).
    fn seed(self, seed: u64) -> Seeded<Self> {
        Seeded::new(self, seed)
    }

    /// Runs the model under an effect of its own (see [`Effect`]).
    fn with<E: Effect>(self, effect: E) -> With<Self, E> {
        With::wrap(self, effect)
    }
}

impl<M: ModelInfo + Sized> ModelExt for M {}
