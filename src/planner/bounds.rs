//! Lower and upper bounds on the value of a DESPOT node.
//!
//! A bound sees the particles of one node (their states and scenario indices) and returns a
//! **weighted** value, Σ_i w·V(i) with w = 1/K the weight of one scenario, *not* discounted
//! to the root: the planner multiplies by γ^depth. A lower bound also returns an action (the
//! node's default action l₀; the planner falls back to it at the root).
//!
//! | bound | kind |
//! |---|---|
//! | [`TrivialLowerBound`] | `best_worst_action().value / (1 − γ)` per particle |
//! | [`DefaultPolicyLowerBound`] | a belief-level branching rollout of a [`RolloutPolicy`] to depth D, then the trivial bound |
//! | [`TrivialUpperBound`] | `max_reward / (1 − γ)` per particle |
//! | [`MdpUpperBound`] | the fully observable MDP's optimal value (exact value iteration) |
//! | [`ModelUpperBound`] | the model's [`Pomdp::state_upper_bound`] hook |
//!
//! Policies for rollouts: [`RandomPolicy`], [`ModelPolicy`] (the model's
//! [`Pomdp::default_action`] hook), [`ModeMdpPolicy`] (the MDP-optimal action of the most
//! frequent state: the C++ `MODE-MDP`). Any type implementing the traits can be used; the
//! planner is generic over both bounds, so calls are statically dispatched.

use std::cell::Cell;
use std::sync::Arc;
use std::time::Instant;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::scenarios::ScenarioStreams;
use crate::planner::step::ParticleStepper;
use crate::pomdp::model::forever;
use crate::pomdp::{FinitePomdp, MdpSolution, Pomdp, ValuedAction};
use crate::rng::{SiteRng, derive_seed, stream};

/// The seed of the policy streams of a search seeded `seed`.
#[inline]
pub(crate) fn policy_seed(seed: u64) -> u64 {
    derive_seed(seed, crate::rng::keys::DESPOT_POLICY, 0)
}

/// What a search tells its bounds before it begins: the planner's settings and the model's
/// discount. A bound checks in [`LowerBound::prepare`] / [`UpperBound::prepare`] that it fits
/// them (a bound solved at another discount, or for another model, is refused there, before
/// any node is evaluated) and may size its buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundSetup {
    /// K, the number of scenarios (a node holds at most K particles).
    pub scenarios: usize,
    /// The search depth D.
    pub depth: usize,
    /// γ, the model's discount.
    pub discount: f64,
}

/// Checks that `built_for`, the discount a bound named `bound` was computed at, is the
/// search's `discount` (for a bound of one's own that depends on γ).
///
/// ```
/// use cardespot::planner::check_bound_discount;
/// assert!(check_bound_discount("my bound", 0.95, 0.95).is_ok());
/// let e = check_bound_discount("my bound", 0.9, 0.95).unwrap_err();
/// assert!(e.to_string().contains("γ = 0.9"));
/// ```
///
/// # Errors
/// [`Error::InvalidConfig`] (parameter `discount`) when they differ by more than 1e-12.
pub fn check_bound_discount(bound: &'static str, built_for: f64, discount: f64) -> Result<()> {
    if (built_for - discount).abs() > 1e-12 {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: format!(
                "the {bound} was computed for γ = {built_for} but the planner plans with the \
                 model's γ = {discount}; build it from the model the planner plans with"
            ),
        });
    }
    Ok(())
}

/// What a bound knows about the node it evaluates.
#[derive(Debug, Clone, Copy)]
pub struct BoundCtx<'a> {
    /// The node's depth Δ (the root is 0).
    pub depth: usize,
    /// The search depth D: simulations never go deeper than D − 1.
    pub search_depth: usize,
    /// γ.
    pub discount: f64,
    /// The weight of one scenario, 1/K.
    pub weight: f64,
    /// The action on the edge into the node (`None` at the root of a search, whose history the
    /// planner does not see): what a history-based rollout policy starts from.
    pub last_action: Option<usize>,
    pub(crate) seed: u64,
    /// [`policy_seed`] of `seed`, when the search computed it once for all its nodes.
    pub(crate) policy_seed: Option<u64>,
    pub(crate) deadline: Option<Instant>,
    /// The search's scenario streams (`None` outside a search: each stream is then derived in
    /// full).
    pub(crate) streams: Option<&'a ScenarioStreams>,
    /// The search's count of model steps ([`count_steps`](Self::count_steps)).
    pub(crate) steps: Option<&'a Cell<u64>>,
}

impl BoundCtx<'static> {
    /// A context for evaluating a bound outside a search (tests, diagnostics).
    pub fn new(depth: usize, search_depth: usize, discount: f64, weight: f64, seed: u64) -> Self {
        Self {
            depth,
            search_depth,
            discount,
            weight,
            last_action: None,
            seed,
            policy_seed: None,
            deadline: None,
            streams: None,
            steps: None,
        }
    }

    /// The same context for a node reached by action `a`.
    #[must_use]
    pub fn after_action(mut self, a: usize) -> Self {
        self.last_action = Some(a);
        self
    }
}

impl BoundCtx<'_> {
    /// The context of a child of the node, reached by action `a`: one level deeper.
    ///
    /// ```
    /// use cardespot::planner::BoundCtx;
    /// let child = BoundCtx::new(3, 90, 0.95, 0.01, 7).child(2);
    /// assert_eq!((child.depth, child.last_action), (4, Some(2)));
    /// ```
    #[must_use]
    pub fn child(mut self, a: usize) -> Self {
        self.depth += 1;
        self.last_action = Some(a);
        self
    }
}

impl BoundCtx<'_> {
    /// The random stream of `scenario` at `depth`, `crate::rng::stream(seed, scenario,
    /// depth)`: the one every step of that scenario at that depth uses, in the tree and in
    /// rollouts alike.
    #[inline(always)]
    pub fn stream(&self, scenario: u32, depth: usize) -> SiteRng {
        match self.streams {
            Some(s) => s.get(scenario, depth),
            None => stream(self.seed, u64::from(scenario), depth as u64),
        }
    }

    /// A stream for a policy's own choices at a node (keyed by its first scenario).
    #[inline]
    pub fn policy_stream(&self, scenario: u32, depth: usize) -> SiteRng {
        let seed = match self.policy_seed {
            Some(s) => s,
            None => policy_seed(self.seed),
        };
        stream(seed, u64::from(scenario), depth as u64)
    }

    /// Whether the search's time budget has run out (never, for a trial budget).
    #[inline]
    pub fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Adds `n` model steps to the search's count
    /// ([`SearchStats::model_steps`](crate::planner::SearchStats::model_steps)): a bound that
    /// steps the model calls it (the built-in rollouts do). Outside a search it does nothing.
    #[inline]
    pub fn count_steps(&self, n: usize) {
        if let Some(c) = self.steps {
            c.set(c.get() + n as u64);
        }
    }

    /// A lazily created [`policy_stream`](Self::policy_stream).
    #[inline]
    pub fn lazy_policy_stream(&self, scenario: u32, depth: usize) -> LazyRng<'_> {
        LazyRng {
            source: Source::Lazy {
                ctx: self,
                scenario,
                depth,
                rng: None,
            },
        }
    }
}

/// A policy's random stream, created on first use (most policies never draw).
#[derive(Debug)]
pub struct LazyRng<'a> {
    source: Source<'a>,
}

#[derive(Debug)]
enum Source<'a> {
    /// DESPOT: the policy stream of (scenario, depth), derived when first asked for.
    Lazy {
        ctx: &'a BoundCtx<'a>,
        scenario: u32,
        depth: usize,
        rng: Option<SiteRng>,
    },
    /// A stream the caller owns (POMCP passes its simulation's stream).
    Borrowed(&'a mut SiteRng),
}

impl<'a> LazyRng<'a> {
    /// A policy stream that is `rng` itself: what a planner with one stream per simulation
    /// passes to a [`RolloutPolicy`].
    pub fn from_rng(rng: &'a mut SiteRng) -> Self {
        Self {
            source: Source::Borrowed(rng),
        }
    }

    /// The stream.
    #[inline]
    pub fn get(&mut self) -> &mut SiteRng {
        match &mut self.source {
            Source::Lazy {
                ctx,
                scenario,
                depth,
                rng,
            } => {
                let (ctx, scenario, depth) = (*ctx, *scenario, *depth);
                rng.get_or_insert_with(|| ctx.policy_stream(scenario, depth))
            }
            Source::Borrowed(rng) => rng,
        }
    }
}

/// A uniformly random action among those [legal](Pomdp::legal) in `s`: `a`, drawn uniformly
/// from all actions by the caller, if it is legal, otherwise a second uniform draw among the
/// legal ones (all actions when none is). Uniform over the legal actions, and it draws
/// nothing more for models without illegal actions.
#[inline]
pub(crate) fn legal_or_redraw<P: Pomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    rng: &mut SiteRng,
) -> usize {
    if model.legal(s, a) {
        return a;
    }
    let n = model.num_actions();
    let k = (0..n).filter(|&b| model.legal(s, b)).count();
    if k == 0 {
        return a;
    }
    let pick = rng.random_range(0..k);
    (0..n).filter(|&b| model.legal(s, b)).nth(pick).unwrap_or(a)
}

/// A lower bound on the value of a node, with its default action.
pub trait LowerBound<P: Pomdp> {
    /// Checks that the bound fits `model` and the search's `setup`, before the search's first
    /// node: a planner calls it at the start of every search (and
    /// [`Despot::for_model`](crate::planner::Despot::for_model) at construction). The default
    /// accepts everything.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming what does not fit.
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The weighted lower bound Σ w·V over the particles, and the action achieving it.
    ///
    /// # Errors
    /// Model errors met while simulating (a non-finite reward).
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<ValuedAction>;

    /// [`value`](Self::value), and what `value` would return for the node's children under the
    /// action it returns (and for their children under theirs, and so on), when the bound
    /// computes those on the way: a rollout's first step is that action's expansion, and the
    /// rest of the rollout is its children's rollouts.
    ///
    /// On return `children` is empty (the default, which only calls `value`), or its
    /// [`children`](ChildBounds::children) hold one entry per observation group of the
    /// survivors of `states` stepped with the returned action at `ctx.depth` on the scenario
    /// streams, in order of first appearance (as the planner splits them), each with exactly
    /// the [`ValuedAction`] that `value` returns for that group's particles at depth
    /// `ctx.depth + 1` after that action; an entry's own children (if any are listed) are
    /// the same for its group. DESPOT takes those nodes' lower bounds from here instead of
    /// evaluating them again (after checking each one's observation and size). With a time
    /// budget, a listed value is a whole rollout where one of the child's own might have been
    /// cut short by the deadline (a lower bound all the same).
    ///
    /// # Errors
    /// As [`value`](Self::value).
    fn value_with_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> Result<ValuedAction> {
        children.clear();
        self.value(model, states, ids, ctx)
    }
}

/// The lower bound of one descendant of an evaluated node (see
/// [`LowerBound::value_with_children`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChildBound<O> {
    /// The observation on the edge into it.
    pub obs: O,
    /// How many particles it has.
    pub len: u32,
    /// What [`LowerBound::value`] returns for it.
    pub bound: ValuedAction,
    /// Its own children under `bound.action`: `nodes[first_child..first_child + n_children]`
    /// of the same [`ChildBounds`] (none listed: not known).
    pub first_child: u32,
    /// How many of its children are listed.
    pub n_children: u32,
}

/// The lower bounds of a node's descendants along its default policy, from
/// [`LowerBound::value_with_children`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChildBounds<O> {
    /// Every listed descendant; the node's own children are the first [`top`](Self::top).
    pub nodes: Vec<ChildBound<O>>,
    /// How many of `nodes` are the node's children.
    pub top: u32,
}

impl<O> Default for ChildBounds<O> {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            top: 0,
        }
    }
}

impl<O> ChildBounds<O> {
    /// Lists nothing.
    pub fn clear(&mut self) {
        self.nodes.clear();
        self.top = 0;
    }

    /// The node's children (empty when not known).
    pub fn children(&self) -> &[ChildBound<O>] {
        self.nodes.get(..self.top as usize).unwrap_or(&[])
    }

    /// The listed children of `child` (empty when not known, or out of range).
    pub fn children_of(&self, child: &ChildBound<O>) -> &[ChildBound<O>] {
        let start = child.first_child as usize;
        self.nodes
            .get(start..start + child.n_children as usize)
            .unwrap_or(&[])
    }
}

/// An upper bound on the value of a node.
pub trait UpperBound<P: Pomdp> {
    /// As [`LowerBound::prepare`].
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming what does not fit (an MDP solved at another discount).
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The weighted upper bound Σ w·V over the particles.
    ///
    /// # Errors
    /// Bound-specific (e.g. a discount the bound was not built for).
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64>;
}

/// `best_worst_action().value / (1 − γ)` per particle: the return of repeating the action
/// whose worst reward is best.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrivialLowerBound;

impl<P: Pomdp> LowerBound<P> for TrivialLowerBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<ValuedAction> {
        let b = model.best_worst_action();
        Ok(ValuedAction {
            action: b.action,
            value: ctx.weight * states.len() as f64 * forever(b.value, ctx.discount),
        })
    }
}

/// `max_reward / (1 − γ)` per particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrivialUpperBound;

impl<P: Pomdp> UpperBound<P> for TrivialUpperBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        Ok(ctx.weight * states.len() as f64 * forever(model.max_reward(), ctx.discount))
    }
}

/// The model's [`Pomdp::state_upper_bound`] per particle, or the trivial bound where the hook
/// returns `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModelUpperBound;

impl<P: Pomdp> UpperBound<P> for ModelUpperBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        let trivial = forever(model.max_reward(), ctx.discount);
        let sum: f64 = states
            .iter()
            .map(|s| model.state_upper_bound(s).unwrap_or(trivial))
            .sum();
        Ok(ctx.weight * sum)
    }
}

/// The optimal value of the fully observable MDP: a valid upper bound on the POMDP value.
#[derive(Debug, Clone)]
pub struct MdpUpperBound {
    solution: Arc<MdpSolution>,
}

impl MdpUpperBound {
    /// Solves the model's MDP at the model's discount (tolerance 1e-6 on a sweep).
    ///
    /// # Errors
    /// As [`solve_mdp`](crate::pomdp::solve_mdp).
    pub fn new<P: FinitePomdp>(model: &P) -> Result<Self> {
        Ok(Self {
            solution: Arc::new(crate::pomdp::solve_mdp(model, 1e-6, 100_000)?),
        })
    }

    /// Uses a solution already computed (shared, e.g. with a [`ModeMdpPolicy`]).
    pub fn from_solution(solution: Arc<MdpSolution>) -> Self {
        Self { solution }
    }

    /// The solution.
    pub fn solution(&self) -> &Arc<MdpSolution> {
        &self.solution
    }
}

/// [`Error::InvalidConfig`] unless `solution` is an MDP solution of `model` (as many states)
/// at `discount`.
fn check_solution<P: FinitePomdp>(
    what: &'static str,
    solution: &MdpSolution,
    model: &P,
    discount: f64,
) -> Result<()> {
    if solution.values.len() != model.num_states() {
        return Err(Error::InvalidConfig {
            param: what,
            reason: format!(
                "the MDP solution has {} states but the model has {}: solve the MDP of the \
                 model the planner plans with",
                solution.values.len(),
                model.num_states()
            ),
        });
    }
    check_bound_discount(what, solution.discount, discount)
}

impl<P: FinitePomdp> UpperBound<P> for MdpUpperBound {
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        check_solution("MdpUpperBound", &self.solution, model, setup.discount)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        // Kept in every call (two comparisons): a planner of the user's own may skip
        // `prepare`, and the table is indexed by state.
        check_solution("MdpUpperBound", &self.solution, model, ctx.discount)?;
        let v = &self.solution.values;
        let mut sum = 0.0;
        for s in states {
            sum += v[model.index_of(s)?];
        }
        Ok(ctx.weight * sum)
    }
}

/// A policy for default-policy rollouts: one action for all the particles of a node.
///
/// The action should be a function of the arguments (and of what the policy draws from `rng`),
/// not of the policy's own earlier calls: DESPOT takes a rollout's later levels as its node's
/// children's rollouts ([`LowerBound::value_with_children`]), which gives the tree that rolling
/// each child out on its own gives only if the same particles always get the same action. (A
/// policy that keeps state across calls still gives valid lower bounds, only other ones.)
pub trait RolloutPolicy<P: Pomdp> {
    /// Checks that the policy fits `model` before a search (called through
    /// [`DefaultPolicyLowerBound`]'s [`LowerBound::prepare`], and by POMCP at the start of a
    /// search). The default accepts everything.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming what does not fit.
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The action for the particles `states` at `depth`, reached by `last_action` (`None` at
    /// the root of a search); `rng` gives a stream reserved for the policy's own choices at
    /// this node.
    ///
    /// # Errors
    /// Whatever the policy cannot handle (a state its table does not know).
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        depth: usize,
        last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize>;
}

/// Uniformly random actions, among those [legal](Pomdp::legal) in the first particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomPolicy;

impl<P: Pomdp> RolloutPolicy<P> for RandomPolicy {
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        Ok(random_legal(model, states, rng.get()))
    }
}

/// A uniformly random action among those legal in the first of `states` (any action when
/// there is none).
#[inline]
fn random_legal<P: Pomdp>(model: &P, states: &[P::State], rng: &mut SiteRng) -> usize {
    let a = rng.random_range(0..model.num_actions());
    match states.first() {
        Some(s) => legal_or_redraw(model, s, a, rng),
        None => a,
    }
}

/// The model's [`Pomdp::default_action`] hook, random (among legal actions, as
/// [`RandomPolicy`]) where it returns `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModelPolicy;

impl<P: Pomdp> RolloutPolicy<P> for ModelPolicy {
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        let rng = rng.get();
        match model.default_action(states, rng) {
            Some(a) => {
                crate::pomdp::check_action(model, a)?;
                Ok(a)
            }
            None => Ok(random_legal(model, states, rng)),
        }
    }
}

/// The MDP-optimal action of the mode (most frequent) state of the particles (the C++
/// `ModeStatePolicy` with MDP actions, "MODE-MDP"). Ties go as in the C++ code: the mode is the
/// first state, in particle order, whose count exceeds every count before it, so among
/// equally frequent states the one that reached that count first. (Breaking ties by state
/// index instead makes the mode of a belief whose particles are all distinct the lowest-indexed
/// state, whatever the belief: at Tag's start that is one corner in most searches.)
#[derive(Debug, Clone)]
pub struct ModeMdpPolicy {
    solution: Arc<MdpSolution>,
    /// Per state: the call that last counted it (high 32 bits) and its count in that call (low
    /// 32 bits). A count from an earlier call reads as 0, so no call resets the table.
    counts: Vec<u64>,
    /// This call's stamp (never 0, which the table starts with).
    call: u32,
}

impl ModeMdpPolicy {
    /// Uses an MDP solution of the model.
    pub fn new(solution: Arc<MdpSolution>) -> Self {
        let n = solution.values.len();
        Self {
            solution,
            counts: vec![0; n],
            call: 0,
        }
    }
}

impl ModeMdpPolicy {
    /// [`Error::InvalidConfig`] unless the solution has a state for each of `model`'s (its
    /// discount does not matter: any policy's return is a lower bound).
    fn check_states<P: FinitePomdp>(&self, model: &P) -> Result<()> {
        if self.counts.len() != model.num_states() {
            return Err(Error::InvalidConfig {
                param: "ModeMdpPolicy",
                reason: format!(
                    "the MDP solution has {} states but the model has {}: solve the MDP of the \
                     model the planner plans with",
                    self.counts.len(),
                    model.num_states()
                ),
            });
        }
        Ok(())
    }
}

impl<P: FinitePomdp> RolloutPolicy<P> for ModeMdpPolicy {
    fn prepare(&mut self, model: &P, _setup: &BoundSetup) -> Result<()> {
        self.check_states(model)
    }

    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        _rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        // Kept in every call (one comparison): the tables below are indexed by state.
        self.check_states(model)?;
        if states.len() == 1 {
            return Ok(self.solution.policy[model.index_of(&states[0])?] as usize);
        }
        self.call = self.call.wrapping_add(1);
        if self.call == 0 {
            // Once in 2³² calls: forget every stamp, so that none can match again.
            self.counts.fill(0);
            self.call = 1;
        }
        let stamp = u64::from(self.call) << 32;
        let (mut best_count, mut mode) = (0u64, 0usize);
        for s in states {
            let i = model.index_of(s)?;
            let e = self.counts[i];
            // A count of this call, or 0 (no branch: the stamp decides which).
            let c = if e & !0xffff_ffff == stamp {
                e & 0xffff_ffff
            } else {
                0
            } + 1;
            self.counts[i] = stamp | c;
            if c > best_count {
                best_count = c;
                mode = i;
            }
        }
        Ok(self.solution.policy[mode] as usize)
    }
}

/// A rollout group: particles `start..start + len` of a level, reached by action `last`;
/// `entry` is its own entry in the rollout's [`ChildBounds`] or, below the levels listed there,
/// its deepest ancestor's ([`NO_ENTRY`] at the first level, or when nothing is listed).
#[derive(Debug, Clone, Copy)]
struct Group {
    start: u32,
    len: u32,
    last: Option<usize>,
    entry: u32,
}

/// "No entry" in a rollout's [`ChildBounds`].
const NO_ENTRY: u32 = u32::MAX;

/// How many levels of a rollout's groups [`LowerBound::value_with_children`] lists: the
/// node's children, grandchildren and great-grandchildren. (A node whose bound came from its
/// parent's list gets its own children's from the same list; one level reused 13% of the
/// particles a Tag search rolls out at its expansions, three 18%.)
pub(crate) const CHILD_LEVELS: usize = 3;

/// What a rollout's [`ChildBounds`] need beside their public entries while they are built:
/// per entry, its parent entry ([`NO_ENTRY`] for the node's children), its level (1 for the
/// node's children), and its particles left when the rollout stops at depth D.
#[derive(Debug, Clone, Default)]
struct Entries {
    parent: Vec<u32>,
    level: Vec<u32>,
    stop_counts: Vec<u32>,
}

impl Entries {
    fn clear(&mut self) {
        self.parent.clear();
        self.level.clear();
    }

    /// Room for `n` entries.
    fn reserve(&mut self, n: usize) {
        for v in [&mut self.parent, &mut self.level, &mut self.stop_counts] {
            v.reserve(n.saturating_sub(v.len()));
        }
    }

    /// A new entry of `level` under `parent`: a group of `len` particles seeing `obs`, valued
    /// as a rollout that has not stepped yet (no reward, the trivial bound's action).
    #[inline]
    fn push<O>(
        &mut self,
        out: &mut ChildBounds<O>,
        parent: u32,
        level: usize,
        obs: O,
        len: u32,
        worst_action: usize,
    ) -> u32 {
        out.nodes.push(ChildBound {
            obs,
            len,
            bound: ValuedAction {
                action: worst_action,
                value: 0.0,
            },
            first_child: 0,
            n_children: 0,
        });
        self.parent.push(parent);
        self.level.push(crate::cast::id32(level));
        crate::cast::id32(out.nodes.len() - 1)
    }

    /// Records the entries from `first` on as the children of `parent` (the node's own
    /// children when `parent` is [`NO_ENTRY`]).
    fn close<O>(out: &mut ChildBounds<O>, parent: u32, first: usize) {
        let n = crate::cast::id32(out.nodes.len() - first);
        match out.nodes.get_mut(parent as usize) {
            Some(p) => (p.first_child, p.n_children) = (crate::cast::id32(first), n),
            None => out.top = n,
        }
    }

    /// Credits a step of the group whose entry is `entry` (action `a` at level `steps`,
    /// reward sum `rsum`) to that entry's own rollout and to its ancestors'.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn credit<O>(
        &self,
        out: &mut ChildBounds<O>,
        entry: u32,
        steps: usize,
        a: usize,
        disc: &[f64; CHILD_LEVELS + 1],
        w: f64,
        rsum: f64,
    ) {
        let mut e = entry;
        while e != NO_ENTRY {
            let level = self.level[e as usize] as usize;
            let bound = &mut out.nodes[e as usize].bound;
            if level == steps {
                bound.action = a;
            }
            bound.value += disc[level] * w * rsum;
            e = self.parent[e as usize];
        }
    }

    /// Adds to each entry's value the trivial bound of its particles still in `groups` when
    /// the rollout stops at depth D, as a rollout of its own does (γ^(level − j)·w·n·floor).
    fn add_floor<O>(
        &mut self,
        out: &mut ChildBounds<O>,
        groups: &[Group],
        disc: &[f64; CHILD_LEVELS + 1],
        w: f64,
        floor: f64,
    ) {
        self.stop_counts.clear();
        self.stop_counts.resize(out.nodes.len(), 0);
        for g in groups {
            let mut e = g.entry;
            while e != NO_ENTRY {
                self.stop_counts[e as usize] += g.len;
                e = self.parent[e as usize];
            }
        }
        for ((node, &n), &level) in out.nodes.iter_mut().zip(&self.stop_counts).zip(&self.level) {
            if n > 0 {
                node.bound.value += disc[level as usize] * w * f64::from(n) * floor;
            }
        }
    }
}

/// The default-policy lower bound: a **belief-level branching rollout** as in the C++ code.
///
/// At every rollout node the policy picks one action for the whole particle set; every
/// particle is stepped with its scenario's stream at that depth; the survivors are split by
/// observation and each branch continues, until depth D (or `max_len` steps), where the
/// trivial lower bound is added. The value is exactly the default policy's weighted
/// discounted return on these scenarios, hence a lower bound on the optimum of the DESPOT.
///
/// When the search's time budget runs out mid-rollout, the remaining particles get the
/// trivial bound at once (still a valid lower bound), so a search overruns by at most one
/// level of one rollout.
///
/// A rollout's levels after the first are its node's children's rollouts under its first
/// action: [`LowerBound::value_with_children`] lists those children's values (and theirs, three
/// levels deep), each summed as a rollout of its own would sum it, and DESPOT then does not
/// roll those children out again.
#[derive(Debug, Clone)]
pub struct DefaultPolicyLowerBound<Pol, S, O> {
    /// The rollout policy.
    pub policy: Pol,
    /// The most rollout steps (the C++ `--max-policy-simlen`); `None`: until depth D.
    pub max_len: Option<usize>,
    cur_states: Vec<S>,
    cur_ids: Vec<u32>,
    cur_groups: Vec<Group>,
    next_states: Vec<S>,
    next_ids: Vec<u32>,
    next_groups: Vec<Group>,
    stepper: ParticleStepper<S, O>,
    /// What the rollout's [`ChildBounds`] need while they are built.
    entries: Entries,
}

impl<Pol, S, O> DefaultPolicyLowerBound<Pol, S, O> {
    /// Rollouts of `policy` to the search depth.
    pub fn new(policy: Pol) -> Self {
        Self {
            policy,
            max_len: None,
            cur_states: Vec::new(),
            cur_ids: Vec::new(),
            cur_groups: Vec::new(),
            next_states: Vec::new(),
            next_ids: Vec::new(),
            next_groups: Vec::new(),
            stepper: ParticleStepper::default(),
            entries: Entries::default(),
        }
    }
}

impl<P, Pol> LowerBound<P> for DefaultPolicyLowerBound<Pol, P::State, P::Obs>
where
    P: Pomdp,
    Pol: RolloutPolicy<P>,
{
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        self.policy.prepare(model, setup)?;
        // Room for K particles per level, the most a rollout holds (`reserve` counts from
        // the length).
        for v in [&mut self.cur_states, &mut self.next_states] {
            v.reserve(setup.scenarios.saturating_sub(v.len()));
        }
        for v in [&mut self.cur_ids, &mut self.next_ids] {
            v.reserve(setup.scenarios.saturating_sub(v.len()));
        }
        // A level holds at most K groups, so a rollout lists at most CHILD_LEVELS · K entries.
        self.entries
            .reserve(setup.scenarios.saturating_mul(CHILD_LEVELS));
        Ok(())
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<ValuedAction> {
        self.rollout(model, states, ids, ctx, None)
    }

    /// The rollout's levels after the first are exactly its children's rollouts (the same
    /// particles in the same order, the same streams, depths and last action), so each group of
    /// the first three levels also sums its own rollout, in the order a rollout of
    /// its own adds the terms: a few additions per group. Not with `max_len` (a child's own
    /// rollout would go one step deeper), nor when the time budget cut the rollout short.
    fn value_with_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> Result<ValuedAction> {
        children.clear();
        if self.max_len.is_some() {
            return self.rollout(model, states, ids, ctx, None);
        }
        self.rollout(model, states, ids, ctx, Some(children))
    }
}

impl<Pol, S: Clone, O: Copy + Eq + std::hash::Hash> DefaultPolicyLowerBound<Pol, S, O> {
    /// The rollout of [`LowerBound::value`], listing its first levels' groups in `out` when
    /// given (see [`LowerBound::value_with_children`]).
    fn rollout<P>(
        &mut self,
        model: &P,
        states: &[S],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        mut out: Option<&mut ChildBounds<O>>,
    ) -> Result<ValuedAction>
    where
        P: Pomdp<State = S, Obs = O>,
        Pol: RolloutPolicy<P>,
    {
        let worst = model.best_worst_action();
        let floor = forever(worst.value, ctx.discount);
        let w = ctx.weight;
        self.cur_states.clear();
        self.cur_states.extend_from_slice(states);
        self.cur_ids.clear();
        self.cur_ids.extend_from_slice(ids);
        self.cur_groups.clear();
        self.entries.clear();
        if !states.is_empty() {
            self.cur_groups.push(Group {
                start: 0,
                len: crate::cast::id32(states.len()),
                last: ctx.last_action,
                entry: NO_ENTRY,
            });
        }
        let mut first_action = None;
        let mut value = 0.0;
        let mut disc = 1.0;
        // `entry_disc[j]`: the discount of the own rollouts of the level-j entries (γ^(level − j),
        // multiplied up as a rollout of their own does).
        let mut entry_disc = [1.0; CHILD_LEVELS + 1];
        let mut depth = ctx.depth;
        let mut steps = 0;
        while !self.cur_groups.is_empty() {
            let at_depth = depth >= ctx.search_depth;
            let stop = at_depth || self.max_len.is_some_and(|m| steps >= m) || ctx.expired();
            if stop {
                value += disc * w * self.cur_states.len() as f64 * floor;
                if let Some(out) = out.as_deref_mut() {
                    if at_depth {
                        self.entries
                            .add_floor(out, &self.cur_groups, &entry_disc, w, floor);
                    } else {
                        out.clear();
                    }
                }
                break;
            }
            self.next_states.clear();
            self.next_ids.clear();
            self.next_groups.clear();
            // This level's groups get entries of their own (level `steps + 1`).
            let listed = out.is_some() && steps < CHILD_LEVELS;
            for gi in 0..self.cur_groups.len() {
                let Group {
                    start,
                    len,
                    last,
                    entry,
                } = self.cur_groups[gi];
                let range = start as usize..(start + len) as usize;
                let mut prng = ctx.lazy_policy_stream(self.cur_ids[range.start], depth);
                let a = self.policy.action(
                    model,
                    &self.cur_states[range.clone()],
                    depth,
                    last,
                    &mut prng,
                )?;
                crate::pomdp::check_action(model, a)?;
                first_action.get_or_insert(a);
                let rsum = self.stepper.step(
                    model,
                    &self.cur_states[range.clone()],
                    &self.cur_ids[range],
                    a,
                    depth,
                    |id| ctx.stream(id, depth),
                )?;
                ctx.count_steps(len as usize);
                value += disc * w * rsum;
                if let Some(out) = out.as_deref_mut() {
                    self.entries
                        .credit(out, entry, steps, a, &entry_disc, w, rsum);
                }
                let (next_groups, mut start) = (&mut self.next_groups, self.next_states.len());
                let entries = &mut self.entries;
                let mut new_entries = if listed { out.as_deref_mut() } else { None };
                let first_new = new_entries.as_ref().map_or(0, |o| o.nodes.len());
                self.stepper
                    .split_into(&mut self.next_states, &mut self.next_ids, |obs, len| {
                        let child_entry = match new_entries.as_deref_mut() {
                            Some(o) => entries.push(o, entry, steps + 1, obs, len, worst.action),
                            None => entry,
                        };
                        next_groups.push(Group {
                            start: crate::cast::id32(start),
                            len,
                            last: Some(a),
                            entry: child_entry,
                        });
                        start += len as usize;
                    });
                if let Some(o) = new_entries {
                    Entries::close(o, entry, first_new);
                }
            }
            std::mem::swap(&mut self.cur_states, &mut self.next_states);
            std::mem::swap(&mut self.cur_ids, &mut self.next_ids);
            std::mem::swap(&mut self.cur_groups, &mut self.next_groups);
            disc *= ctx.discount;
            // The entries of levels 1..=steps have taken a step of their own.
            for d in entry_disc.iter_mut().take(steps + 1).skip(1) {
                *d *= ctx.discount;
            }
            depth += 1;
            steps += 1;
        }
        let action = first_action.unwrap_or(worst.action);
        Ok(ValuedAction { action, value })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand::{RngExt, SeedableRng};

    use super::{LazyRng, ModeMdpPolicy, RolloutPolicy};
    use crate::models::tag::{Tag, TagState};
    use crate::pomdp::{FinitePomdp, MdpSolution};
    use crate::rng::SiteRng;

    #[test]
    fn a_rollout_cut_short_by_the_deadline_lists_no_children() {
        use super::{BoundCtx, ChildBounds, DefaultPolicyLowerBound, LowerBound};
        let tag = Tag::new();
        let mdp = Arc::new(crate::pomdp::solve_mdp(&tag, 1e-9, 100_000).unwrap());
        let mut bound = DefaultPolicyLowerBound::new(ModeMdpPolicy::new(mdp));
        let states: Vec<TagState> = (0..20)
            .map(|i| TagState {
                rob: i,
                opp: 20 - i,
            })
            .collect();
        let ids: Vec<u32> = (0..20).collect();
        let mut list = ChildBounds::default();
        let ctx = BoundCtx::new(0, 90, 0.95, 0.05, 3);
        bound
            .value_with_children(&tag, &states, &ids, &ctx, &mut list)
            .unwrap();
        assert!(!list.children().is_empty());
        // A deadline already passed: the trivial bound at once, and no list.
        let ctx = BoundCtx {
            deadline: Some(std::time::Instant::now()),
            ..ctx
        };
        let v = bound
            .value_with_children(&tag, &states, &ids, &ctx, &mut list)
            .unwrap();
        assert!(list.children().is_empty() && list.nodes.is_empty());
        let floor =
            crate::pomdp::model::forever(crate::pomdp::Pomdp::best_worst_action(&tag).value, 0.95);
        assert!((v.value - 0.05 * 20.0 * floor).abs() < 1e-9, "{}", v.value);
    }

    /// The C++ rule written plainly: the first state, in particle order, whose count exceeds
    /// every count before it.
    fn reference_mode(tag: &Tag, states: &[TagState]) -> usize {
        let mut counts = vec![0u32; tag.num_states()];
        let (mut best, mut mode) = (0, 0);
        for s in states {
            let i = tag.index_of(s).unwrap();
            counts[i] += 1;
            if counts[i] > best {
                (best, mode) = (counts[i], i);
            }
        }
        mode
    }

    #[test]
    fn the_mode_of_each_call_is_its_own_across_the_stamp_wrap() {
        // A "solution" whose action is the state's index, so the action names the mode.
        let tag = Tag::new();
        let n = tag.num_states();
        let solution = MdpSolution {
            discount: 0.95,
            values: vec![0.0; n],
            policy: (0..n as u32).collect(),
            iterations: 0,
            residual: 0.0,
        };
        let mut policy = ModeMdpPolicy::new(Arc::new(solution));
        let mut rng = SiteRng::seed_from_u64(5);
        let mut own = SiteRng::seed_from_u64(6);
        let cells = tag.floor().num_cells() as u8;
        for call in 0..400 {
            if call == 200 {
                // Two calls before the stamp wraps: counts left by the earlier calls must
                // not leak into the later ones.
                policy.call = u32::MAX - 1;
            }
            // Few distinct states, so counts repeat and ties are common.
            let len = rng.random_range(1..40);
            let states: Vec<TagState> = (0..len)
                .map(|_| TagState {
                    rob: rng.random_range(0..3.min(cells)),
                    opp: rng.random_range(0..4.min(cells)),
                })
                .collect();
            let got = policy
                .action(&tag, &states, 0, None, &mut LazyRng::from_rng(&mut own))
                .unwrap();
            assert_eq!(
                got,
                reference_mode(&tag, &states),
                "call {call}: {states:?}"
            );
        }
    }
}
