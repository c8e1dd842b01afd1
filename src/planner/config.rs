//! [`DespotConfig`]: the parameters of AR-DESPOT, validated.

use std::time::Duration;

use crate::error::{ConfigError, Result};

/// What a DESPOT search does when a node's upper bound comes out below its default policy's
/// value (a bound that is not one, or a lucky rollout against an expected bound).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CrossedBounds {
    /// Raise the upper bound to the lower bound, as the C++ DESPOT does, and count the node in
    /// [`SearchStats::bounds_crossed`](crate::planner::SearchStats::bounds_crossed) (default).
    #[default]
    Raise,
    /// Stop the search with [`Error::CrossedBounds`](crate::Error::CrossedBounds) at the first
    /// such node: for checking a new bound.
    Refuse,
}

/// How long a search may run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// A fixed number of trials: deterministic, for tests and benchmarks.
    Trials(u64),
    /// Wall time per search, measured from the start of the call: positive and at most
    /// [`Budget::MAX_TIME`].
    Time(Duration),
}

impl Budget {
    /// The longest time budget a search accepts (one day): anything longer is a unit mistake
    /// rather than a plan, and a deadline past it could overflow the clock.
    pub const MAX_TIME: Duration = Duration::from_secs(24 * 60 * 60);

    /// Whether a search that has run `done` iterations in `elapsed` may start another: below
    /// the trial count, or — the C++ rule for time budgets — when the next iteration, at the
    /// mean time so far, still fits (the first one always runs).
    #[inline]
    pub(crate) fn allows_another(&self, done: u64, elapsed: Duration) -> bool {
        match *self {
            Budget::Trials(n) => done < n,
            Budget::Time(_) if done == 0 => true,
            Budget::Time(budget) => {
                let projected = elapsed.as_secs_f64() * (done + 1) as f64 / done as f64;
                projected < budget.as_secs_f64()
            }
        }
    }

    /// Checks the budget; `what` names one search iteration ("trial", "simulation").
    pub(crate) fn validate(&self, what: &str) -> Result<(), ConfigError> {
        match *self {
            Budget::Trials(0) => Err(bad(
                "budget",
                format!("a {what} budget must be at least 1 {what}"),
            )),
            Budget::Time(t) if t.is_zero() => {
                Err(bad("budget", "a time budget must be positive".into()))
            }
            Budget::Time(t) if t > Budget::MAX_TIME => Err(bad(
                "budget",
                format!(
                    "a time budget of {t:?} exceeds one day (Budget::MAX_TIME); give the time \
                     per search, or use Budget::Trials"
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// The deepest search either planner accepts (10⁷ steps; γ^D is below e⁻¹⁰⁰ there for any
/// γ ≤ 1 − 10⁻⁵).
pub const MAX_DEPTH: usize = 10_000_000;

/// A planner's depth must lie in 1..=[`MAX_DEPTH`]; `what` names it ("search", "simulation").
pub(crate) fn check_depth(depth: usize, what: &str) -> Result<(), ConfigError> {
    if depth == 0 {
        return Err(bad(
            "depth",
            format!("the {what} depth must be at least 1 (typically 90)"),
        ));
    }
    if depth > MAX_DEPTH {
        return Err(bad(
            "depth",
            format!(
                "a depth of {depth} exceeds the limit of {MAX_DEPTH} steps (planner::MAX_DEPTH)"
            ),
        ));
    }
    Ok(())
}

/// A planner needs a model with at least one action (`n` of them).
pub(crate) fn check_actions(n: usize) -> Result<(), ConfigError> {
    if n == 0 {
        return Err(bad(
            "num_actions",
            "the model has no actions to plan over".into(),
        ));
    }
    Ok(())
}

/// The default cap on the memory a search sets aside before its first trial (1 GiB).
pub const DEFAULT_MEMORY_LIMIT: usize = 1 << 30;

/// The parameters of [`Despot`](crate::planner::Despot). Defaults follow the C++ code
/// (`include/despot/config.h`) except λ, which follows the paper and ARDESPOT.jl. The
/// discount γ is the model's ([`Pomdp::discount`](crate::pomdp::Pomdp::discount)).
///
/// ```
/// use cardespot::planner::{Budget, DespotConfig};
///
/// let cfg = DespotConfig::default().scenarios(0);
/// let err = cfg.validate().unwrap_err();
/// assert!(err.to_string().contains("scenarios"));
/// assert!(DespotConfig::default().budget(Budget::Trials(100)).validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DespotConfig {
    /// K, the number of sampled scenarios (default 500).
    pub scenarios: usize,
    /// D, the search depth (default 90): nodes at depth D − 1 are never expanded.
    pub depth: usize,
    /// λ, the regularisation ("pruning") constant, ≥ 0 (default 0.01, the paper's α; the C++
    /// default is 0, its Tag example uses 0.01, its RockSample example 0).
    pub lambda: f64,
    /// ξ, the target gap ratio of the weighted excess uncertainty, in [0, 1] (default 0.95).
    pub xi: f64,
    /// The search budget (default 1 s).
    pub budget: Budget,
    /// A cap on the trials of one search whatever the budget (ARDESPOT.jl's `max_trials`).
    pub max_trials: Option<u64>,
    /// ε₀: the search stops once the root gap is at most this (default 1e-6 as hard-coded in
    /// the C++ code; ARDESPOT.jl's `epsilon_0`, default 0 there).
    pub epsilon0: f64,
    /// The most memory, in bytes, a search may set aside before its first trial
    /// ([`up_front_bytes`](DespotConfig::up_front_bytes); default [`DEFAULT_MEMORY_LIMIT`],
    /// 1 GiB; the paper's K = 500, D = 90 with 8-byte states takes 1.5 MB). More is refused
    /// with the figure before anything is allocated, by [`validate`](DespotConfig::validate)
    /// (without the states) and by each search (with them).
    pub memory_limit: usize,
    /// What to do with a node whose upper bound is below its lower bound (default
    /// [`CrossedBounds::Raise`]).
    pub crossed_bounds: CrossedBounds,
}

setters!(DespotConfig { scenarios: usize, depth: usize, lambda: f64, xi: f64, budget: Budget, max_trials: Option<u64>, epsilon0: f64, memory_limit: usize, crossed_bounds: CrossedBounds });

impl Default for DespotConfig {
    fn default() -> Self {
        Self {
            scenarios: 500,
            depth: 90,
            lambda: 0.01,
            xi: 0.95,
            budget: Budget::Time(Duration::from_secs(1)),
            max_trials: None,
            epsilon0: 1e-6,
            memory_limit: DEFAULT_MEMORY_LIMIT,
            crossed_bounds: CrossedBounds::Raise,
        }
    }
}

pub(crate) fn bad(param: &'static str, reason: String) -> ConfigError {
    ConfigError { param, reason }
}

impl DespotConfig {
    /// Checks every parameter.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first parameter out of its domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.scenarios == 0 {
            return Err(bad(
                "scenarios",
                "K must be at least 1 (the paper uses 500)".into(),
            ));
        }
        if self.scenarios > u32::MAX as usize {
            return Err(bad(
                "scenarios",
                format!("K = {} exceeds 2^32 − 1", self.scenarios),
            ));
        }
        check_depth(self.depth, "search")?;
        if !(self.lambda >= 0.0 && self.lambda.is_finite()) {
            return Err(bad(
                "lambda",
                format!("λ must be finite and ≥ 0, got {}", self.lambda),
            ));
        }
        if !(0.0..=1.0).contains(&self.xi) {
            return Err(bad("xi", format!("ξ must lie in [0, 1], got {}", self.xi)));
        }
        self.budget.validate("trial")?;
        if self.max_trials == Some(0) {
            return Err(bad(
                "max_trials",
                "the trial cap must be at least 1 (or None)".into(),
            ));
        }
        if !(self.epsilon0 >= 0.0 && self.epsilon0.is_finite()) {
            return Err(bad(
                "epsilon0",
                format!("ε₀ must be finite and ≥ 0, got {}", self.epsilon0),
            ));
        }
        self.check_memory(0)?;
        Ok(())
    }

    /// The bytes a search sets aside before its first trial, for states of `state_bytes`
    /// bytes: per scenario its id, two copies of its state (the drawn sample and the root's
    /// particles) and its streams (a seed, and a table of at most 16 MiB in all, deeper
    /// streams being derived when used); per depth a discount factor. The tree then grows
    /// with the trials.
    pub fn up_front_bytes(&self, state_bytes: usize) -> f64 {
        let per_scenario = (std::mem::size_of::<u32>() + 2 * state_bytes) as f64;
        self.scenarios as f64 * per_scenario
            + crate::planner::scenarios::ScenarioStreams::bytes(self.scenarios, self.depth)
            + (self.depth as f64 + 1.0) * 8.0
    }

    /// [`ConfigError`] on `memory_limit` when [`up_front_bytes`](Self::up_front_bytes)
    /// exceeds it.
    pub(crate) fn check_memory(&self, state_bytes: usize) -> Result<(), ConfigError> {
        let need = self.up_front_bytes(state_bytes);
        if need > self.memory_limit as f64 {
            return Err(bad(
                "memory_limit",
                format!(
                    "K = {} scenarios and D = {} steps need {need:.3e} bytes before the first \
                     trial, above the limit of {} bytes: lower K or D, or raise memory_limit",
                    self.scenarios, self.depth, self.memory_limit
                ),
            ));
        }
        Ok(())
    }
}
