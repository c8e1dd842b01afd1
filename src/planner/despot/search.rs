//! The search: K scenarios from the belief, trials that descend by the upper bound and the
//! weighted excess uncertainty, expansion of every legal action of a leaf with the bounds of
//! its new children, and the root action.

use std::cell::Cell;
use std::time::Instant;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::bounds::{
    BoundCtx, BoundSetup, CHILD_LEVELS, ChildBound, LowerBound, SearchLink, UpperBound,
};
use crate::planner::config::{Budget, CrossedBounds, check_actions};
use crate::planner::despot::tree::{BeliefId, Tree};
use crate::planner::despot::{Despot, SearchStats};
use crate::pomdp::{ParticleBelief, Pomdp, legal_actions_into, legal_in_all};
use crate::rng::keys::DESPOT_SCENARIOS;
use crate::rng::stream;

/// Where the particles of a node whose bounds are computed are.
#[derive(Debug, Clone, Copy)]
enum ParticleSource {
    /// In the arena (the root).
    Arena,
    /// In the expansion's scratch buffer, from this index (a new child).
    Scratch(usize),
}

impl<P, L, U> Despot<P, L, U>
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    L: LowerBound<P>,
    U: UpperBound<P>,
{
    /// Checks `model` and the bounds against the configuration before a search (the model's
    /// discount in (0, 1), at least one action, the memory limit, each bound's
    /// [`prepare`](LowerBound::prepare)), and tabulates γ^d for the model's discount.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming what does not fit.
    pub(super) fn prepare(&mut self, model: &P) -> Result<()> {
        let discount = model.discount();
        if !(discount > 0.0 && discount < 1.0) {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: format!(
                    "the model's discount γ must lie strictly between 0 and 1, got {discount}"
                ),
            });
        }
        check_actions(model.num_actions())?;
        self.config.check_memory(std::mem::size_of::<P::State>())?;
        let setup = BoundSetup {
            scenarios: self.config.scenarios,
            depth: self.config.depth,
            discount,
        };
        self.lower.prepare(model, &setup)?;
        self.upper.prepare(model, &setup)?;
        // The most entries a rollout lists (see `DefaultPolicyLowerBound`): CHILD_LEVELS levels
        // of at most K groups.
        let entries = self.config.scenarios.saturating_mul(CHILD_LEVELS);
        let nodes = &mut self.new_child_bounds.nodes;
        nodes.reserve(entries.saturating_sub(nodes.len()));
        if discount.to_bits() != self.discount.to_bits() {
            self.discount = discount;
            self.discounts = (0..=self.config.depth)
                .map(|d| discount.powi(crate::cast::exponent(d)))
                .collect();
        }
        Ok(())
    }

    /// Searches from `belief` with all randomness fixed by `seed`, and returns the statistics
    /// (the chosen action is `stats.action`).
    ///
    /// # Errors
    /// [`Error::NonFiniteReward`] when the model's step returns a NaN or infinite reward,
    /// [`Error::NonFiniteBound`] when a bound does, [`Error::CrossedBounds`] with
    /// [`CrossedBounds::Refuse`], [`Error::InvalidConfig`] for a model without actions, with a
    /// discount outside (0, 1), or whose K states would not fit `memory_limit`, and bound
    /// errors.
    pub fn search(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<SearchStats> {
        let t0 = Instant::now();
        let k = self.config.scenarios;
        self.prepare(model)?;
        self.seed = seed;
        self.policy_seed = crate::planner::bounds::policy_seed(seed);
        self.deadline = match self.config.budget {
            Budget::Time(t) => Some(t0 + t),
            Budget::Trials(_) => None,
        };
        self.tree.clear(self.config.lambda);
        self.crossed = 0;
        self.reused = 0;
        self.model_steps = 0;
        self.states.clear();
        self.ids.clear();
        // The scenario streams (the C++ code's K × D `RandomStreams`, derived on demand).
        self.streams.prepare(seed, k, self.config.depth);
        // K scenarios by systematic resampling, then shuffled (as the C++ code does).
        let mut rng = stream(seed, DESPOT_SCENARIOS, 0);
        belief.systematic_sample_into(k, &mut rng, &mut self.sample);
        for i in (1..k).rev() {
            let j = rng.random_range(0..=i);
            self.sample.swap(i, j);
        }
        self.states.append(&mut self.sample);
        self.ids.extend(0..crate::cast::id32(k));
        let root = self.tree.push_root(crate::cast::id32(k));
        self.child_bounds.clear();
        self.init_bounds(model, root, ParticleSource::Arena, None)?;

        let mut trials = 0u64;
        let mut max_trial_depth = 0;
        let cap = self.config.max_trials.unwrap_or(u64::MAX);
        loop {
            if self.tree[root].gap() <= self.config.epsilon0 || trials >= cap {
                break;
            }
            if !self.config.budget.allows_another(trials, t0.elapsed()) {
                break;
            }
            let leaf = self.trial(model)?;
            max_trial_depth = max_trial_depth.max(self.tree[leaf].depth as usize);
            self.tree.backup(leaf);
            trials += 1;
        }
        let (action, used_default, action_lower) = self.optimal_action(model);
        let root = &self.tree[root];
        let stats = SearchStats {
            action,
            used_default,
            trials,
            vnodes: self.tree.beliefs().len(),
            qnodes: self.tree.actions().len(),
            max_trial_depth,
            tree_depth: self.tree.depth(),
            elapsed: t0.elapsed(),
            root_lower: root.lower,
            root_upper: root.upper,
            root_default: root.default_value,
            action_lower,
            bounds_crossed: self.crossed,
            reused_lower_bounds: self.reused,
            model_steps: self.model_steps,
        };
        self.last = Some(stats);
        Ok(stats)
    }

    /// The root action: the best lower bound among expanded actions (lowest index on ties),
    /// or the default policy's action when the root is a leaf or the default is better.
    fn optimal_action(&self, model: &P) -> (usize, bool, f64) {
        let root = &self.tree[BeliefId::ROOT];
        let particles = &self.states[root.particles()];
        let default_action = root.default_action as usize;
        let default_legal = legal_in_all(model, particles, default_action);
        let Some(best) = self.tree.best_lower_action(BeliefId::ROOT) else {
            if default_legal {
                return (default_action, true, root.default_value);
            }
            // An unexpanded root whose default action is illegal: the first legal action.
            let mut legal = Vec::new();
            legal_actions_into(model, particles, &mut legal);
            return (legal[0], true, root.default_value);
        };
        let q = &self.tree[best];
        if root.default_value > q.lower && default_legal {
            (default_action, true, root.default_value)
        } else {
            (q.action as usize, false, q.lower)
        }
    }

    /// Initialises the bounds of the fresh node `v` from its particles; its lower bound is
    /// `known` when its parent's rollout gave it, and is evaluated (with its children's, kept
    /// for its expansion) otherwise.
    fn init_bounds(
        &mut self,
        model: &P,
        v: BeliefId,
        at: ParticleSource,
        known: Option<ChildBound<P::Obs>>,
    ) -> Result<()> {
        let node = &self.tree[v];
        let depth = node.depth as usize;
        let (states, ids) = match at {
            ParticleSource::Arena => {
                let r = node.particles();
                (&self.states[r.clone()], &self.ids[r])
            }
            ParticleSource::Scratch(s) => {
                let r = s..s + node.len as usize;
                (&self.child_states[r.clone()], &self.child_ids[r])
            }
        };
        let last_action = node.parent().map(|q| self.tree[q].action as usize);
        let steps = Cell::new(0);
        let ctx = BoundCtx {
            depth,
            search_depth: self.config.depth,
            discount: self.discount,
            weight: 1.0 / self.config.scenarios as f64,
            last_action,
            search: SearchLink {
                seed: self.seed,
                policy_seed: Some(self.policy_seed),
                deadline: self.deadline,
                streams: Some(&self.streams),
                steps: Some(&steps),
            },
        };
        let lb = match known {
            Some(b) => {
                self.reused += 1;
                b.bound
            }
            // The built-in rollout lists its descendants' bounds on the way; any other bound
            // is simply evaluated.
            None => self.lower.value_listing_children(
                model,
                states,
                ids,
                &ctx,
                &mut self.new_child_bounds,
            )?,
        };
        if !lb.value.is_finite() {
            return Err(Error::NonFiniteBound {
                bound: "lower bound",
                depth,
                value: lb.value,
            });
        }
        let ub = self.upper.value(model, states, ids, &ctx)?;
        self.model_steps += steps.get();
        if !ub.is_finite() {
            return Err(Error::NonFiniteBound {
                bound: "upper bound",
                depth,
                value: ub,
            });
        }
        let disc = self.discounts[depth];
        let lambda = self.config.lambda;
        let node = &mut self.tree[v];
        node.default_value = disc * lb.value;
        node.default_action = crate::cast::id32(lb.action);
        match known {
            // Its children's bounds, if listed, are in the same list.
            Some(b) => (node.child_bounds, node.n_child_bounds) = (b.first_child, b.n_children),
            None => {
                // The rollout's list joins the search's, its indices shifted to match.
                let base = crate::cast::id32(self.child_bounds.len());
                let new = &self.new_child_bounds;
                node.child_bounds = base;
                node.n_child_bounds = new.top.min(crate::cast::id32(new.nodes.len()));
                self.child_bounds
                    .extend(new.nodes.iter().map(|b| ChildBound {
                        first_child: b.first_child.saturating_add(base),
                        ..*b
                    }));
            }
        }
        node.lower = node.default_value;
        node.util = disc * ub;
        node.upper = disc * ub - lambda;
        let tolerance = 1e-9 * (1.0 + node.default_value.abs());
        if node.util < node.default_value - tolerance {
            if self.config.crossed_bounds == CrossedBounds::Refuse {
                return Err(Error::CrossedBounds {
                    depth,
                    lower: node.default_value,
                    upper: node.util,
                });
            }
            self.crossed += 1;
        }
        if node.upper < node.lower || depth + 1 >= self.config.depth {
            node.upper = node.lower;
        }
        Ok(())
    }

    /// Expands every legal action of leaf `v` (those legal in all its particles).
    fn expand(&mut self, model: &P, v: BeliefId) -> Result<()> {
        self.materialise(model, v)?;
        let depth = self.tree[v].depth as usize;
        let particles = self.tree[v].particles();
        let disc = self.discounts[depth];
        let w = 1.0 / self.config.scenarios as f64;
        let lambda = self.config.lambda;
        legal_actions_into(model, &self.states[particles.clone()], &mut self.legal);
        self.tree.begin_expansion(v, self.legal.len());
        for i in 0..self.legal.len() {
            let a = self.legal[i];
            // The determinisation rule: scenario `id` at depth `depth` uses the same stream
            // whatever the action.
            let streams = &self.streams;
            let rsum = self.stepper.step(
                model,
                &self.states[particles.clone()],
                &self.ids[particles.clone()],
                a,
                depth,
                |id| streams.get(id, depth),
            )?;
            self.model_steps += particles.len() as u64;
            let reward = disc * w * rsum - lambda;
            let q = self.tree.next_action();
            let first_child = self.tree.next_belief();
            // Children's particles go to a scratch buffer for their bounds; a child stores
            // them in the arena only if it is expanded later (`materialise`).
            self.child_states.clear();
            self.child_ids.clear();
            let child_depth = crate::cast::id32(depth) + 1;
            let tree: &mut Tree<P::Obs> = &mut self.tree;
            self.stepper
                .split_into(&mut self.child_states, &mut self.child_ids, |obs, len| {
                    tree.push_belief(q, child_depth, obs, len);
                });
            // The action node comes before its children's bounds: a rollout reads its action.
            self.tree.push_action(v, a, reward, first_child);
            let known = self.known_child_bounds(v, a, first_child);
            let mut offset = 0;
            for (i, c) in (first_child.0..self.tree.next_belief().0).enumerate() {
                let c = BeliefId(c);
                let lb = known.map(|start| self.child_bounds[start + i]);
                self.init_bounds(model, c, ParticleSource::Scratch(offset), lb)?;
                offset += self.tree[c].len as usize;
            }
            self.tree.sum_children(q);
        }
        Ok(())
    }

    /// Where the lower bounds of `v`'s new children under action `a` (the nodes from
    /// `first_child` on) start in `child_bounds`, if they are listed there: `a` is `v`'s
    /// default action, and its children are the listed observation groups, of the same sizes.
    fn known_child_bounds(&self, v: BeliefId, a: usize, first_child: BeliefId) -> Option<usize> {
        let node = &self.tree[v];
        let n = self.tree.next_belief().0 - first_child.0;
        if node.default_action as usize != a || node.n_child_bounds != n || n == 0 {
            return None;
        }
        let start = node.child_bounds as usize;
        let known = self
            .child_bounds
            .get(start..start.checked_add(n as usize)?)?;
        let same = (first_child.0..).zip(known).all(|(c, b)| {
            let c = &self.tree[BeliefId(c)];
            c.obs == Some(b.obs) && c.len == b.len
        });
        same.then_some(start)
    }

    /// Stores the particles of `v` in the arena if they are not there yet, by re-stepping its
    /// parent's particles with its action and keeping those that see its observation: the
    /// streams are fixed, so this reproduces them exactly (in the same order). Only expanded
    /// nodes hold particles, which keeps a search's memory proportional to its trials.
    fn materialise(&mut self, model: &P, v: BeliefId) -> Result<()> {
        let node = &self.tree[v];
        let Some(q) = node.parent() else {
            return Ok(());
        };
        if node.materialised() {
            return Ok(());
        }
        let (obs, len) = (node.obs, node.len as usize);
        let a = self.tree[q].action as usize;
        let parent = &self.tree[self.tree[q].parent()];
        let depth = parent.depth as usize;
        let start = self.states.len();
        self.model_steps += parent.len as u64;
        for k in parent.particles() {
            let id = self.ids[k];
            let mut rng = self.streams.get(id, depth);
            let out = model.step(&self.states[k], a, &mut rng)?;
            if !out.terminal && Some(out.obs) == obs {
                self.states.push(out.next);
                self.ids.push(id);
            }
        }
        if self.states.len() - start != len {
            return Err(Error::InvalidQuery(format!(
                "the model's step is not a function of its random stream: re-stepping the \
                 parent of a node (depth {}, action {a}) gave {} particles with its observation \
                 where the first pass gave {len}; draw every random number of `step` from its \
                 `rng` argument",
                depth + 1,
                self.states.len() - start,
            )));
        }
        self.tree[v].start = crate::cast::id32(start);
        Ok(())
    }

    /// One trial: descend by the upper bound and the weighted excess uncertainty, expanding
    /// leaves, and return the node reached.
    fn trial(&mut self, model: &P) -> Result<BeliefId> {
        let (xi, k) = (self.config.xi, self.config.scenarios);
        let mut cur = BeliefId::ROOT;
        loop {
            self.tree.exploit_blockers(cur);
            if self.tree[cur].gap() <= 0.0 {
                break;
            }
            if !self.tree[cur].expanded() {
                self.expand(model, cur)?;
            }
            let q = self.tree.best_upper_action(cur);
            let Some(next) = self.tree.most_uncertain_child(q, xi, k) else {
                break;
            };
            cur = next;
            if !((self.tree[cur].depth as usize) < self.config.depth
                && self.tree.weu(cur, xi, k) > 0.0)
            {
                break;
            }
        }
        Ok(cur)
    }
}
