//! The search: simulations from root states drawn from the belief, each descending by UCB1
//! over the (widened) actions and following or opening observation branches by progressive
//! widening, adding its successor to the weighted belief of every branch it passes; a new
//! branch is valued by a rollout; returns are backed up as running means.

use std::time::Instant;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::bounds::RolloutPolicy;
use crate::planner::pomcp::check_search_model;
use crate::planner::pomcpow::{LeafValue, Pomcpow, PomcpowStats, RootAction};
use crate::planner::step::{
    checked_scored_step, checked_step, cumulative_into, draw_cumulative, rollout_return,
};
use crate::pomdp::{ParticleBelief, Pomdp, legal_actions_into};
use crate::rng::keys::POMCPOW_SIMULATION as SIMULATION;
use crate::rng::{Stream, stream};

/// A model whose `scored_step` did not make the step `step` made from the same stream.
#[cold]
fn not_replayed<P: Pomdp>(s: &P::State, a: usize, first: &P::Obs, again: &P::Obs) -> Error {
    Error::InvalidQuery(format!(
        "from {s:?} with action {a} the model's step showed {first:?} and its scored_step, \
         from the same random stream, {again:?} (or ended the episode): scored_step must make \
         the same draws as step (call step, then weigh the reading)"
    ))
}

impl<P: Pomdp, R: RolloutPolicy<P>> Pomcpow<P, R> {
    /// Checks `model` against the configuration and the rollout policy (what
    /// [`search`](Self::search) checks first): its discount, its actions and the exploration
    /// constant c.
    ///
    /// # Errors
    /// As [`search`](Self::search)'s [`Error::InvalidConfig`].
    pub(super) fn check_model(&mut self, model: &P) -> Result<(f64, f64)> {
        check_search_model(
            model,
            &mut self.rollout,
            self.config.depth,
            self.config.exploration,
        )
    }

    /// Searches from `belief` with all randomness fixed by `seed`.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] for a discount outside (0, 1], a model without actions or an
    /// exploration constant the model's rewards make negative or infinite; model errors,
    /// [`Error::NonFiniteReward`], and [`Error::InvalidQuery`] for a NaN, infinite or
    /// negative likelihood.
    pub fn search(
        &mut self,
        model: &P,
        belief: &ParticleBelief<P::State>,
        seed: u64,
    ) -> Result<PomcpowStats> {
        let t0 = Instant::now();
        let (discount, c) = self.check_model(model)?;
        let n_actions = model.num_actions();
        cumulative_into(belief.weights(), &mut self.cumulative);
        legal_actions_into(model, belief.states(), &mut self.legal_scratch);
        self.root_legal.clear();
        self.root_legal.resize(n_actions, false);
        for &a in &self.legal_scratch {
            self.root_legal[a] = true;
        }
        self.tree.reset();
        // The tree's visit counts are 32-bit, and every simulation visits the root.
        let cap = self
            .config
            .max_simulations
            .unwrap_or(u64::MAX)
            .min(u64::from(u32::MAX));
        let mut sims = 0u64;
        let mut max_depth = 0;
        let mut steps = 0u64;
        let mut stopped = false;
        while sims < cap && self.config.budget.allows_another(sims, t0.elapsed()) {
            if self.tree.particles >= self.config.max_particles {
                stopped = true;
                break;
            }
            let mut rng = stream(seed, SIMULATION, sims);
            let s = belief.states()[draw_cumulative(&self.cumulative, &mut rng)].clone();
            let (d, n) = self.simulate(model, s, &mut rng, c, discount)?;
            max_depth = max_depth.max(d);
            steps += n;
            sims += 1;
        }
        let (action, value) = self.best_root_action();
        let stats = PomcpowStats {
            action,
            simulations: sims,
            value,
            belief_nodes: self.tree.nb,
            action_nodes: self.tree.na,
            particles: self.tree.particles,
            max_depth,
            stopped_at_particle_limit: stopped,
            model_steps: steps,
            elapsed: t0.elapsed(),
        };
        self.last = Some(stats);
        Ok(stats)
    }

    /// One simulation from root state `s`: the depth of the tree node it stopped at and the
    /// model steps it took.
    fn simulate(
        &mut self,
        model: &P,
        mut s: P::State,
        rng: &mut Stream,
        c: f64,
        discount: f64,
    ) -> Result<(usize, u64)> {
        let depth = self.config.depth;
        let widening = self.config.observation_widening;
        self.path.clear();
        let mut h = 0u32;
        let mut d = 0usize;
        let mut steps = 0u64;
        let leaf = loop {
            if d >= depth {
                break 0.0;
            }
            let q = self.select(model, h, &s, d == 0, c, rng);
            let a = self.tree.a[q as usize].action as usize;
            let an = &self.tree.a[q as usize];
            let child = if widening.allows(an.children.len(), an.visits) {
                // A step of its own; its observation opens a branch or joins an equal one.
                let mut replay = rng.clone();
                let out = checked_step(model, &s, a, rng, d)?;
                steps += 1;
                if out.terminal {
                    self.path.push((q, h, out.reward));
                    break 0.0;
                }
                let found = if self.config.merge_equal_observations {
                    self.tree.find_child(q, out.obs)
                } else {
                    None
                };
                let child = found.unwrap_or_else(|| {
                    let c = self.tree.new_belief(Some(out.obs));
                    self.tree.a[q as usize].children.push(c);
                    c
                });
                self.tree.a[q as usize].generated.push(child);
                // The same step again, from the same draws, for its reading's likelihood.
                let (again, like) = checked_scored_step(model, &s, a, out.obs, &mut replay, d)?;
                if again.terminal || again.obs != out.obs {
                    return Err(not_replayed::<P>(&s, a, &out.obs, &again.obs));
                }
                steps += 1;
                self.tree
                    .push_particle(child, out.next.clone(), out.reward, like);
                if found.is_none() {
                    self.path.push((q, h, out.reward));
                    break self.leaf(model, out.next, d + 1, a, rng, discount)?;
                }
                child
            } else {
                // Follow a branch, picked as often as it was generated.
                let g = &an.generated;
                let child = g[rng.random_range(0..g.len())];
                let obs = self.tree.b[child as usize]
                    .obs
                    .expect("an observation branch has its observation");
                let (out, like) = checked_scored_step(model, &s, a, obs, rng, d)?;
                steps += 1;
                if out.terminal {
                    self.path.push((q, h, out.reward));
                    break 0.0;
                }
                self.tree.push_particle(child, out.next, out.reward, like);
                child
            };
            let (next, r) = self.tree.draw_particle(child, rng);
            self.path.push((q, h, r));
            s = next;
            h = child;
            d += 1;
        };
        let mut ret = leaf;
        for &(q, h, r) in self.path.iter().rev() {
            ret = r + discount * ret;
            let an = &mut self.tree.a[q as usize];
            an.visits += 1;
            an.value += (ret - an.value) / f64::from(an.visits);
            self.tree.b[h as usize].visits += 1;
        }
        Ok((d, steps))
    }

    /// The value of a new branch's first particle `s` at depth `d`, reached by action `a`: a
    /// rollout to the search depth, or the state's fully observed value whatever the depth
    /// (as POMCPOW.jl's `FOValue`).
    fn leaf(
        &mut self,
        model: &P,
        s: P::State,
        d: usize,
        a: usize,
        rng: &mut Stream,
        discount: f64,
    ) -> Result<f64> {
        match self.config.leaf_value {
            LeafValue::Rollout => {
                let depth = self.config.depth;
                rollout_return(
                    &mut self.rollout,
                    model,
                    s,
                    d,
                    depth,
                    Some(a),
                    rng,
                    discount,
                )
            }
            LeafValue::FullyObserved => {
                let Some(v) = model.state_upper_bound(&s) else {
                    return Err(Error::InvalidConfig {
                        param: "leaf_value",
                        reason: format!(
                            "LeafValue::FullyObserved values a leaf by the model's \
                             state_upper_bound, and the model gives none at {s:?}: implement \
                             it (the value of the state were it observed) or use \
                             LeafValue::Rollout"
                        ),
                    });
                };
                if !v.is_finite() {
                    return Err(Error::NonFiniteBound {
                        bound: "state_upper_bound (a POMCPOW leaf value)",
                        depth: d,
                        value: v,
                    });
                }
                Ok(v)
            }
        }
    }

    /// The action node to take at belief node `h` (simulated state `s`): first the node's
    /// actions are widened (all legal ones at once, or one more by action widening), then
    /// UCB1 over the legal ones, untried first.
    fn select(
        &mut self,
        model: &P,
        h: u32,
        s: &P::State,
        at_root: bool,
        c: f64,
        rng: &mut Stream,
    ) -> u32 {
        let n_actions = model.num_actions();
        let legal = |a: usize| {
            if at_root {
                self.root_legal[a]
            } else {
                model.legal(s, a)
            }
        };
        let node = &self.tree.b[h as usize];
        match self.config.action_widening {
            None if node.actions.is_empty() => {
                for a in 0..n_actions {
                    self.tree.new_action(h, a);
                }
            }
            None => {}
            Some(w) if w.allows(node.actions.len(), node.visits) => {
                // One more action, uniformly among the untried legal ones (all untried ones
                // when none is legal).
                let tried = |a: usize| {
                    node.actions
                        .iter()
                        .any(|&q| self.tree.a[q as usize].action as usize == a)
                };
                let mut n_legal = (0..n_actions).filter(|&a| !tried(a) && legal(a)).count();
                let any_legal = n_legal > 0 || (0..n_actions).any(|a| legal(a) && tried(a));
                if !any_legal {
                    n_legal = (0..n_actions).filter(|&a| !tried(a)).count();
                }
                if n_legal > 0 {
                    let k = rng.random_range(0..n_legal);
                    let a = (0..n_actions)
                        .filter(|&a| !tried(a) && (!any_legal || legal(a)))
                        .nth(k)
                        .expect("k counts the untried actions");
                    self.tree.new_action(h, a);
                }
            }
            Some(_) => {}
        }
        let node = &self.tree.b[h as usize];
        let ln_n = f64::from(node.visits + 1).ln();
        let best = self.ucb(h, ln_n, c, |a| {
            if at_root {
                self.root_legal[a]
            } else {
                model.legal(s, a)
            }
        });
        if let Some(q) = best {
            return q;
        }
        // No legal action among the node's: every action is.
        self.ucb(h, ln_n, c, |_| true)
            .expect("a belief node has at least one action")
    }

    /// The action node of `h` whose action `allowed` admits with the largest UCB1 score (an
    /// untried one at once).
    #[inline]
    fn ucb(&self, h: u32, ln_n: f64, c: f64, allowed: impl Fn(usize) -> bool) -> Option<u32> {
        let mut best = None;
        let mut best_ub = f64::NEG_INFINITY;
        for &q in &self.tree.b[h as usize].actions {
            let an = &self.tree.a[q as usize];
            if !allowed(an.action as usize) {
                continue;
            }
            if an.visits == 0 {
                return Some(q);
            }
            let ub = an.value + c * (ln_n / f64::from(an.visits)).sqrt();
            if ub > best_ub {
                best_ub = ub;
                best = Some(q);
            }
        }
        best
    }

    /// The visited legal root action with the largest Q (or the most visits, then the largest
    /// Q), lowest index on ties; the first legal action if none was visited.
    fn best_root_action(&self) -> (usize, f64) {
        let mut best: Option<(usize, u32, f64)> = None;
        for &q in &self.tree.b[0].actions {
            let an = &self.tree.a[q as usize];
            let a = an.action as usize;
            if an.visits == 0 || !self.root_legal[a] {
                continue;
            }
            let better = match best {
                None => true,
                Some((b, n, v)) => match self.config.root_action {
                    RootAction::BestValue => an.value > v || (an.value == v && a < b),
                    RootAction::MostVisited => {
                        an.visits > n
                            || (an.visits == n && (an.value > v || an.value == v && a < b))
                    }
                },
            };
            if better {
                best = Some((a, an.visits, an.value));
            }
        }
        best.map_or_else(
            || {
                let a = self.root_legal.iter().position(|&l| l).unwrap_or(0);
                (a, f64::NAN)
            },
            |(a, _, v)| (a, v),
        )
    }
}
