//! POMCPOW (Sunberg & Kochenderfer, ICAPS 2018): Monte Carlo tree search for continuous
//! observations, behind the same [`Planner`] interface as [`Pomcp`](crate::planner::Pomcp)
//! and [`Despot`](crate::planner::Despot).
//!
//! - **Observation widening.** An action node opens a new observation branch only while it
//!   has at most k_o·N(ha)^α_o of them ([`PomcpowConfig::observation_widening`]); otherwise a
//!   simulation follows one of its branches, picked in proportion to how often each was
//!   generated. A continuous reading never repeats, so without widening every simulation
//!   would open a branch and no branch would be visited twice.
//! - **Weighted particle beliefs.** Every simulation that passes action node ha into branch
//!   hao steps its state and adds the successor to hao's belief, weighted by the likelihood
//!   of hao's observation in that step ([`Pomdp::scored_step`]); the simulation then goes on
//!   from a particle of that belief drawn by weight (with the reward of the step that made
//!   it). The model's `scored_step` must give the reading's density: the default (equality)
//!   leaves a continuous branch's belief at the one particle that opened it.
//! - **Actions**: UCB1 Q(h, a) + c·√(ln(N(h) + 1) / N(h, a)) over the
//!   [legal](Pomdp::legal) actions, untried first in index order, as POMCP; with
//!   [`PomcpowConfig::action_widening`] a node starts with one action and gains a random
//!   untried legal one while it has at most k_a·N(h)^α_a.
//! - **Leaves** (a new branch) are valued by a rollout of the [`RolloutPolicy`] (default
//!   [`ModelPolicy`]) to the search depth, as in POMCP, or by the model's value of the state
//!   were it observed ([`LeafValue::FullyObserved`]).
//! - **Randomness.** Simulation *i* of a search with seed `seed` draws everything from
//!   `crate::rng::stream(seed, POMCPOW_SIMULATION, i)`: with a simulation budget a search is
//!   a function of its seed. The root's states are drawn from the belief passed, by weight.
//! - **The root action** is the visited legal action with the largest Q (lowest index on
//!   ties), or the most visited one ([`RootAction::MostVisited`]). The tree is rebuilt at
//!   every search.
//!
//! Where it differs from POMCPOW.jl: terminal steps end a simulation with their reward and
//! open no branch (their observation is meaningless here); a step's likelihood comes from
//! the same run of the model as the step (`scored_step`) rather than from a separate
//! observation-weight function of (s, a, s′), so that a causal model whose reading depends on
//! sites inside the step is weighed exactly.

mod config;
mod search;
mod tree;

use std::time::Duration;

use crate::error::Result;
use crate::planner::bounds::{ModelPolicy, RolloutPolicy};
use crate::pomdp::{ParticleBelief, PlanInfo, Planner, Pomdp};

pub use config::{LeafValue, MAX_TREE_PARTICLES, PomcpowConfig, RootAction, Widening};
use tree::Tree;

/// What one POMCPOW search did.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PomcpowStats {
    /// The action chosen.
    pub action: usize,
    /// Simulations run.
    pub simulations: u64,
    /// The chosen action's Q(h, a): the mean simulated return.
    pub value: f64,
    /// Belief nodes in the tree.
    pub belief_nodes: usize,
    /// Action nodes in the tree.
    pub action_nodes: usize,
    /// Particles held in the tree's belief nodes.
    pub particles: usize,
    /// The deepest tree node a simulation reached.
    pub max_depth: usize,
    /// Whether the search stopped at [`PomcpowConfig::max_particles`] before its budget.
    pub stopped_at_particle_limit: bool,
    /// Model steps the search took in its tree (each new branch costs two: the step, and its
    /// likelihood from the same draws); rollout steps are not counted.
    pub model_steps: u64,
    /// Wall time of the search.
    pub elapsed: Duration,
}

/// The POMCPOW planner, generic over the model and its rollout policy. Unlike the tree
/// planners it accepts any observation, a [`Continuous`](crate::pomdp::Continuous) reading
/// included.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Exploration, Pomcpow, PomcpowConfig};
/// use cardespot::pomdp::{ParticleBelief, Pomdp};
///
/// let tiger = Tiger::default();
/// // c from the range of returns (−100 to +10), Silver & Veness's rule.
/// let config = PomcpowConfig::default()
///     .budget(Budget::Trials(5000))
///     .exploration(Exploration::Fixed(110.0));
/// let mut planner = Pomcpow::new(config)?;
/// let belief = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// let stats = planner.search(&tiger, &belief, 7)?;
/// assert_eq!(stats.action, Tiger::LISTEN); // at an even belief, listen first
/// assert_eq!(stats.simulations, 5000);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug)]
pub struct Pomcpow<P: Pomdp, R = ModelPolicy> {
    config: PomcpowConfig,
    rollout: R,
    tree: Tree<P::State, P::Obs>,
    /// The cumulative weights of the passed belief.
    cumulative: Vec<f64>,
    /// Whether each action is legal at the root.
    root_legal: Vec<bool>,
    legal_scratch: Vec<usize>,
    /// The current simulation's path: (action node, belief node, reward).
    path: Vec<(u32, u32, f64)>,
    last: Option<PomcpowStats>,
}

/// A copy of the planner: its configuration, rollout policy and last tree (a fresh copy per
/// worker in [`evaluate_in`](crate::pomdp::evaluate_in): `|| planner.clone()`).
impl<P: Pomdp, R: Clone> Clone for Pomcpow<P, R> {
    fn clone(&self) -> Self {
        Pomcpow {
            config: self.config,
            rollout: self.rollout.clone(),
            tree: self.tree.clone(),
            cumulative: self.cumulative.clone(),
            root_legal: self.root_legal.clone(),
            legal_scratch: self.legal_scratch.clone(),
            path: self.path.clone(),
            last: self.last,
        }
    }
}

impl<P: Pomdp> Pomcpow<P, ModelPolicy> {
    /// A planner with `config` whose rollouts follow the model's
    /// [`default_action`](Pomdp::default_action) hook, or random legal actions.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) from [`PomcpowConfig::validate`].
    pub fn new(config: PomcpowConfig) -> Result<Self, crate::ConfigError> {
        Self::with_rollout(config, ModelPolicy)
    }

    /// [`new`](Self::new) for `model`, checked against it as a search would (its discount,
    /// its actions, the exploration constant its rewards give): `Pomcpow::for_model(&model,
    /// config)` needs no type annotation.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`](crate::Error::InvalidConfig) from the configuration or the
    /// model's check.
    pub fn for_model(model: &P, config: PomcpowConfig) -> Result<Self> {
        let mut planner = Self::new(config)?;
        planner.check_model(model)?;
        Ok(planner)
    }
}

impl<P: Pomdp, R: RolloutPolicy<P>> Pomcpow<P, R> {
    /// A planner with `config` and a rollout policy.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) from [`PomcpowConfig::validate`].
    pub fn with_rollout(config: PomcpowConfig, rollout: R) -> Result<Self, crate::ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            rollout,
            tree: Tree::new(),
            cumulative: Vec::new(),
            root_legal: Vec::new(),
            legal_scratch: Vec::new(),
            path: Vec::new(),
            last: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PomcpowConfig {
        &self.config
    }

    /// The statistics of the last search.
    pub fn last_stats(&self) -> Option<&PomcpowStats> {
        self.last.as_ref()
    }

    /// The visit count and value of each of the root's action nodes after the last search,
    /// as (action, N(h, a), Q(h, a)), in the order they were added.
    pub fn root_actions(&self) -> Vec<(usize, u64, f64)> {
        if self.tree.nb == 0 {
            return Vec::new();
        }
        self.tree.b[0]
            .actions
            .iter()
            .map(|&q| {
                let a = &self.tree.a[q as usize];
                (a.action as usize, u64::from(a.visits), a.value)
            })
            .collect()
    }

    /// The observation branches under the root's `action` after the last search, as
    /// (observation, N(hao), particles held).
    pub fn root_branches(&self, action: usize) -> Vec<(P::Obs, u64, usize)> {
        if self.tree.nb == 0 {
            return Vec::new();
        }
        let Some(&q) = self.tree.b[0]
            .actions
            .iter()
            .find(|&&q| self.tree.a[q as usize].action as usize == action)
        else {
            return Vec::new();
        };
        self.tree.a[q as usize]
            .children
            .iter()
            .filter_map(|&c| {
                let n = &self.tree.b[c as usize];
                n.obs.map(|o| (o, u64::from(n.visits), n.states.len()))
            })
            .collect()
    }

    /// The weighted particles of the branch under the root's `action` whose observation is
    /// `obs`, after the last search: (state, weight) with the weights summing to 1 (all equal
    /// when every likelihood was 0). POMCPOW's estimate of the belief after that step.
    pub fn branch_belief(&self, action: usize, obs: &P::Obs) -> Option<Vec<(P::State, f64)>> {
        if self.tree.nb == 0 {
            return None;
        }
        let q = *self.tree.b[0]
            .actions
            .iter()
            .find(|&&q| self.tree.a[q as usize].action as usize == action)?;
        let c = self.tree.find_child(q, *obs)?;
        let n = &self.tree.b[c as usize];
        let total = n.cumulative.last().copied().unwrap_or(0.0);
        let mut prev = 0.0;
        Some(
            n.states
                .iter()
                .zip(&n.cumulative)
                .map(|(s, &c)| {
                    let w = c - prev;
                    prev = c;
                    let w = if total > 0.0 {
                        w / total
                    } else {
                        1.0 / n.states.len() as f64
                    };
                    (s.clone(), w)
                })
                .collect(),
        )
    }
}

impl<P: Pomdp, R: RolloutPolicy<P>> Planner<P> for Pomcpow<P, R> {
    fn plan(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<PlanInfo> {
        let s = self.search(model, belief, seed)?;
        Ok(PlanInfo::new(s.action)
            .trials(s.simulations)
            .elapsed(s.elapsed)
            .model_steps(s.model_steps))
    }
}
