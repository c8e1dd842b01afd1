//! The children's bounds a rollout computes on its way, handed to the search so that it does
//! not roll those children out again.
//!
//! A default-policy rollout's levels after its first are exactly the rollouts of its node's
//! children under its first action (the same particles in the same order, the same streams,
//! depths and last action). The built-in rollout ([`DefaultPolicyLowerBound`]) therefore also
//! sums each group of its first [`CHILD_LEVELS`] levels on its own, in the order a rollout of
//! its own would add the terms (so each value is bit for bit the same), and lists them here;
//! DESPOT takes a listed child's bound after checking its observation and size. The listing is
//! crate-private ([`ListsChildren`]): the public [`LowerBound`] is `prepare` and `value`, and a
//! bound of one's own is simply evaluated at every node.
//!
//! [`DefaultPolicyLowerBound`]: crate::planner::DefaultPolicyLowerBound
//! [`LowerBound`]: crate::planner::LowerBound

use crate::error::Result;
use crate::planner::bounds::context::BoundCtx;
use crate::pomdp::{Pomdp, ValuedAction};

/// A lower bound that can list its descendants' bounds (the built-in rollout only; the trait
/// is unnameable outside the crate, so the search's use of it stays an internal speed-up).
pub(crate) trait ListsChildren<P: Pomdp> {
    /// [`LowerBound::value`](crate::planner::LowerBound::value), and what `value` would return
    /// for the node's children under the action it returns (and for their children under
    /// theirs, and so on), as the bound computes those on the way.
    ///
    /// On return `children` is empty, or its first `top` entries hold one entry
    /// per observation group of the survivors of `states` stepped with the returned action at
    /// `ctx.depth` on the scenario streams, in order of first appearance (as the planner splits
    /// them), each with exactly the [`ValuedAction`] that `value` returns for that group's
    /// particles at depth `ctx.depth + 1` after that action; an entry's own children (if any
    /// are listed) are the same for its group. With a time budget, a listed value is a whole
    /// rollout where one of the child's own might have been cut short by the deadline (a lower
    /// bound all the same).
    ///
    /// # Errors
    /// As `value`.
    fn value_with_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> Result<ValuedAction>;
}

/// The lower bound of one descendant of an evaluated node (see
/// [`ListsChildren::value_with_children`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChildBound<O> {
    /// The observation on the edge into it.
    pub(crate) obs: O,
    /// How many particles it has.
    pub(crate) len: u32,
    /// What [`LowerBound::value`](crate::planner::LowerBound::value) returns for it.
    pub(crate) bound: ValuedAction,
    /// Its own children under `bound.action`: `nodes[first_child..first_child + n_children]`
    /// of the same [`ChildBounds`] (none listed: not known).
    pub(crate) first_child: u32,
    /// How many of its children are listed.
    pub(crate) n_children: u32,
}

/// The lower bounds of a node's descendants along its default policy, from
/// [`ListsChildren::value_with_children`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChildBounds<O> {
    /// Every listed descendant; the node's own children are the first [`top`](Self::top).
    pub(crate) nodes: Vec<ChildBound<O>>,
    /// How many of `nodes` are the node's children.
    pub(crate) top: u32,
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
    pub(crate) fn clear(&mut self) {
        self.nodes.clear();
        self.top = 0;
    }

    /// The node's children (empty when not known).
    #[cfg(test)]
    pub(crate) fn children(&self) -> &[ChildBound<O>] {
        self.nodes.get(..self.top as usize).unwrap_or(&[])
    }

    /// The listed children of `child` (empty when not known, or out of range).
    #[cfg(test)]
    pub(crate) fn children_of(&self, child: &ChildBound<O>) -> &[ChildBound<O>] {
        let start = child.first_child as usize;
        self.nodes
            .get(start..start + child.n_children as usize)
            .unwrap_or(&[])
    }
}

/// A rollout group: particles `start..start + len` of a level, reached by action `last`;
/// `entry` is its own entry in the rollout's [`ChildBounds`] or, below the levels listed there,
/// its deepest ancestor's ([`NO_ENTRY`] at the first level, or when nothing is listed).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Group {
    pub(crate) start: u32,
    pub(crate) len: u32,
    pub(crate) last: Option<usize>,
    pub(crate) entry: u32,
}

/// "No entry" in a rollout's [`ChildBounds`].
pub(crate) const NO_ENTRY: u32 = u32::MAX;

/// How many levels of a rollout's groups [`ListsChildren::value_with_children`] lists: the
/// node's children, grandchildren and great-grandchildren (a node whose bound came from its
/// parent's list gets its own children's from the same list; `docs/performance.md` has what
/// each level saves).
pub(crate) const CHILD_LEVELS: usize = 3;

/// What a rollout's [`ChildBounds`] need beside their public entries while they are built:
/// per entry, its parent entry ([`NO_ENTRY`] for the node's children), its level (1 for the
/// node's children), and its particles left when the rollout stops at depth D.
#[derive(Debug, Clone, Default)]
pub(crate) struct Entries {
    parent: Vec<u32>,
    level: Vec<u32>,
    stop_counts: Vec<u32>,
}

impl Entries {
    pub(crate) fn clear(&mut self) {
        self.parent.clear();
        self.level.clear();
    }

    /// Room for `n` entries.
    pub(crate) fn reserve(&mut self, n: usize) {
        for v in [&mut self.parent, &mut self.level, &mut self.stop_counts] {
            v.reserve(n.saturating_sub(v.len()));
        }
    }

    /// A new entry of `level` under `parent`: a group of `len` particles seeing `obs`, valued
    /// as a rollout that has not stepped yet (no reward, the trivial bound's action).
    #[inline]
    pub(crate) fn push<O>(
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
    pub(crate) fn close<O>(out: &mut ChildBounds<O>, parent: u32, first: usize) {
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
    pub(crate) fn credit<O>(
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
    pub(crate) fn add_floor<O>(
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
