//! POMCP (Silver & Veness, NIPS 2010): Monte Carlo tree search over histories, behind the
//! same [`Planner`] interface as [`Despot`](crate::planner::Despot).
//!
//! - **Simulations.** Each simulation draws a root state from the belief and descends the
//!   tree, choosing at every history node the [legal](Pomdp::legal) action with the largest
//!   UCB1 score Q(h, a) + c·√(ln(N(h) + 1) / N(h, a)), untried actions first in index order
//!   (the C++ POMCP's rule); a node met for the first time is expanded and valued by a
//!   rollout of the [`RolloutPolicy`] (default [`ModelPolicy`]: the model's
//!   [`default_action`](Pomdp::default_action), else uniformly random legal actions) to the
//!   search depth. Returns are backed up as running means.
//! - **Randomness.** Simulation *i* of a search with seed `seed` draws everything — its root
//!   state, its steps, its rollout — from `crate::rng::stream(seed, SIMULATION, i)`: with a
//!   simulation budget a search is a function of its seed.
//! - **The root action** is the visited legal action with the largest Q (lowest index on
//!   ties).
//! - **Tree reuse.** When told the action taken and the observation received
//!   ([`Planner::observe`]), the planner keeps the subtree below them (compacted into a fresh
//!   arena) and searches on from its statistics ([`PomcpConfig::reuse_tree`]).
//! - **Beliefs.** By default the root's states are drawn from the belief the driver passes
//!   ([`RootBelief::Given`]): the driver's filter is the belief. With [`RootBelief::Own`] the
//!   planner keeps POMCP's own particle belief — the states its simulations carried to the new
//!   root — and **reinvigorates** it when too few arrived, by stepping states of the previous
//!   root with the action taken and weighing them by the observation's likelihood.
//!
//! Where it differs from the C++ POMCP of the DESPOT code (AdaCompNUS/despot): that one
//! rebuilds the tree at every step by default and keeps a separate particle filter; it has
//! no legal-action hook outside its `Prior` class and no reinvigoration.

pub(super) mod config;
mod tree;

use std::time::{Duration, Instant};

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::bounds::{BoundSetup, LazyRng, ModelPolicy, RolloutPolicy};
use crate::planner::config::check_actions;
use crate::planner::step::checked_step;
use crate::pomdp::{ParticleBelief, PlanInfo, Planner, Pomdp, check_action, legal_actions_into};
use crate::rng::{Stream, stream};

pub use config::{
    Exploration, MAX_OWN_PARTICLES, MAX_REINVIGORATION_STEPS, PomcpConfig, RootBelief,
};
use tree::{NONE, Tree};

use crate::rng::keys::{
    POMCP_OWN_START as OWN_START, POMCP_REINVIGORATE as REINVIGORATE,
    POMCP_SIMULATION as SIMULATION,
};

/// What one POMCP search did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PomcpStats {
    /// The action chosen.
    pub action: usize,
    /// Simulations run.
    pub simulations: u64,
    /// The chosen action's Q(h, a): the mean simulated return.
    pub value: f64,
    /// N(h) at the root after the search, reused visits included.
    pub root_visits: u64,
    /// N(h) at the root before the search: the visits the reused subtree brought.
    pub reused_visits: u64,
    /// History nodes in the tree.
    pub history_nodes: usize,
    /// Action nodes in the tree.
    pub action_nodes: usize,
    /// The deepest tree node a simulation reached.
    pub max_depth: usize,
    /// States at the root (the passed belief's particles, or the own belief's).
    pub root_particles: usize,
    /// Wall time of the search.
    pub elapsed: Duration,
}

/// The POMCP planner, generic over the model and its rollout policy.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Pomcp, PomcpConfig};
/// use cardespot::pomdp::{ParticleBelief, Pomdp};
///
/// let tiger = Tiger::default();
/// let mut planner = Pomcp::new(PomcpConfig { budget: Budget::Trials(5000), ..Default::default() })?;
/// let belief = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// let stats = planner.search(&tiger, &belief, 7)?;
/// assert_eq!(stats.action, Tiger::LISTEN); // at an even belief, listen first
/// assert_eq!(stats.simulations, 5000);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug)]
pub struct Pomcp<P: Pomdp, R = ModelPolicy> {
    config: PomcpConfig,
    rollout: R,
    tree: Tree<P::Obs>,
    /// Whether the tree's root is the history of the next search (set by `observe`).
    root_is_current: bool,
    /// The own belief's root states (with [`RootBelief::Own`]).
    own: Vec<P::State>,
    /// The previous root's states, for reinvigoration.
    previous: Vec<P::State>,
    /// States simulations carried to the root's grandchildren: (node, state).
    carried: Vec<(u32, P::State)>,
    /// The step told by `observe` that the own belief has not yet been reinvigorated for.
    pending: Option<(usize, P::Obs)>,
    /// Steps told since the last reset.
    steps: usize,
    /// The cumulative weights of the passed belief.
    cumulative: Vec<f64>,
    /// Whether each action is legal at the root.
    root_legal: Vec<bool>,
    legal_scratch: Vec<usize>,
    /// The current simulation's path: (action node, history node, reward).
    path: Vec<(u32, u32, f64)>,
    last: Option<PomcpStats>,
}

/// A copy of the planner as it stands: its configuration, rollout policy, tree and own
/// belief (a fresh copy per worker in [`evaluate_in`](crate::pomdp::evaluate_in): build once
/// with `?`, then `|| planner.clone()`).
impl<P: Pomdp, R: Clone> Clone for Pomcp<P, R> {
    fn clone(&self) -> Self {
        Pomcp {
            config: self.config,
            rollout: self.rollout.clone(),
            tree: self.tree.clone(),
            root_is_current: self.root_is_current,
            own: self.own.clone(),
            previous: self.previous.clone(),
            carried: self.carried.clone(),
            pending: self.pending,
            steps: self.steps,
            cumulative: self.cumulative.clone(),
            root_legal: self.root_legal.clone(),
            legal_scratch: self.legal_scratch.clone(),
            path: self.path.clone(),
            last: self.last,
        }
    }
}

impl<P: Pomdp> Pomcp<P, ModelPolicy> {
    /// A planner with `config` whose rollouts follow the model's
    /// [`default_action`](Pomdp::default_action) hook, or random legal actions.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) from [`PomcpConfig::validate`].
    pub fn new(config: PomcpConfig) -> Result<Self, crate::ConfigError> {
        Self::with_rollout(config, ModelPolicy)
    }

    /// [`new`](Self::new) with the model's type given by a value, so that no type annotation
    /// is needed: `Pomcp::for_model(&model, config)`.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn for_model(model: &P, config: PomcpConfig) -> Result<Self, crate::ConfigError> {
        let _ = model;
        Self::new(config)
    }
}

impl<P: Pomdp, R: RolloutPolicy<P>> Pomcp<P, R> {
    /// A planner with `config` and a rollout policy.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) from [`PomcpConfig::validate`].
    pub fn with_rollout(config: PomcpConfig, rollout: R) -> Result<Self, crate::ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            rollout,
            tree: Tree::new(),
            root_is_current: false,
            own: Vec::new(),
            previous: Vec::new(),
            carried: Vec::new(),
            pending: None,
            steps: 0,
            cumulative: Vec::new(),
            root_legal: Vec::new(),
            legal_scratch: Vec::new(),
            path: Vec::new(),
            last: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PomcpConfig {
        &self.config
    }

    /// The statistics of the last search.
    pub fn last_stats(&self) -> Option<&PomcpStats> {
        self.last.as_ref()
    }

    /// The visit count and value of each of the root's action nodes after the last search,
    /// as (action, N(h, a), Q(h, a)).
    pub fn root_actions(&self) -> Vec<(usize, u64, f64)> {
        if self.tree.is_empty() {
            return Vec::new();
        }
        self.tree
            .actions_of(0)
            .map(|q| {
                let a = &self.tree.a[q];
                (a.action as usize, u64::from(a.visits), a.value)
            })
            .collect()
    }

    /// N(h) of the history the root's `action` and `obs` lead to, if a simulation of the last
    /// search reached it: the visits a reused subtree starts the next search with.
    pub fn child_visits(&self, action: usize, obs: &P::Obs) -> Option<u64> {
        if self.tree.is_empty() {
            return None;
        }
        let q = self
            .tree
            .actions_of(0)
            .find(|&q| self.tree.a[q].action as usize == action)?;
        let c = self.tree.find_child(crate::cast::id32(q), *obs)?;
        Some(u64::from(self.tree.h[c as usize].visits))
    }

    /// The own belief's root states ([`RootBelief::Own`]; empty with
    /// [`RootBelief::Given`]). After [`observe`](Planner::observe) they are the states the
    /// last search carried to the new root; the next search reinvigorates them.
    pub fn own_belief(&self) -> &[P::State] {
        &self.own
    }

    /// Searches from `belief` (or the own belief, see [`RootBelief`]) with all randomness
    /// fixed by `seed`.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] for a discount outside (0, 1], a model without actions or an
    /// exploration constant the model's rewards make negative or infinite;
    /// [`Error::BeliefDepleted`] when the own belief has no particle left after
    /// reinvigoration; model errors and [`Error::NonFiniteReward`].
    pub fn search(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<PomcpStats> {
        let t0 = Instant::now();
        let discount = model.discount();
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: format!("the model's discount γ must lie in (0, 1], got {discount}"),
            });
        }
        let n_actions = model.num_actions();
        check_actions(n_actions)?;
        // Rollouts run one particle each.
        let setup = BoundSetup {
            scenarios: 1,
            depth: self.config.depth,
            discount,
        };
        self.rollout.prepare(model, &setup)?;
        let c = match self.config.exploration {
            Exploration::Fixed(c) => c,
            Exploration::FromRewardRange => {
                let c = model.max_reward() - model.best_worst_action().value;
                if !(c >= 0.0 && c.is_finite()) {
                    return Err(Error::InvalidConfig {
                        param: "exploration",
                        reason: format!(
                            "the reward range gives c = max_reward − best_worst_action().value \
                             = {c}; fix the model's reward range or give \
                             `Exploration::Fixed(c)`"
                        ),
                    });
                }
                c
            }
        };
        if !self.root_is_current {
            self.tree.clear();
        }
        self.root_is_current = false;
        self.prepare_root(model, belief, seed)?;
        let root_states: &[P::State] = match self.config.belief {
            RootBelief::Given => belief.states(),
            RootBelief::Own { .. } => &self.own,
        };
        legal_actions_into(model, root_states, &mut self.legal_scratch);
        self.root_legal.clear();
        self.root_legal.resize(n_actions, false);
        for &a in &self.legal_scratch {
            self.root_legal[a] = true;
        }
        if self.tree.h[0].first_q == NONE || self.tree.h[0].n_q as usize != n_actions {
            self.tree.clear();
            self.tree.expand(0, 0..n_actions);
        }
        let reused_visits = u64::from(self.tree.h[0].visits);
        self.carried.clear();

        let cap = self.config.max_simulations.unwrap_or(u64::MAX);
        let mut sims = 0u64;
        let mut max_depth = 0;
        loop {
            if sims >= cap {
                break;
            }
            if !self.config.budget.allows_another(sims, t0.elapsed()) {
                break;
            }
            let mut rng = stream(seed, SIMULATION, sims);
            let s = self.draw_root(belief, &mut rng);
            let d = self.simulate(model, s, &mut rng, c, discount)?;
            max_depth = max_depth.max(d);
            sims += 1;
        }
        let (action, value) = self.best_root_action();
        let stats = PomcpStats {
            action,
            simulations: sims,
            value,
            root_visits: u64::from(self.tree.h[0].visits),
            reused_visits,
            history_nodes: self.tree.h.len(),
            action_nodes: self.tree.a.len(),
            max_depth,
            root_particles: match self.config.belief {
                RootBelief::Given => belief.len(),
                RootBelief::Own { .. } => self.own.len(),
            },
            elapsed: t0.elapsed(),
        };
        self.last = Some(stats);
        Ok(stats)
    }

    /// Sets up the root's states: the passed belief's cumulative weights, or the own belief
    /// (drawn from the passed one at an episode's start, reinvigorated after a step).
    fn prepare_root(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<()> {
        match self.config.belief {
            RootBelief::Given => {
                self.cumulative.clear();
                let mut acc = 0.0;
                self.cumulative.extend(belief.weights().iter().map(|w| {
                    acc += w;
                    acc
                }));
                Ok(())
            }
            RootBelief::Own {
                particles,
                tries_per_particle,
            } => {
                match self.pending.take() {
                    None if self.steps == 0 && self.own.is_empty() => {
                        let mut rng = stream(seed, OWN_START, 0);
                        belief.systematic_sample_into(particles, &mut rng, &mut self.own);
                    }
                    None => {}
                    Some((a, obs)) => {
                        self.reinvigorate(model, a, obs, particles, tries_per_particle, seed)?;
                        if self.own.is_empty() {
                            return Err(Error::BeliefDepleted {
                                step: self.steps.saturating_sub(1),
                                action: a,
                                obs: format!("{obs:?}"),
                            });
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// Tops the own belief up to `particles` states: states of the previous root stepped with
    /// `a` and weighed by the likelihood of `obs`, then resampled by weight.
    fn reinvigorate(
        &mut self,
        model: &P,
        a: usize,
        obs: P::Obs,
        particles: usize,
        tries_per_particle: usize,
        seed: u64,
    ) -> Result<()> {
        let need = particles.saturating_sub(self.own.len());
        if need == 0 || self.previous.is_empty() {
            return Ok(());
        }
        let mut rng = stream(seed, REINVIGORATE, 0);
        let mut found: Vec<(P::State, f64)> = Vec::with_capacity(need);
        let tries = need.saturating_mul(tries_per_particle);
        for _ in 0..tries {
            if found.len() >= need {
                break;
            }
            let s = &self.previous[rng.random_range(0..self.previous.len())];
            if let Some((next, w)) = model.weighted_step(s, a, obs, &mut rng)?
                && w > 0.0
                && w.is_finite()
            {
                found.push((next, w));
            }
        }
        if found.is_empty() {
            return Ok(());
        }
        let fresh = ParticleBelief::from_weighted(found)?;
        let mut drawn = Vec::with_capacity(need);
        fresh.systematic_sample_into(need, &mut rng, &mut drawn);
        self.own.append(&mut drawn);
        Ok(())
    }

    /// A root state for one simulation.
    #[inline]
    fn draw_root(&self, belief: &ParticleBelief<P::State>, rng: &mut Stream) -> P::State {
        match self.config.belief {
            RootBelief::Given => {
                let total = self.cumulative.last().copied().unwrap_or(1.0);
                let u = rng.random::<f64>() * total;
                let i = self
                    .cumulative
                    .partition_point(|&c| c <= u)
                    .min(belief.len() - 1);
                belief.states()[i].clone()
            }
            RootBelief::Own { .. } => self.own[rng.random_range(0..self.own.len())].clone(),
        }
    }

    /// One simulation from root state `s`; returns the depth of the tree node it stopped at.
    fn simulate(
        &mut self,
        model: &P,
        mut s: P::State,
        rng: &mut Stream,
        c: f64,
        discount: f64,
    ) -> Result<usize> {
        let depth = self.config.depth;
        let own = matches!(self.config.belief, RootBelief::Own { .. });
        self.path.clear();
        let mut v = 0u32;
        let mut d = 0usize;
        let mut last_action = None;
        let leaf = loop {
            if d >= depth {
                break 0.0;
            }
            if self.tree.h[v as usize].first_q == NONE {
                self.tree.expand(v, 0..model.num_actions());
                break self.rollout(model, s, d, last_action, rng, discount)?;
            }
            let q = self.select(model, v, &s, d == 0, c);
            let a = self.tree.a[q as usize].action as usize;
            last_action = Some(a);
            let out = checked_step(model, &s, a, rng, d)?;
            self.path.push((q, v, out.reward));
            if out.terminal {
                break 0.0;
            }
            let child = self.tree.child(q, out.obs);
            if own && d == 0 {
                self.carried.push((child, out.next.clone()));
            }
            s = out.next;
            v = child;
            d += 1;
        };
        let mut ret = leaf;
        for &(q, v, r) in self.path.iter().rev() {
            ret = r + discount * ret;
            let an = &mut self.tree.a[q as usize];
            an.visits += 1;
            an.value += (ret - an.value) / f64::from(an.visits);
            self.tree.h[v as usize].visits += 1;
        }
        Ok(d)
    }

    /// UCB1 over the legal actions of `v` (at the root: legal in every root state; deeper:
    /// legal in the simulated state `s`), untried ones first; all actions if none is legal.
    #[inline]
    fn select(&self, model: &P, v: u32, s: &P::State, at_root: bool, c: f64) -> u32 {
        let ln_n = f64::from(self.tree.h[v as usize].visits + 1).ln();
        let qs = self.tree.actions_of(v);
        let legal = |a: usize| {
            if at_root {
                self.root_legal[a]
            } else {
                model.legal(s, a)
            }
        };
        let best = self.ucb(qs.clone(), ln_n, c, legal);
        if best != NONE {
            return best;
        }
        // No legal action in `s`: the model's rule is empty here, so every action is.
        self.ucb(qs, ln_n, c, |_| true)
    }

    /// The action node among `qs` whose action `allowed` admits with the largest UCB1 score
    /// (an untried one at once); `NONE` if `allowed` admits none.
    #[inline]
    fn ucb(
        &self,
        qs: std::ops::Range<usize>,
        ln_n: f64,
        c: f64,
        allowed: impl Fn(usize) -> bool,
    ) -> u32 {
        let mut best = NONE;
        let mut best_ub = f64::NEG_INFINITY;
        for q in qs {
            let an = &self.tree.a[q];
            if !allowed(an.action as usize) {
                continue;
            }
            if an.visits == 0 {
                return crate::cast::id32(q);
            }
            let ub = an.value + c * (ln_n / f64::from(an.visits)).sqrt();
            if ub > best_ub {
                best_ub = ub;
                best = crate::cast::id32(q);
            }
        }
        best
    }

    /// The rollout value of `s` at depth `d`: the discounted return of the rollout policy to
    /// the search depth.
    fn rollout(
        &mut self,
        model: &P,
        mut s: P::State,
        d: usize,
        mut last_action: Option<usize>,
        rng: &mut Stream,
        discount: f64,
    ) -> Result<f64> {
        let mut ret = 0.0;
        let mut disc = 1.0;
        for depth in d..self.config.depth {
            let a = self.rollout.action(
                model,
                std::slice::from_ref(&s),
                depth,
                last_action,
                &mut LazyRng::from_rng(rng),
            )?;
            check_action(model, a)?;
            last_action = Some(a);
            let out = checked_step(model, &s, a, rng, depth)?;
            ret += disc * out.reward;
            if out.terminal {
                break;
            }
            disc *= discount;
            s = out.next;
        }
        Ok(ret)
    }

    /// The visited legal root action with the largest Q, lowest index on ties; the first
    /// legal action if none was visited.
    fn best_root_action(&self) -> (usize, f64) {
        let mut best: Option<(usize, f64)> = None;
        for q in self.tree.actions_of(0) {
            let an = &self.tree.a[q];
            let a = an.action as usize;
            if an.visits == 0 || !self.root_legal[a] {
                continue;
            }
            if best.is_none_or(|(_, v)| an.value > v) {
                best = Some((a, an.value));
            }
        }
        best.unwrap_or_else(|| {
            let a = self.root_legal.iter().position(|&l| l).unwrap_or(0);
            (a, f64::NAN)
        })
    }
}

impl<P: Pomdp, R: RolloutPolicy<P>> Planner<P> for Pomcp<P, R> {
    fn plan(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<PlanInfo> {
        let s = self.search(model, belief, seed)?;
        Ok(PlanInfo {
            action: s.action,
            trials: s.simulations,
            elapsed: s.elapsed,
            // Not counted.
            model_steps: 0,
        })
    }

    fn reset(&mut self) {
        self.tree.clear();
        self.root_is_current = false;
        self.own.clear();
        self.previous.clear();
        self.carried.clear();
        self.pending = None;
        self.steps = 0;
    }

    fn observe(&mut self, action: usize, obs: &P::Obs) {
        self.steps += 1;
        let child = if self.tree.is_empty() {
            None
        } else {
            self.tree
                .actions_of(0)
                .find(|&q| self.tree.a[q].action as usize == action)
                .and_then(|q| self.tree.find_child(crate::cast::id32(q), *obs))
        };
        if let RootBelief::Own { .. } = self.config.belief {
            self.previous.clear();
            std::mem::swap(&mut self.previous, &mut self.own);
            if let Some(c) = child {
                self.own.extend(
                    self.carried
                        .iter()
                        .filter(|(n, _)| *n == c)
                        .map(|(_, s)| s.clone()),
                );
            }
            self.carried.clear();
            self.pending = Some((action, *obs));
        }
        match child {
            Some(c) if self.config.reuse_tree => {
                self.tree.reroot(c);
                self.root_is_current = true;
            }
            _ => self.root_is_current = false,
        }
    }
}
