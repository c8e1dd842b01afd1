//! # cardespot
//!
//! A probabilistic programming language embedded in Rust for **structural causal models** and
//! **causally-informed online POMDP planning** (CAR-DESPOT, Cannizzaro & Kunze).
//!
//! ## A two-minute tour
//!
//! **1. A model is a Rust function** under `#[model]` with named random sites. Ask it what you
//! would *see* (`condition`) or what happens if you *act* (`intervene`, Pearl's `do`), exactly
//! (`enumerate`) or by importance sampling (`importance`):
//!
//! ```
//! use cardespot::prelude::*;
//!
//! /// Rain makes the sprinkler less likely; both wet the grass. The model returns the rain.
//! #[model]
//! fn garden() -> bool {
//!     let rain = sample!(Bernoulli::new(0.2)?);
//!     let sprinkler = sample!(Bernoulli::new(if rain { 0.01 } else { 0.4 })?);
//!     let wet = sample!(Bernoulli::new(match (rain, sprinkler) {
//!         (true, true) => 0.99, (true, false) => 0.8, (false, true) => 0.9, _ => 0.0,
//!     })?);
//!     rain
//! }
//!
//! // Seeing the sprinkler on is evidence against rain; turning it on is not.
//! let seen = garden().condition(values! { sprinkler => true }).enumerate()?;
//! let done = garden().intervene(values! { sprinkler => true }).enumerate()?;
//! assert!((done.probability(|rain| *rain) - 0.2).abs() < 1e-12);
//! assert!((seen.probability(|rain| *rain) - 0.2 * 0.01 / (0.2 * 0.01 + 0.8 * 0.4)).abs() < 1e-12);
//! // Wet grass makes rain more likely: an estimate within 4 standard errors of the exact one.
//! let wet = garden().condition(values! { wet => true }).importance(20_000, 7)?;
//! let p = wet.probability(|rain| *rain);
//! let exact = 0.2 * 0.8019 / (0.2 * 0.8019 + 0.8 * 0.36);
//! assert!((p.mean - exact).abs() < 4.0 * p.std_error);
//! # Ok::<(), cardespot::Error>(())
//! ```
//!
//! **2. A causal POMDP is a one-step SCM** with an action site, an observation and a reward
//! ([`causal::CausalProblem`]). Read it interventionally (CAR-DESPOT's model) or
//! observationally (OAR-DESPOT's), tabulated or sampled, and plan in the true world:
//!
//! ```
//! use cardespot::causal::{CausalProblem, CausalStep};
//! use cardespot::planner::{Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy};
//! use cardespot::pomdp::{evaluate_in, EvalConfig, ExactUpdater, SimConfig};
//! use cardespot::prelude::*;
//!
//! #[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
//! enum Act { Stay, Go }
//!
//! /// A hidden coin u makes the robot's reflex go, and makes going fail.
//! #[model]
//! fn step(s: bool) -> bool {
//!     let u = sample!(Bernoulli::new(0.3)?);
//!     let a = sample!(Categorical::<Act>::new(if u { &[0.1, 0.9] } else { &[0.8, 0.2] })?);
//!     let moved = sample!(Bernoulli::new(match (a, u) {
//!         (Act::Go, false) => 0.9, (Act::Go, true) => 0.2, (Act::Stay, _) => 0.0,
//!     })?);
//!     s || moved
//! }
//!
//! let problem = CausalProblem::new(|s: &bool| step(*s))
//!     .action::<Act>("a")
//!     .observe(|_s, _a, next: &bool| *next)
//!     .reward(|_s, a, next: &bool| if *next { 10.0 } else { 0.0 } - if a == Act::Go { 1.0 } else { 0.0 })
//!     .terminal(|next: &bool| *next)
//!     .initial_belief([(false, 1.0)])
//!     .discount(0.9);
//! let world = problem.interventional().tabulate([false])?;  // what acting really does
//! let car = problem.interventional().tabulate([false])?;    // CAR-DESPOT's model
//! let planner = || {
//!     let cfg = DespotConfig::default().budget(Budget::Trials(50)).depth(10);
//!     Despot::new(cfg, DefaultPolicyLowerBound::new(RandomPolicy), MdpUpperBound::new(&car).unwrap()).unwrap()
//! };
//! let cfg = EvalConfig::default().episodes(50).sim(SimConfig::default().max_steps(10));
//! let eval = evaluate_in(&world, &car, planner, ExactUpdater::new, &cfg)?;
//! assert_eq!(eval.terminated, 50); // CAR-DESPOT goes, and gets there
//! # Ok::<(), cardespot::Error>(())
//! ```
//!
//! **3. Any planner behind one trait.** [`planner::Despot`], [`planner::Pomcp`] and
//! [`planner::Pomcpow`] implement [`pomdp::Planner`]: `reset`, `plan` from a belief, `observe`
//! what happened. Drive them from your own loop with your own world and filter
//! (`examples/embed.rs`), or implement the trait for your own planner and reuse the simulator,
//! the exact oracles and the causal bridge.
//!
//! **4. Learning.** A model generic over the scalar ([`real::Real`]) can be fitted to data by
//! gradient: [`learn::fit_map`] finds the MAP of the parameters it declares (`param!(prior =
//! ..)`; `param!(init)` without a prior is maximum likelihood), summing out the discrete sites
//! each record leaves unobserved, and the fitted [`learn::Params`] plug back into the model.
//!
//! The README's two commands run the paper's experiment end to end and the test suite.
//!
//! ## Layers
//!
//! | module | what lives there |
//! |---|---|
//! | [`dist`] | distributions, generic over the scalar type [`real::Real`] |
//! | [`effects`] | the handler trait, the message a site sends, the effects as model combinators (their handlers in [`effects::handlers`]), the base runners, traces |
//! | [`infer`] | enumeration, importance sampling, counterfactual queries, tables |
//! | [`learn`] | the reverse-mode tape, Adam, data sets, the MAP learner, saved parameters |
//! | [`pomdp`] | the `Pomdp` and `Planner` traits, particle beliefs, the table POMDP, MDP value iteration, exact POMDP solvers, the episode simulator and parallel evaluation |
//! | [`causal`] | the SCM–POMDP bridge: a `#[model]` step as a POMDP with interventional, observational or counterfactual transitions, tabulated or sampled |
//! | [`planner`] | AR-DESPOT (scenarios, bounds, trials, regularisation by blockers, anytime budgets), POMCP (UCB1, tree reuse, reinvigorated particle beliefs) and POMCPOW (progressive widening over beliefs weighted by a real-valued reading's density) |
//! | [`models`] | ready models: GridWorldConfounded, Tiger, Tag, LaserTag, RockSample(n, k), the greedy casino |
//! | [`progress`] | observers of long runs (an evaluation's episodes, the learner's steps) |
//!
//! ## Design notes
//!
//! - Handlers are statically dispatched wrappers: `model.condition(d).intervene(e)` is a type
//!   whose `run` is one monomorphised function; a run under a handler stack allocates nothing.
//! - Handler order follows Pyro: the handler applied first (innermost) sees a site first.
//! - Strictness differs from Pyro on purpose: a misspelt or never-visited site named by a
//!   handler, or a value of the wrong type, is an error.
//! - Model arguments are copied into the run, so they must be `Copy`: pass large data by
//!   reference (`world: &Grid`).
//! - A site's value is set in one way everywhere: `Msg::set_value` (factual) or
//!   `Msg::intervene` (`do`), whether by `condition`, `intervene`, the twin worlds of a
//!   counterfactual, the causal bridge or the learner; one twin-world builder serves the
//!   counterfactual query and the bridge's counterfactual step.
//! - The causal bridge has one description of a problem ([`causal::CausalProblem`], read
//!   through the sealed [`causal::CausalStep`]) and one implementation of
//!   [`pomdp::Pomdp`] per back-end, generic over the semantics: each semantics brings the run
//!   that predicts an action and its own planner state and observation, so a new one is one
//!   small impl, and the tabulated back-end is only a compiler from the SCM to the rows of a
//!   table POMDP ([`pomdp::TablePomdp`] keeps the same rows).
//! - The public [`planner::LowerBound`] is `prepare` + `value`; the built-in rollout's reuse
//!   of the bounds it computes for its node's children goes through a crate-private trait, so
//!   it stays a speed-up of the search and not an obligation of a user's bound.
//! - One public path per item; the [`prelude`] has 24 names.

#![warn(missing_docs)]

extern crate self as cardespot;

#[macro_use]
mod setters;
mod cast;
pub mod causal;
pub mod dist;
pub mod effects;
mod error;
pub mod infer;
pub mod learn;
pub mod models;
pub mod planner;
pub mod pomdp;
pub mod progress;
pub mod real;
pub mod rng;
pub mod value;

#[doc(hidden)]
#[path = "private.rs"]
pub mod __private;

pub use cardespot_macros::{Category, SiteValue, model};
pub use error::{Cause, ConfigError, Error, Result};
/// The `nalgebra` crate of the vector types in the public API (`MultivariateNormal`'s
/// `SVector`/`SMatrix`): `cardespot::nalgebra::Vector2`, at the version this crate uses
/// (feature `nalgebra`, on by default).
#[cfg(feature = "nalgebra")]
pub use nalgebra;
/// The `rand` crate this one is built on (at the version its traits need): a user's own
/// distribution draws with `cardespot::rand::RngExt`.
pub use rand;

/// `sample!(dist)` — a random choice; only valid directly in the body of a `#[model]` function.
///
/// Forms: `sample!(dist)` (named by its `let` binding), `sample!("name" => dist)`,
/// `sample!([t] => dist)` (an indexed site in a loop), `sample!("name"[i, j] => dist)`.
#[macro_export]
macro_rules! sample {
    ($($t:tt)*) => {
        compile_error!("`sample!` can only be used directly in the body of a `#[model]` function (not in a closure or a helper function)")
    };
}

/// `observe!(dist, value)` — a scored, fixed value; only valid directly in the body of a
/// `#[model]` function. Address forms as for [`sample!`].
#[macro_export]
macro_rules! observe {
    ($($t:tt)*) => {
        compile_error!("`observe!` can only be used directly in the body of a `#[model]` function (not in a closure or a helper function)")
    };
}

/// `param!(prior = DIST)`, `param!(init)` or `param!(init, support)` — a learnable parameter:
/// one value for every record of a data set, with a prior (drawn from it outside learning) or
/// without one (a [`dist::Param`] site); addresses as in `sample!`
/// (`param!("w"[i] => prior = DIST)`). Only valid directly in the body of a `#[model]` function.
#[macro_export]
macro_rules! param {
    ($($t:tt)*) => {
        compile_error!("`param!` can only be used directly in the body of a `#[model]` function (not in a closure or a helper function)")
    };
}

/// Everything a model author needs.
///
/// Its [`Result`] is the crate's `Result<T, E = Error>`: `Result<T>` fails with
/// [`Error`], and a second parameter names another error (`Result<Categorical<usize>,
/// ParamError>` for a constructor of your own), so it does not get in the way of
/// `std::result::Result`.
pub mod prelude {
    pub use crate::causal::CausalProblem;
    pub use crate::dist::{
        Bernoulli, Beta, Categorical, Delta, Dirichlet, Gamma, Normal, Support, Uniform, UniformInt,
    };
    pub use crate::effects::{ModelExt, ModelInfo};
    pub use crate::infer::Infer;
    pub use crate::real::Real;
    pub use crate::value::{Category, SiteValue};
    pub use crate::{Category, SiteValue, model, observe, param, sample, values};
    pub use crate::{Error, Result};
}
