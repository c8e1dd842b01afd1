//! Learning a causal POMDP's step SCM from logged episodes whose state and confounder are
//! never seen.
//!
//! A robot's log holds, per step, the action it took, the reading that followed and the reward
//! (an [`Episode`] of [`LoggedStep`]s); the hidden state, and a confounder that lasts from step
//! to step, are not in it. [`fit_episodes`] learns the parameters of the same `#[model]` step
//! the bridge plans with, summing the hidden chain out of every episode with the forward
//! algorithm, and [`identify()`] says which quantities the log determines. Logs are written and
//! read as JSON lines or CSV ([`LogFormat`]), or logged from a problem's own SCM
//! ([`log_episodes`]: the reflex acts, so the data are observational).
//!
//! ```
//! use cardespot::causal::CausalProblem;
//! use cardespot::learn::episodes::{self, EpisodeLog, LogConfig};
//! use cardespot::learn::{AdamConfig, MapConfig, tape::Var};
//! use cardespot::prelude::*;
//!
//! /// A sticky hidden switch u (it stays with probability `stay`); the robot's reflex follows
//! /// it; a sensor reads it.
//! #[model]
//! fn world(u: bool) -> bool {
//!     let next = sample!(Bernoulli::new(if u { 0.9 } else { 0.1 })?);
//!     let a = sample!(Bernoulli::new(if next { 0.8 } else { 0.3 })?);
//!     let z = sample!(Bernoulli::new(if next { 0.9 } else { 0.2 })?);
//!     next
//! }
//! /// The same step with `stay` unknown.
//! #[model]
//! fn learner<R: Real>(u: bool) -> bool {
//!     let stay = param!(prior = Beta::with_params(R::from_f64(1.0), R::from_f64(1.0))?);
//!     let next = sample!(Bernoulli::with_prob(if u { stay } else { R::one() - stay })?);
//!     let a = sample!(Bernoulli::with_prob(R::from_f64(if next { 0.8 } else { 0.3 }))?);
//!     let z = sample!(Bernoulli::with_prob(R::from_f64(if next { 0.9 } else { 0.2 }))?);
//!     next
//! }
//! let problem = CausalProblem::new(|u: &bool| world(*u))
//!     .action::<bool>("a")
//!     .observation::<bool>("z")
//!     .reward(|_, _, _| 0.0)
//!     .initial_belief([(false, 0.5), (true, 0.5)])
//!     .discount(0.9);
//! let mut log = EpisodeLog::new();
//! for ep in episodes::log_episodes(&problem, 400, &LogConfig::default().max_steps(20)) {
//!     log.push(&ep?)?;
//! }
//! let cfg = MapConfig::default().steps(600).adam(AdamConfig::default().lr(0.05));
//! let fit = episodes::fit_episodes(&problem, |u: &bool| learner::<Var>(*u), &log, &cfg)?;
//! let stay = fit.params.get("stay").unwrap()[0];
//! assert!((stay - 0.9).abs() < 0.03, "{stay}");
//! # Ok::<(), cardespot::Error>(())
//! ```

mod bounds;
mod curvature;
mod fit;
mod format;
mod forward;
mod identify;
mod log;
mod simulate;
mod tables;

pub use bounds::{LearnerStep, LoggedProblem};
pub use fit::{EpisodeFit, fit_episodes, fit_episodes_with_progress, score_episodes};
pub use format::{
    LogFormat, LogValue, OBSERVATION_KEY, REWARD_KEY, read_csv, read_jsonl, write_jsonl,
};
pub use identify::{Identification, IdentifyConfig, Quantity, identify};
pub use log::{Actions, Episode, EpisodeEnd, EpisodeLog, LoggedStep, MAX_EPISODES};
pub use simulate::{LogConfig, log_episode, log_episodes, log_planned_episode};
