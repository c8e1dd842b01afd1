//! The anytime regularised DESPOT planner, in rooms: [`tree`] (the arena of nodes and the
//! updates that need no model: backup, blockers, gap closing), [`search`] (trials, expansion,
//! bounds, the root action) and [`inspect`] (the last tree as node views or Graphviz DOT).
//! The scenarios' streams are `planner::scenarios`, the step-and-group of a node's particles
//! `planner::step`, both shared with the rollouts of `planner::bounds`.

#[cfg(test)]
mod child_bounds_tests;
mod inspect;
mod search;
mod tree;

use std::time::{Duration, Instant};

pub use inspect::NodeView;

use crate::error::Result;
use crate::planner::bounds::{
    ChildBound, ChildBounds, DefaultPolicyLowerBound, LowerBound, MdpUpperBound, RandomPolicy,
    UpperBound,
};
use crate::planner::config::DespotConfig;
use crate::planner::scenarios::ScenarioStreams;
use crate::planner::step::ParticleStepper;
use crate::pomdp::{FinitePomdp, ParticleBelief, PlanInfo, Planner, Pomdp};
use crate::rng::derive_seed;
use tree::Tree;

/// What one search did.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SearchStats {
    /// The action chosen.
    pub action: usize,
    /// Whether it is the root's default-policy action (the root was never expanded, or no
    /// action's lower bound beat the default policy's).
    pub used_default: bool,
    /// Trials run.
    pub trials: u64,
    /// Belief nodes in the tree.
    pub vnodes: usize,
    /// Action nodes in the tree.
    pub qnodes: usize,
    /// The deepest node a trial ended at.
    pub max_trial_depth: usize,
    /// The deepest node in the tree.
    pub tree_depth: usize,
    /// Wall time of the whole search.
    pub elapsed: Duration,
    /// The root's lower bound l(b₀) (regularised, weighted: the value estimate).
    pub root_lower: f64,
    /// The root's upper bound μ(b₀).
    pub root_upper: f64,
    /// The root's default-policy value l₀(b₀).
    pub root_default: f64,
    /// The lower bound of the chosen action's node (or l₀ when the default is used).
    pub action_lower: f64,
    /// Belief nodes whose upper bound came out below their default-policy lower bound (before
    /// the regularisation λ), and was raised to it as the C++ code does. A few are normal with
    /// sampled scenarios (a lucky rollout can beat an expected bound); at the root, or in most
    /// nodes, they say the upper bound is not one, and the search is then only the default
    /// policy. [`CrossedBounds::Refuse`](crate::planner::CrossedBounds::Refuse) makes the
    /// first one an error instead.
    pub bounds_crossed: usize,
    /// Belief nodes whose lower bound came from an ancestor's rollout (the built-in
    /// [`DefaultPolicyLowerBound`] lists its node's descendants' bounds on the way) instead of
    /// a rollout of their own.
    pub reused_lower_bounds: usize,
    /// Model steps the search took: its expansions, the re-stepping of the nodes it expanded
    /// (only expanded nodes keep their particles), and the rollouts of the built-in lower bound
    /// (a bound of one's own counts its steps with
    /// [`BoundCtx::count_steps`](crate::planner::BoundCtx::count_steps)).
    pub model_steps: u64,
}

/// The AR-DESPOT planner, generic over the model and both bounds (statically dispatched).
///
/// The tree lives in an arena (`Vec`s of nodes, and one `Vec` of particle states and one of
/// scenario indices that nodes slice into) reused from search to search: after warm-up a
/// search allocates only when the tree (or the list of lower bounds its rollouts gave for
/// nodes not yet created) outgrows every earlier one.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
///     DefaultPolicyLowerBound};
/// use cardespot::pomdp::{ParticleBelief, Pomdp};
///
/// let tiger = Tiger::default();
/// let cfg = DespotConfig::default().budget(Budget::Trials(200));
/// let mut planner = Despot::new(
///     cfg,
///     DefaultPolicyLowerBound::new(RandomPolicy),
///     MdpUpperBound::new(&tiger)?,
/// )?;
/// let belief = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// let stats = planner.search(&tiger, &belief, 7)?;
/// assert_eq!(stats.action, Tiger::LISTEN); // at an even belief, listen first
/// assert!(stats.root_lower <= stats.root_upper);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug)]
pub struct Despot<P: Pomdp<Obs: crate::pomdp::DiscreteObs>, L, U> {
    config: DespotConfig,
    lower: L,
    upper: U,
    tree: Tree<P::Obs>,
    /// The particle arena: the states of materialised belief nodes, each a slice.
    states: Vec<P::State>,
    /// The scenario index of each particle in `states`.
    ids: Vec<u32>,
    /// The K states drawn from the belief at the start of a search.
    sample: Vec<P::State>,
    /// Steps a node's particles with one action and splits them by observation.
    stepper: ParticleStepper<P::State, P::Obs>,
    /// The particles of the children being created, while their bounds are computed.
    child_states: Vec<P::State>,
    child_ids: Vec<u32>,
    /// The lower bounds of the children of created nodes under their default actions, as the
    /// nodes' rollouts found them (each node's a slice, `BeliefNode::child_bounds`).
    child_bounds: Vec<ChildBound<P::Obs>>,
    /// One node's rollout's, while its bounds are computed.
    new_child_bounds: ChildBounds<P::Obs>,
    /// The legal actions of the node being expanded.
    legal: Vec<usize>,
    /// γ^d for d = 0..=D, for the discount `discount` of the model last searched.
    discounts: Vec<f64>,
    discount: f64,
    /// The scenarios' streams, prepared at each search.
    streams: ScenarioStreams,
    seed: u64,
    /// The seed of the rollout policies' streams, derived from `seed` once per search.
    policy_seed: u64,
    deadline: Option<Instant>,
    last: Option<SearchStats>,
    /// Nodes of this search whose bounds crossed (see [`SearchStats::bounds_crossed`]).
    crossed: usize,
    /// Nodes of this search whose lower bound was listed by an ancestor's rollout.
    reused: usize,
    /// Model steps of this search (see [`SearchStats::model_steps`]).
    model_steps: u64,
}

/// A copy of the planner with its bounds, configuration and scratch space (the model need not
/// be `Clone`): build one planner with `?` and hand copies to
/// [`evaluate_in`](crate::pomdp::evaluate_in)'s `|| planner.clone()`, so that no constructor
/// error has to be unwrapped inside the closure.
impl<P: Pomdp<Obs: crate::pomdp::DiscreteObs>, L: Clone, U: Clone> Clone for Despot<P, L, U> {
    fn clone(&self) -> Self {
        Despot {
            config: self.config,
            lower: self.lower.clone(),
            upper: self.upper.clone(),
            tree: self.tree.clone(),
            states: self.states.clone(),
            ids: self.ids.clone(),
            sample: self.sample.clone(),
            stepper: self.stepper.clone(),
            child_states: self.child_states.clone(),
            child_ids: self.child_ids.clone(),
            child_bounds: self.child_bounds.clone(),
            new_child_bounds: self.new_child_bounds.clone(),
            legal: self.legal.clone(),
            discounts: self.discounts.clone(),
            discount: self.discount,
            streams: self.streams.clone(),
            seed: self.seed,
            policy_seed: self.policy_seed,
            deadline: self.deadline,
            last: self.last,
            crossed: self.crossed,
            reused: self.reused,
            model_steps: self.model_steps,
        }
    }
}

impl<P, L, U> Despot<P, L, U>
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    L: LowerBound<P>,
    U: UpperBound<P>,
{
    /// A planner with `config` and the two bounds.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) from [`DespotConfig::validate`].
    pub fn new(config: DespotConfig, lower: L, upper: U) -> Result<Self, crate::ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            lower,
            upper,
            tree: Tree::default(),
            states: Vec::new(),
            ids: Vec::new(),
            sample: Vec::new(),
            stepper: ParticleStepper::default(),
            child_states: Vec::new(),
            child_ids: Vec::new(),
            child_bounds: Vec::new(),
            new_child_bounds: ChildBounds::default(),
            legal: Vec::new(),
            discounts: Vec::new(),
            discount: f64::NAN,
            streams: ScenarioStreams::default(),
            seed: 0,
            policy_seed: crate::planner::bounds::policy_seed(0),
            deadline: None,
            last: None,
            crossed: 0,
            reused: 0,
            model_steps: 0,
        })
    }

    /// [`new`](Self::new) for `model`: the configuration and both bounds are checked against
    /// it at once (its discount, its actions, the memory limit and each bound's
    /// [`prepare`](LowerBound::prepare): an MDP bound solved at another discount is refused
    /// here), rather than at the first search. No type annotation is needed either.
    ///
    /// ```
    /// use cardespot::models::tiger::Tiger;
    /// use cardespot::planner::{Despot, DespotConfig, MdpUpperBound, TrivialLowerBound};
    ///
    /// let tiger = Tiger::default();
    /// let other = Tiger { discount: 0.5, ..Tiger::default() };
    /// let upper = MdpUpperBound::new(&other)?;
    /// let refused = Despot::for_model(&tiger, DespotConfig::default(), TrivialLowerBound, upper);
    /// assert!(refused.is_err());
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`Error::InvalidConfig`](crate::Error::InvalidConfig) for a
    /// model or bound that does not fit.
    pub fn for_model(model: &P, config: DespotConfig, lower: L, upper: U) -> Result<Self> {
        let mut planner = Self::new(config, lower, upper)?;
        planner.prepare(model)?;
        Ok(planner)
    }

    /// The configuration.
    pub fn config(&self) -> &DespotConfig {
        &self.config
    }

    /// The lower bound (with whatever state it keeps between searches).
    pub fn lower_bound(&self) -> &L {
        &self.lower
    }

    /// The upper bound.
    pub fn upper_bound(&self) -> &U {
        &self.upper
    }

    /// The statistics of the last search.
    pub fn last_stats(&self) -> Option<&SearchStats> {
        self.last.as_ref()
    }
}

/// A [`Despot`] with the bounds a finite model can have without writing any: rollouts of
/// uniformly random legal actions below, the values of the fully observable MDP above
/// ([`Despot::with_default_bounds`]). Spelt out, the type a function returning such a planner
/// names.
pub type DefaultBoundsDespot<P> = Despot<
    P,
    DefaultPolicyLowerBound<RandomPolicy, <P as Pomdp>::State, <P as Pomdp>::Obs>,
    MdpUpperBound,
>;

impl<P: FinitePomdp<Obs: crate::pomdp::DiscreteObs>> DefaultBoundsDespot<P> {
    /// A planner for `model` with random rollouts below and the MDP's values above (solved at
    /// the model's discount), checked against the model as [`for_model`](Self::for_model)
    /// does. Problem-specific bounds (a better rollout policy, a tighter upper bound) usually
    /// plan better at the same budget.
    ///
    /// ```
    /// use cardespot::models::tiger::Tiger;
    /// use cardespot::planner::{Budget, DefaultBoundsDespot, Despot, DespotConfig};
    /// use cardespot::pomdp::{ParticleBelief, Pomdp};
    ///
    /// fn planner(tiger: &Tiger) -> cardespot::Result<DefaultBoundsDespot<Tiger>> {
    ///     let config = DespotConfig::default().budget(Budget::Trials(200));
    ///     Despot::with_default_bounds(tiger, config)
    /// }
    /// let tiger = Tiger::default();
    /// let belief = ParticleBelief::from_weighted(tiger.initial_belief())?;
    /// let stats = planner(&tiger)?.search(&tiger, &belief, 7)?;
    /// assert_eq!(stats.action, Tiger::LISTEN);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`for_model`](Self::for_model), and the MDP solver's ([`MdpUpperBound::new`]).
    pub fn with_default_bounds(model: &P, config: DespotConfig) -> Result<Self> {
        Self::for_model(
            model,
            config,
            DefaultPolicyLowerBound::new(RandomPolicy),
            MdpUpperBound::new(model)?,
        )
    }
}

impl<P, L, U> Planner<P> for Despot<P, L, U>
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    L: LowerBound<P>,
    U: UpperBound<P>,
{
    fn plan(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<PlanInfo> {
        let s = self.search(
            model,
            belief,
            derive_seed(seed, crate::rng::keys::DESPOT_PLAN, 0),
        )?;
        Ok(PlanInfo {
            action: s.action,
            trials: s.trials,
            elapsed: s.elapsed,
            model_steps: s.model_steps,
        })
    }
}
