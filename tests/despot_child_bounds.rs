//! A rollout's children: `LowerBound::value_with_children` lists, for the node's children
//! under its default action (and their children under theirs, to a few levels), exactly what
//! `value` returns for them; DESPOT takes those lower bounds instead of rolling the children
//! out again, and every tree stays what it was without them.

use cardespot::models::tag::{LaserTag, Tag, TagState};
use cardespot::models::tiger::Tiger;
use cardespot::planner::{
    BoundCtx, BoundSetup, Budget, ChildBounds, DefaultPolicyLowerBound, Despot, DespotConfig,
    LowerBound, MdpUpperBound, ModeMdpPolicy, RandomPolicy, SearchStats, UpperBound,
};
use cardespot::pomdp::{ParticleBelief, Pomdp, ValuedAction, solve_mdp};

/// A lower bound that only has `value`: the trait's default `value_with_children` lists no
/// children, so a search evaluates every child itself.
#[derive(Debug, Clone)]
struct ValueOnly<L>(L);

impl<P: Pomdp, L: LowerBound<P>> LowerBound<P> for ValueOnly<L> {
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> cardespot::Result<()> {
        self.0.prepare(model, setup)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> cardespot::Result<ValuedAction> {
        self.0.value(model, states, ids, ctx)
    }
}

fn strip(s: SearchStats) -> SearchStats {
    SearchStats {
        elapsed: Default::default(),
        ..s
    }
}

/// Searches `belief` with `lower` and with `ValueOnly(lower)` at several seeds and budgets:
/// the same statistics and the same nodes, bit for bit.
fn same_trees<P, L, U>(model: &P, belief: &ParticleBelief<P::State>, lower: L, upper: U)
where
    P: Pomdp,
    L: LowerBound<P> + Clone,
    U: UpperBound<P> + Clone,
{
    for (trials, seed) in [(1, 3), (30, 4), (150, 5)] {
        let cfg = DespotConfig {
            scenarios: 200,
            budget: Budget::Trials(trials),
            ..DespotConfig::default()
        };
        let mut reusing = Despot::new(cfg, lower.clone(), upper.clone()).unwrap();
        let mut plain = Despot::new(cfg, ValueOnly(lower.clone()), upper.clone()).unwrap();
        let a = strip(reusing.search(model, belief, seed).unwrap());
        let b = strip(plain.search(model, belief, seed).unwrap());
        // Past the root's first expansion, some children's bounds come from the rollouts.
        assert_eq!(b.reused_lower_bounds, 0);
        assert!(a.reused_lower_bounds > 0, "{trials} trials, seed {seed}");
        let a = SearchStats {
            reused_lower_bounds: 0,
            ..a
        };
        assert_eq!(a, b, "{trials} trials, seed {seed}");
        assert!(
            reusing.nodes().eq(plain.nodes()),
            "{trials} trials, seed {seed}"
        );
    }
}

#[test]
fn tag_trees_are_the_same_with_the_listed_children() {
    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    same_trees(&tag, &belief, bounds.lower, bounds.upper);
}

#[test]
fn laser_tag_trees_are_the_same_with_the_listed_children() {
    let m = LaserTag::new();
    let bounds = m.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(m.initial_belief()).unwrap();
    same_trees(&m, &belief, bounds.lower, bounds.upper);
}

#[test]
fn tiger_trees_are_the_same_with_random_rollouts() {
    let tiger = Tiger::default();
    let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let upper = MdpUpperBound::new(&tiger).unwrap();
    same_trees(
        &tiger,
        &belief,
        DefaultPolicyLowerBound::new(RandomPolicy),
        upper,
    );
}

/// A child: its observation, its particles' states and scenarios.
type Child<P> = (<P as Pomdp>::Obs, Vec<<P as Pomdp>::State>, Vec<u32>);

/// The survivors of `states` stepped with `a` at `depth`, grouped by observation in order of
/// first appearance: the children a search creates.
fn children_of<P: Pomdp>(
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
    listed: &[cardespot::planner::ChildBound<u8>],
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
