//! [`PomcpowConfig`]: the parameters of POMCPOW, validated.

use std::time::Duration;

use crate::error::{ConfigError, Result};
use crate::planner::Exploration;
use crate::planner::config::{Budget, bad};
use crate::planner::pomcp::validate_search;

/// A progressive-widening rule: a node may have a new child while its children number at most
/// k·N^α, N its visits (Couëtoux et al. 2011; Sunberg & Kochenderfer 2018).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Widening {
    /// k > 0: the children allowed at the first visits.
    pub k: f64,
    /// α ∈ [0, 1]: how fast the allowance grows (0: at most ⌊k⌋ + 1 children ever; 1: a new
    /// child at every visit while k ≥ 1).
    pub alpha: f64,
}

impl Widening {
    /// The rule k·N^α.
    pub const fn new(k: f64, alpha: f64) -> Widening {
        Widening { k, alpha }
    }

    /// Whether a node with `children` children and `visits` visits may get another.
    #[inline]
    pub(crate) fn allows(&self, children: usize, visits: u32) -> bool {
        children as f64 <= self.k * f64::from(visits).powf(self.alpha)
    }

    fn validate(&self, param: &'static str) -> Result<(), ConfigError> {
        if !(self.k > 0.0 && self.k.is_finite()) {
            return Err(bad(
                param,
                format!(
                    "the widening constant k must be finite and > 0, got {} (POMCPOW's \
                     defaults: k = 10, α = 0.5)",
                    self.k
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(bad(
                param,
                format!(
                    "the widening exponent α must lie in [0, 1], got {}",
                    self.alpha
                ),
            ));
        }
        Ok(())
    }
}

/// How POMCPOW values a new branch's first particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeafValue {
    /// The discounted return of a rollout of the planner's rollout policy to the search depth
    /// (the default).
    Rollout,
    /// The model's [`state_upper_bound`](crate::pomdp::Pomdp::state_upper_bound) of the
    /// particle: its value were it observed (POMCPOW.jl's `FOValue`, which the POMCPOW
    /// paper's Light Dark runs used). A model that gives none is an error at the first leaf.
    FullyObserved,
}

/// Which root action a POMCPOW search returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootAction {
    /// The visited legal action with the largest Q (the default; POMCPOW.jl's `MaxQ`).
    BestValue,
    /// The legal action tried most often, the larger Q on ties (POMCPOW.jl's `MaxTries`).
    MostVisited,
}

/// The parameters of [`Pomcpow`](crate::planner::Pomcpow). The defaults follow POMCPOW.jl
/// (observation widening k = 10, α = 0.5; UCB over the actions) with this crate's search
/// depth of 90 and c from the reward range, as [`PomcpConfig`](crate::planner::PomcpConfig).
///
/// ```
/// use cardespot::planner::{PomcpowConfig, Widening};
///
/// assert!(PomcpowConfig::default().validate().is_ok());
/// let bad = PomcpowConfig::default().observation_widening(Widening::new(5.0, 1.5));
/// assert!(bad.validate().unwrap_err().to_string().contains("α"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PomcpowConfig {
    /// The search budget: [`Budget::Trials`] counts simulations (default 1 s of wall time).
    pub budget: Budget,
    /// A cap on the simulations of one search whatever the budget.
    pub max_simulations: Option<u64>,
    /// The depth of a simulation, tree and rollout together (default 90).
    pub depth: usize,
    /// The UCB exploration constant (default [`Exploration::FromRewardRange`]).
    pub exploration: Exploration,
    /// Progressive widening on the observations of an action node (default k = 10, α = 0.5).
    pub observation_widening: Widening,
    /// Progressive widening on the actions of a belief node, for large action sets: a new
    /// action, drawn uniformly among the untried legal ones, while the node has at most
    /// k·N^α actions. `None` (the default) tries every legal action.
    pub action_widening: Option<Widening>,
    /// Whether a generated observation equal to one already under the action node joins it
    /// instead of opening a new branch (default true; continuous readings almost never
    /// repeat, discrete ones do).
    pub merge_equal_observations: bool,
    /// How a new branch is valued (default [`LeafValue::Rollout`]).
    pub leaf_value: LeafValue,
    /// Which root action a search returns (default [`RootAction::BestValue`]).
    pub root_action: RootAction,
    /// The particle count at which a search stops (each simulation adds one per tree node it
    /// passes, so the last one may add up to `depth` more): it says so in its statistics
    /// (default 10⁷).
    pub max_particles: usize,
}

setters!(PomcpowConfig {
    budget: Budget,
    max_simulations: Option<u64>,
    depth: usize,
    exploration: Exploration,
    observation_widening: Widening,
    action_widening: Option<Widening>,
    merge_equal_observations: bool,
    leaf_value: LeafValue,
    root_action: RootAction,
    max_particles: usize
});

/// The largest [`PomcpowConfig::max_particles`] (10⁹; the tree's ids are 32-bit).
pub const MAX_TREE_PARTICLES: usize = 1_000_000_000;

impl Default for PomcpowConfig {
    fn default() -> Self {
        Self {
            budget: Budget::Time(Duration::from_secs(1)),
            max_simulations: None,
            depth: 90,
            exploration: Exploration::FromRewardRange,
            observation_widening: Widening::new(10.0, 0.5),
            action_widening: None,
            merge_equal_observations: true,
            leaf_value: LeafValue::Rollout,
            root_action: RootAction::BestValue,
            max_particles: 10_000_000,
        }
    }
}

impl PomcpowConfig {
    /// Checks every parameter.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first parameter out of its domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate_search(
            self.budget,
            self.max_simulations,
            self.depth,
            self.exploration,
        )?;
        self.observation_widening.validate("observation_widening")?;
        if let Some(w) = self.action_widening {
            w.validate("action_widening")?;
        }
        if self.max_particles == 0 || self.max_particles > MAX_TREE_PARTICLES {
            return Err(bad(
                "max_particles",
                format!(
                    "the tree's particle limit must lie in 1..={MAX_TREE_PARTICLES}, got {}",
                    self.max_particles
                ),
            ));
        }
        Ok(())
    }
}
