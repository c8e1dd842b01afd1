//! The default-policy lower bound: the C++ code's belief-level branching rollout, which also
//! lists its node's descendants' bounds for the search (`children`).

use crate::error::Result;
use crate::planner::bounds::children::{
    CHILD_LEVELS, ChildBounds, Entries, Group, ListsChildren, NO_ENTRY,
};
use crate::planner::bounds::context::{BoundCtx, BoundSetup};
use crate::planner::bounds::traits::{LowerBound, RolloutPolicy};
use crate::planner::step::ParticleStepper;
use crate::pomdp::model::forever;
use crate::pomdp::{Pomdp, ValuedAction};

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
/// action: inside a DESPOT search the rollout also hands over those children's values (and
/// theirs, three levels deep), each summed as a rollout of its own would sum it, and the search
/// then does not roll those children out again (the same tree, fewer model steps).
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
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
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

    #[inline]
    fn value_listing_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> Result<ValuedAction> {
        ListsChildren::value_with_children(self, model, states, ids, ctx, children)
    }
}

impl<P, Pol> ListsChildren<P> for DefaultPolicyLowerBound<Pol, P::State, P::Obs>
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    Pol: RolloutPolicy<P>,
{
    /// Each group of the first three levels also sums its own rollout, in the order a rollout
    /// of its own adds the terms: a few additions per group. Not with `max_len` (a child's own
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
    /// given (see [`ListsChildren::value_with_children`]).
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

    use crate::models::tag::{Tag, TagState};
    use crate::planner::bounds::children::{ChildBounds, ListsChildren};
    use crate::planner::bounds::context::BoundCtx;
    use crate::planner::bounds::policies::ModeMdpPolicy;
    use crate::planner::bounds::rollout::DefaultPolicyLowerBound;

    #[test]
    fn a_rollout_cut_short_by_the_deadline_lists_no_children() {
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
        let mut ctx = ctx;
        ctx.search.deadline = Some(std::time::Instant::now());
        let v = bound
            .value_with_children(&tag, &states, &ids, &ctx, &mut list)
            .unwrap();
        assert!(list.children().is_empty() && list.nodes.is_empty());
        let floor =
            crate::pomdp::model::forever(crate::pomdp::Pomdp::best_worst_action(&tag).value, 0.95);
        assert!((v.value - 0.05 * 20.0 * floor).abs() < 1e-9, "{}", v.value);
    }
}
