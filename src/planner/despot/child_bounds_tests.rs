//! A rollout's children: `ListsChildren::value_with_children` lists, for the node's children
//! under its default action (and their children under theirs, to a few levels), exactly what
//! `value` returns for them; DESPOT takes those lower bounds instead of rolling the children
//! out again, and every tree stays what it was without them. And a search counts its model
//! steps.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::models::rocksample::RockSample;
use crate::models::tag::{LaserTag, Tag, TagState};
use crate::models::tiger::Tiger;
use crate::planner::bounds::children::{ChildBound, ChildBounds, ListsChildren};
use crate::planner::{
    BoundCtx, BoundSetup, Budget, DefaultPolicyLowerBound, Despot, DespotConfig, LowerBound,
    MdpUpperBound, ModeMdpPolicy, RandomPolicy, SearchStats, UpperBound,
};
use crate::pomdp::{ParticleBelief, Pomdp, ValuedAction, solve_mdp};

/// A lower bound that only has `value`, counting its calls: like any bound of a user's own it
/// lists no children, so a search evaluates every child itself.
#[derive(Debug, Clone)]
struct ValueOnly<L>(L, usize);

impl<P: Pomdp<Obs: crate::pomdp::DiscreteObs>, L: LowerBound<P>> LowerBound<P> for ValueOnly<L> {
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> crate::Result<()> {
        self.0.prepare(model, setup)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> crate::Result<ValuedAction> {
        self.1 += 1;
        self.0.value(model, states, ids, ctx)
    }
}

/// The bound itself, counting its evaluations, with its lists as they are or altered.
#[derive(Debug, Clone)]
struct Listing<L> {
    bound: L,
    calls: usize,
    lists: Lists,
}

impl<L> Listing<L> {
    fn new(bound: L, lists: Lists) -> Self {
        Listing {
            bound,
            calls: 0,
            lists,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Lists {
    AsTheyAre,
    /// The node's children only: none of theirs.
    ChildrenOnly,
    /// Indices and sizes scrambled (the search checks a list, it does not trust it).
    Scrambled,
}

impl<P: Pomdp<Obs: crate::pomdp::DiscreteObs>, L: LowerBound<P>> LowerBound<P> for Listing<L> {
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> crate::Result<()> {
        self.bound.prepare(model, setup)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> crate::Result<ValuedAction> {
        self.calls += 1;
        self.bound.value(model, states, ids, ctx)
    }

    fn value_listing_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> crate::Result<ValuedAction> {
        self.calls += 1;
        let v = self
            .bound
            .value_listing_children(model, states, ids, ctx, children)?;
        if self.lists == Lists::ChildrenOnly {
            for c in &mut children.nodes {
                c.n_children = 0;
            }
        }
        if self.lists == Lists::Scrambled {
            let n = children.nodes.len() as u32;
            for (i, c) in children.nodes.iter_mut().enumerate() {
                match (self.calls + i) % 4 {
                    0 => c.first_child = u32::MAX - 1,
                    1 => c.n_children = u32::MAX,
                    2 => (c.first_child, c.n_children) = (n.saturating_sub(1), 5),
                    _ => c.len += 1,
                }
            }
            children.top = [u32::MAX, children.top, children.top + 1][self.calls % 3];
        }
        Ok(v)
    }
}

/// The statistics without what the lists change by design: time, reuse and model steps.
fn strip(s: SearchStats) -> SearchStats {
    SearchStats {
        elapsed: Default::default(),
        reused_lower_bounds: 0,
        model_steps: 0,
        ..s
    }
}

/// Searches `belief` with `lower` and with `ValueOnly(lower)` at several depths, scenario
/// counts, seeds and budgets (two searches per planner, the second reusing its arena): the
/// same statistics and the same nodes, bit for bit, and every bound the first did not evaluate
/// is one it reused. Returns how many it reused.
fn same_trees<P, L, U>(model: &P, belief: &ParticleBelief<P::State>, lower: L, upper: U) -> usize
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    L: LowerBound<P> + Clone,
    U: UpperBound<P> + Clone,
{
    let mut reused = 0;
    for (depth, scenarios) in [(3, 1), (4, 50), (90, 1), (90, 200)] {
        for (trials, seed) in [(1, 3), (30, 4), (150, 5)] {
            let cfg = DespotConfig {
                scenarios,
                depth,
                budget: Budget::Trials(trials),
                ..DespotConfig::default()
            };
            let listing = Listing::new(lower.clone(), Lists::AsTheyAre);
            let mut reusing = Despot::new(cfg, listing, upper.clone()).unwrap();
            let mut plain = Despot::new(cfg, ValueOnly(lower.clone(), 0), upper.clone()).unwrap();
            for seed in [seed, seed + 100] {
                let what = format!("D {depth}, K {scenarios}, {trials} trials, seed {seed}");
                let before = (reusing.lower_bound().calls, plain.lower_bound().1);
                let a = reusing.search(model, belief, seed).unwrap();
                let b = plain.search(model, belief, seed).unwrap();
                assert_eq!(b.reused_lower_bounds, 0);
                assert_eq!(strip(a), strip(b), "{what}");
                assert!(reusing.nodes().eq(plain.nodes()), "{what}");
                // Every bound the reusing search did not evaluate, it took from a list.
                let evaluated = reusing.lower_bound().calls - before.0;
                let plain_evaluated = plain.lower_bound().1 - before.1;
                assert_eq!(plain_evaluated - evaluated, a.reused_lower_bounds, "{what}");
                reused += a.reused_lower_bounds;
            }
        }
    }
    reused
}

#[test]
fn tag_trees_are_the_same_with_the_listed_children() {
    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    assert!(same_trees(&tag, &belief, bounds.lower, bounds.upper) > 0);
}

#[test]
fn a_child_whose_bound_was_listed_takes_its_own_childrens_from_the_list() {
    // The lists go three levels deep: cut to the node's children alone, fewer bounds are reused
    // (a child whose bound came from a list then has no list for its own children).
    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    let cfg = DespotConfig {
        scenarios: 200,
        budget: Budget::Trials(150),
        ..DespotConfig::default()
    };
    let reused = |lists| {
        let listing = Listing::new(bounds.lower.clone(), lists);
        let mut planner = Despot::new(cfg, listing, bounds.upper.clone()).unwrap();
        planner
            .search(&tag, &belief, 5)
            .unwrap()
            .reused_lower_bounds
    };
    let (deep, shallow) = (reused(Lists::AsTheyAre), reused(Lists::ChildrenOnly));
    assert!(shallow > 0 && deep > shallow, "{deep} against {shallow}");
}

#[test]
fn laser_tag_trees_are_the_same_with_the_listed_children() {
    let m = LaserTag::new();
    let bounds = m.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(m.initial_belief()).unwrap();
    assert!(same_trees(&m, &belief, bounds.lower, bounds.upper) > 0);
}

#[test]
fn rock_sample_and_tiger_trees_are_the_same_with_random_rollouts() {
    // RockSample's exit ends episodes: rollouts whose particles leave before depth D.
    let rs = RockSample::new(4, 4).unwrap();
    let belief = ParticleBelief::from_weighted(rs.initial_belief()).unwrap();
    let upper = MdpUpperBound::new(&rs).unwrap();
    let lower = DefaultPolicyLowerBound::new(RandomPolicy);
    assert!(same_trees(&rs, &belief, lower, upper) > 0);
    let tiger = Tiger::default();
    let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let upper = MdpUpperBound::new(&tiger).unwrap();
    let lower = DefaultPolicyLowerBound::new(RandomPolicy);
    assert!(same_trees(&tiger, &belief, lower, upper) > 0);
}

#[test]
fn scrambled_lists_are_checked_not_trusted() {
    // Out-of-range indices and sizes, wrong lengths: the search checks each listed child's
    // observation and size and falls back on evaluating it; no panic, no wrong tree.
    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    for seed in 0..10 {
        let cfg = DespotConfig {
            scenarios: 100,
            depth: 6,
            budget: Budget::Trials(100),
            ..DespotConfig::default()
        };
        let listing = Listing::new(bounds.lower.clone(), Lists::Scrambled);
        let mut scrambled = Despot::new(cfg, listing, bounds.upper.clone()).unwrap();
        let plain_bound = ValueOnly(bounds.lower.clone(), 0);
        let mut plain = Despot::new(cfg, plain_bound, bounds.upper.clone()).unwrap();
        let a = scrambled.search(&tag, &belief, seed).unwrap();
        let b = plain.search(&tag, &belief, seed).unwrap();
        assert_eq!(strip(a), strip(b), "seed {seed}");
        assert!(scrambled.nodes().eq(plain.nodes()), "seed {seed}");
    }
}

/// A child: its observation, its particles' states and scenarios.
type Child<P> = (<P as Pomdp>::Obs, Vec<<P as Pomdp>::State>, Vec<u32>);

/// The survivors of `states` stepped with `a` at `depth`, grouped by observation in order of
/// first appearance: the children a search creates.
fn children_of<P: Pomdp<Obs: crate::pomdp::DiscreteObs>>(
    model: &P,
    states: &[P::State],
    ids: &[u32],
    a: usize,
    ctx: &BoundCtx<'_>,
) -> Vec<Child<P>> {
    let mut groups: Vec<Child<P>> = Vec::new();
    for (s, &id) in states.iter().zip(ids) {
        let out = model.step(s, a, &mut ctx.stream(id, ctx.depth)).unwrap();
        if out.terminal {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == out.obs) {
            Some(g) => {
                g.1.push(out.next);
                g.2.push(id);
            }
            None => groups.push((out.obs, vec![out.next], vec![id])),
        }
    }
    groups
}

/// Checks the listed children of a node (`listed`, from `list`) against fresh evaluations of
/// its children under `action`, recursively; returns the deepest level checked.
#[allow(clippy::too_many_arguments)]
fn check_listed(
    tag: &Tag,
    bound: &mut DefaultPolicyLowerBound<ModeMdpPolicy, TagState, u8>,
    list: &ChildBounds<u8>,
    listed: &[ChildBound<u8>],
    states: &[TagState],
    ids: &[u32],
    action: usize,
    ctx: &BoundCtx<'_>,
    level: usize,
) -> usize {
    if listed.is_empty() {
        return level - 1;
    }
    let children = children_of(tag, states, ids, action, ctx);
    assert_eq!(listed.len(), children.len(), "level {level}");
    let child_ctx = ctx.child(action);
    let mut deepest = level;
    for (entry, (obs, s, i)) in listed.iter().zip(&children) {
        assert_eq!(entry.obs, *obs, "level {level}");
        assert_eq!(entry.len as usize, s.len(), "level {level}");
        // Bit for bit what `value` gives the child.
        let fresh = bound.value(tag, s, i, &child_ctx).unwrap();
        assert_eq!(entry.bound.action, fresh.action, "level {level}");
        assert_eq!(
            entry.bound.value.to_bits(),
            fresh.value.to_bits(),
            "level {level}: {} against {}",
            entry.bound.value,
            fresh.value
        );
        let d = check_listed(
            tag,
            bound,
            list,
            list.children_of(entry),
            s,
            i,
            entry.bound.action,
            &child_ctx,
            level + 1,
        );
        deepest = deepest.max(d);
    }
    deepest
}

#[test]
fn a_rollout_lists_what_its_children_would_roll_out() {
    let tag = Tag::new();
    let mdp = std::sync::Arc::new(solve_mdp(&tag, 1e-9, 100_000).unwrap());
    let mut bound = DefaultPolicyLowerBound::new(ModeMdpPolicy::new(mdp));
    // Every state of the initial belief, and the same belief nearer the search's end (the
    // rollouts then stop at depth D with particles left: the trivial bound's share).
    let states: Vec<TagState> = tag.initial_belief().into_iter().map(|(s, _)| s).collect();
    let ids: Vec<u32> = (0..states.len() as u32).collect();
    for (depth, search_depth) in [(0, 90), (0, 6), (3, 5)] {
        let w = 1.0 / states.len() as f64;
        let ctx = BoundCtx::new(depth, search_depth, tag.discount(), w, 11).after_action(2);
        let mut list = ChildBounds::default();
        let own = bound
            .value_with_children(&tag, &states, &ids, &ctx, &mut list)
            .unwrap();
        let plain = bound.value(&tag, &states, &ids, &ctx).unwrap();
        assert_eq!(own.action, plain.action);
        assert_eq!(own.value.to_bits(), plain.value.to_bits());
        let deepest = check_listed(
            &tag,
            &mut bound,
            &list,
            list.children(),
            &states,
            &ids,
            own.action,
            &ctx,
            1,
        );
        // Three levels listed, unless the search's depth comes first.
        let levels = 3.min(search_depth - depth);
        assert_eq!(deepest, levels, "depth {depth} of {search_depth}");
    }
    // With a cap on the rollout's length a child's own rollout would go deeper: none listed.
    bound.max_len = Some(10);
    let ctx = BoundCtx::new(0, 90, tag.discount(), 1e-3, 11);
    let mut list = ChildBounds::default();
    bound
        .value_with_children(&tag, &states, &ids, &ctx, &mut list)
        .unwrap();
    assert!(list.children().is_empty());
}

/// Tiger, counting its steps.
struct CountedTiger {
    tiger: Tiger,
    steps: AtomicU64,
}

impl Pomdp for CountedTiger {
    type State = <Tiger as Pomdp>::State;
    type Obs = <Tiger as Pomdp>::Obs;

    fn num_actions(&self) -> usize {
        self.tiger.num_actions()
    }

    fn discount(&self) -> f64 {
        self.tiger.discount()
    }

    fn step(
        &self,
        s: &Self::State,
        a: usize,
        rng: &mut crate::rng::Stream,
    ) -> crate::Result<crate::pomdp::Step<Self::State, Self::Obs>> {
        self.steps.fetch_add(1, Ordering::Relaxed);
        self.tiger.step(s, a, rng)
    }

    fn initial_belief(&self) -> Vec<(Self::State, f64)> {
        self.tiger.initial_belief()
    }

    fn max_reward(&self) -> f64 {
        self.tiger.max_reward()
    }

    fn best_worst_action(&self) -> ValuedAction {
        self.tiger.best_worst_action()
    }
}

/// A search's statistics and the steps `model` saw during it.
fn counted(model: &CountedTiger, search: impl FnOnce() -> SearchStats) -> (SearchStats, u64) {
    model.steps.store(0, Ordering::Relaxed);
    let stats = search();
    (stats, model.steps.load(Ordering::Relaxed))
}

#[test]
fn a_search_counts_every_model_step_it_takes() {
    // Expansions, the re-stepping of expanded nodes and the rollouts: the count the search
    // reports is the number of calls the model saw, with its lists and without.
    let model = CountedTiger {
        tiger: Tiger::default(),
        steps: AtomicU64::new(0),
    };
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    for trials in [1, 20, 300] {
        let cfg = DespotConfig {
            scenarios: 100,
            budget: Budget::Trials(trials),
            ..DespotConfig::default()
        };
        let upper = crate::planner::TrivialUpperBound;
        let lower = DefaultPolicyLowerBound::new(RandomPolicy);
        let mut reusing = Despot::new(cfg, lower.clone(), upper).unwrap();
        let mut plain = Despot::new(cfg, ValueOnly(lower, 0), upper).unwrap();
        let (a, seen) = counted(&model, || reusing.search(&model, &belief, 9).unwrap());
        assert_eq!(a.model_steps, seen, "{trials} trials");
        let (b, seen) = counted(&model, || plain.search(&model, &belief, 9).unwrap());
        assert_eq!(b.model_steps, seen, "{trials} trials");
        // The listed children's rollouts are steps the reusing search did not take again.
        assert!(a.model_steps > 0);
        assert!(a.reused_lower_bounds == 0 || a.model_steps < b.model_steps);
    }
}
