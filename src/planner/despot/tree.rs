//! The search tree: an arena of belief and action nodes, and the updates that need no model
//! (backup, blockers, gap closing, the trial's descent rules).
//!
//! Every value is **weighted and discounted to the root** (the C++ code's RWDU): a belief
//! node's bounds are γ^Δ·|Φ_b|/K times its per-scenario bounds, an action node's reward
//! ρ = γ^Δ Σ w r − λ. The tree never evaluates a bound or steps a model; the search does, and
//! writes the bounds of the fresh nodes it creates with [`Tree::push_belief`] and
//! [`Tree::push_action`].

/// The index of a belief node (VNode) in its tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct BeliefId(pub(crate) u32);

/// The index of an action node (QNode) in its tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct ActionId(pub(crate) u32);

/// "No node": the root's parent, an unexpanded node's first action, an unmaterialised node's
/// particles.
const NONE: u32 = u32::MAX;

impl BeliefId {
    /// The root of every search.
    pub(crate) const ROOT: Self = Self(0);

    #[inline]
    fn at(self) -> usize {
        self.0 as usize
    }
}

impl ActionId {
    #[inline]
    fn at(self) -> usize {
        self.0 as usize
    }
}

/// A belief node (VNode): the scenarios that reach it and its bounds.
#[derive(Debug, Clone)]
pub(crate) struct BeliefNode<O> {
    parent: u32,
    /// The depth Δ (the root is 0).
    pub(crate) depth: u32,
    /// The observation on the edge into the node (`None` at the root).
    pub(crate) obs: Option<O>,
    /// Where the node's particles start in the search's particle arena (`NONE` until the node
    /// is expanded: see the search's `materialise`).
    pub(crate) start: u32,
    /// The number of scenarios |Φ_b| reaching the node.
    pub(crate) len: u32,
    /// The lower bound l (monotone: it only rises).
    pub(crate) lower: f64,
    /// The regularised upper bound μ (it only falls, and never below l).
    pub(crate) upper: f64,
    /// The unregularised utility upper bound U, for the blocker test.
    pub(crate) util: f64,
    /// The default policy's value l₀.
    pub(crate) default_value: f64,
    /// The default policy's first action.
    pub(crate) default_action: u32,
    /// Where the lower bounds of the children under `default_action` start in the search's
    /// list of them (see `planner::bounds::children`), and how many there are (0: not
    /// known).
    pub(crate) child_bounds: u32,
    pub(crate) n_child_bounds: u32,
    first_q: u32,
    n_q: u32,
}

/// An action node (QNode).
#[derive(Debug, Clone)]
pub(crate) struct ActionNode {
    parent: u32,
    /// The action.
    pub(crate) action: u32,
    /// ρ(b, a) = γ^Δ Σ w r − λ.
    pub(crate) reward: f64,
    /// ρ plus the children's lower bounds.
    pub(crate) lower: f64,
    /// ρ plus the children's upper bounds.
    pub(crate) upper: f64,
    /// ρ + λ plus the children's utilities.
    pub(crate) util: f64,
    first_child: u32,
    n_children: u32,
}

impl<O> BeliefNode<O> {
    /// A node without bounds or actions yet.
    fn fresh(parent: u32, depth: u32, obs: Option<O>, start: u32, len: u32) -> Self {
        Self {
            parent,
            depth,
            obs,
            start,
            len,
            lower: 0.0,
            upper: 0.0,
            util: 0.0,
            default_value: 0.0,
            default_action: 0,
            child_bounds: 0,
            n_child_bounds: 0,
            first_q: NONE,
            n_q: 0,
        }
    }

    /// The action node above, `None` at the root.
    #[inline]
    pub(crate) fn parent(&self) -> Option<ActionId> {
        (self.parent != NONE).then_some(ActionId(self.parent))
    }

    /// Whether the node's actions were expanded.
    #[inline]
    pub(crate) fn expanded(&self) -> bool {
        self.first_q != NONE
    }

    /// Whether the node's particles are in the search's arena.
    #[inline]
    pub(crate) fn materialised(&self) -> bool {
        self.start != NONE
    }

    /// The node's particles in the search's arena (empty until materialised).
    #[inline]
    pub(crate) fn particles(&self) -> std::ops::Range<usize> {
        if self.materialised() {
            self.start as usize..(self.start + self.len) as usize
        } else {
            0..0
        }
    }

    /// μ − l.
    #[inline]
    pub(crate) fn gap(&self) -> f64 {
        self.upper - self.lower
    }
}

impl ActionNode {
    /// The belief node above.
    #[inline]
    pub(crate) fn parent(&self) -> BeliefId {
        BeliefId(self.parent)
    }

    /// The observation children.
    #[inline]
    pub(crate) fn children(&self) -> impl Iterator<Item = BeliefId> + use<> {
        (self.first_child..self.first_child + self.n_children).map(BeliefId)
    }
}

/// The arena: belief nodes and action nodes in creation order; the children of a node are
/// consecutive. Reused from search to search ([`clear`](Self::clear) keeps the capacity).
#[derive(Debug, Clone)]
pub(crate) struct Tree<O> {
    beliefs: Vec<BeliefNode<O>>,
    actions: Vec<ActionNode>,
    /// λ, the regularisation per action node.
    lambda: f64,
}

impl<O> Default for Tree<O> {
    fn default() -> Self {
        Self {
            beliefs: Vec::new(),
            actions: Vec::new(),
            lambda: 0.0,
        }
    }
}

impl<O> std::ops::Index<BeliefId> for Tree<O> {
    type Output = BeliefNode<O>;
    #[inline]
    fn index(&self, v: BeliefId) -> &BeliefNode<O> {
        &self.beliefs[v.at()]
    }
}

impl<O> std::ops::IndexMut<BeliefId> for Tree<O> {
    #[inline]
    fn index_mut(&mut self, v: BeliefId) -> &mut BeliefNode<O> {
        &mut self.beliefs[v.at()]
    }
}

impl<O> std::ops::Index<ActionId> for Tree<O> {
    type Output = ActionNode;
    #[inline]
    fn index(&self, q: ActionId) -> &ActionNode {
        &self.actions[q.at()]
    }
}

impl<O> Tree<O> {
    /// Forgets every node; the next search regularises by `lambda`.
    pub(crate) fn clear(&mut self, lambda: f64) {
        self.beliefs.clear();
        self.actions.clear();
        self.lambda = lambda;
    }

    /// The belief nodes, in creation order (the root first).
    pub(crate) fn beliefs(&self) -> &[BeliefNode<O>] {
        &self.beliefs
    }

    /// The action nodes, in creation order.
    pub(crate) fn actions(&self) -> &[ActionNode] {
        &self.actions
    }

    /// The root: the first node of an empty tree, with `len` scenarios whose particles start
    /// at 0 in the search's arena.
    pub(crate) fn push_root(&mut self, len: u32) -> BeliefId {
        debug_assert!(self.beliefs.is_empty());
        self.beliefs.push(BeliefNode::fresh(NONE, 0, None, 0, len));
        BeliefId::ROOT
    }

    /// The id the next [`push_action`](Self::push_action) returns.
    #[inline]
    pub(crate) fn next_action(&self) -> ActionId {
        ActionId(crate::cast::id32(self.actions.len()))
    }

    /// The id the next [`push_belief`](Self::push_belief) returns.
    #[inline]
    pub(crate) fn next_belief(&self) -> BeliefId {
        BeliefId(crate::cast::id32(self.beliefs.len()))
    }

    /// Marks `v` expanded with `n` actions, those pushed next.
    pub(crate) fn begin_expansion(&mut self, v: BeliefId, n: usize) {
        let first = self.next_action().0;
        let node = &mut self.beliefs[v.at()];
        node.first_q = first;
        node.n_q = crate::cast::id32(n);
    }

    /// A child of action node `q` (the one [`push_action`](Self::push_action) creates next)
    /// seeing `obs`, reached by `len` scenarios whose particles are not stored yet.
    pub(crate) fn push_belief(&mut self, q: ActionId, depth: u32, obs: O, len: u32) -> BeliefId {
        let id = self.next_belief();
        self.beliefs
            .push(BeliefNode::fresh(q.0, depth, Some(obs), NONE, len));
        id
    }

    /// Action `a` of `v` with reward ρ, whose children are the belief nodes from
    /// `first_child` to the last one pushed. Its bounds are set by
    /// [`sum_children`](Self::sum_children) once the children's are.
    pub(crate) fn push_action(
        &mut self,
        v: BeliefId,
        action: usize,
        reward: f64,
        first_child: BeliefId,
    ) -> ActionId {
        let id = self.next_action();
        let n_children = self.next_belief().0 - first_child.0;
        self.actions.push(ActionNode {
            parent: v.0,
            action: crate::cast::id32(action),
            reward,
            lower: 0.0,
            upper: 0.0,
            util: 0.0,
            first_child: first_child.0,
            n_children,
        });
        id
    }

    /// The first bounds of a new action node `q`: ρ plus its children's lower and upper
    /// bounds (μ ≥ l), and U = ρ + λ plus the children's upper bounds.
    pub(crate) fn sum_children(&mut self, q: ActionId) {
        let node = &self.actions[q.at()];
        let (f, c) = (node.first_child as usize, node.n_children as usize);
        let (mut lo, mut up) = (node.reward, node.reward);
        for c in &self.beliefs[f..f + c] {
            lo += c.lower;
            up += c.upper;
        }
        let node = &mut self.actions[q.at()];
        node.lower = lo;
        node.upper = up.max(lo);
        node.util = up + self.lambda;
    }

    /// The actions of `v` (none when it is a leaf).
    #[inline]
    pub(crate) fn actions_of(&self, v: BeliefId) -> impl Iterator<Item = ActionId> + use<O> {
        let n = &self.beliefs[v.at()];
        let r = if n.expanded() {
            n.first_q..n.first_q + n.n_q
        } else {
            0..0
        };
        r.map(ActionId)
    }

    /// The weighted excess uncertainty of `v`: (μ − l)(v) − ξ·|Φ_v|/K·(μ − l)(root).
    #[inline]
    pub(crate) fn weu(&self, v: BeliefId, xi: f64, scenarios: usize) -> f64 {
        let n = &self.beliefs[v.at()];
        let w = n.len as f64 / scenarios as f64;
        n.gap() - xi * w * self.beliefs[0].gap()
    }

    /// The action of `v` with the largest upper bound μ, the first on ties (`v` is expanded
    /// and has an action).
    pub(crate) fn best_upper_action(&self, v: BeliefId) -> ActionId {
        let mut qs = self.actions_of(v);
        let mut best = qs.next().unwrap_or(ActionId(NONE));
        for q in qs {
            if self.actions[q.at()].upper > self.actions[best.at()].upper {
                best = q;
            }
        }
        best
    }

    /// The action of `v` with the largest lower bound, the first on ties (`None` for a leaf).
    pub(crate) fn best_lower_action(&self, v: BeliefId) -> Option<ActionId> {
        let mut qs = self.actions_of(v);
        let mut best = qs.next()?;
        for q in qs {
            if self.actions[q.at()].lower > self.actions[best.at()].lower {
                best = q;
            }
        }
        Some(best)
    }

    /// The child of `q` with the largest weighted excess uncertainty, the later on ties
    /// (`None` when every scenario ended at `q`).
    pub(crate) fn most_uncertain_child(
        &self,
        q: ActionId,
        xi: f64,
        scenarios: usize,
    ) -> Option<BeliefId> {
        let mut children = self.actions[q.at()].children();
        let mut next = children.next()?;
        let mut best = self.weu(next, xi, scenarios);
        for c in children {
            let e = self.weu(c, xi, scenarios);
            if e >= best {
                best = e;
                next = c;
            }
        }
        Some(next)
    }

    /// The deepest belief node's depth.
    pub(crate) fn depth(&self) -> usize {
        self.beliefs
            .iter()
            .map(|v| v.depth as usize)
            .max()
            .unwrap_or(0)
    }

    /// Belief node `v` takes max(l₀, max over its actions) as lower bound and the max of its
    /// actions' μ and U as upper bounds; l only rises, μ and U only fall, μ ≥ l.
    fn update_belief(&mut self, v: BeliefId) {
        if !self.beliefs[v.at()].expanded() {
            return;
        }
        let d = self.beliefs[v.at()].default_value;
        let (mut lo, mut up, mut ut) = (d, d, f64::NEG_INFINITY);
        for q in self.actions_of(v) {
            let q = &self.actions[q.at()];
            lo = lo.max(q.lower);
            up = up.max(q.upper);
            ut = ut.max(q.util);
        }
        let n = &mut self.beliefs[v.at()];
        n.lower = n.lower.max(lo);
        n.upper = n.upper.min(up).max(n.lower);
        n.util = n.util.min(ut);
    }

    /// Action node `q` takes ρ plus the sums of its children's bounds, monotonely.
    fn update_action(&mut self, q: ActionId) {
        let node = &self.actions[q.at()];
        let (f, c) = (node.first_child as usize, node.n_children as usize);
        let r = node.reward;
        let (mut lo, mut up, mut ut) = (r, r, r + self.lambda);
        for v in &self.beliefs[f..f + c] {
            lo += v.lower;
            up += v.upper;
            ut += v.util;
        }
        let n = &mut self.actions[q.at()];
        n.lower = n.lower.max(lo);
        n.upper = n.upper.min(up).max(n.lower);
        n.util = n.util.min(ut);
    }

    /// Updates `leaf` and every ancestor up to the root.
    pub(crate) fn backup(&mut self, leaf: BeliefId) {
        let mut v = leaf;
        loop {
            self.update_belief(v);
            let Some(q) = self.beliefs[v.at()].parent() else {
                break;
            };
            self.update_action(q);
            v = self.actions[q.at()].parent();
        }
    }

    /// The first ancestor-or-self x of `v` (at distance count − 1) with
    /// U(x) − count·λ ≤ l₀(x).
    fn find_blocker(&self, v: BeliefId) -> Option<BeliefId> {
        let mut x = v;
        let mut count = 1.0;
        loop {
            let n = &self.beliefs[x.at()];
            if n.util - count * self.lambda <= n.default_value {
                return Some(x);
            }
            x = self.actions[n.parent()?.at()].parent();
            count += 1.0;
        }
    }

    /// Regularisation by blockers (the C++ `ExploitBlockers`): while `v` or an ancestor
    /// blocks it, close the gap of `v` (the blocker is `v` itself, or `v` is the root) or of
    /// all observation siblings of `v`, back up, and go on from the grandparent.
    pub(crate) fn exploit_blockers(&mut self, v: BeliefId) {
        if self.lambda <= 0.0 {
            return;
        }
        let mut cur = v;
        while let Some(blocker) = self.find_blocker(cur) {
            let parent = self.beliefs[cur.at()].parent();
            match parent {
                Some(q) if blocker != cur => {
                    let node = &self.actions[q.at()];
                    let (f, c) = (node.first_child as usize, node.n_children as usize);
                    for s in &mut self.beliefs[f..f + c] {
                        close_gap(s);
                    }
                }
                _ => close_gap(&mut self.beliefs[cur.at()]),
            }
            self.backup(cur);
            let Some(q) = parent else {
                break;
            };
            cur = self.actions[q.at()].parent();
        }
    }
}

/// A pruned node keeps its (monotone) lower bound and takes it as its upper and utility
/// bound: its gap is closed, so no trial refines it further.
fn close_gap<O>(n: &mut BeliefNode<O>) {
    n.upper = n.lower;
    n.util = n.util.min(n.lower);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sets a fresh node's bounds the way the search does: l = l₀, μ = U − λ, clamped.
    fn set(tree: &mut Tree<u8>, v: BeliefId, default: f64, util: f64) {
        let lambda = tree.lambda;
        let n = &mut tree[v];
        n.default_value = default;
        n.lower = default;
        n.util = util;
        n.upper = (util - lambda).max(default);
    }

    /// A root with two actions: action 0 has children seeing 1 and 2, action 1 one child.
    fn small(lambda: f64) -> Tree<u8> {
        let mut t = Tree::default();
        t.clear(lambda);
        let root = t.push_root(4);
        set(&mut t, root, -3.0, 5.0);
        t.begin_expansion(root, 2);
        let q = t.next_action();
        let c1 = t.push_belief(q, 1, 1, 2);
        set(&mut t, c1, -1.0, 1.0);
        let c2 = t.push_belief(q, 1, 2, 2);
        set(&mut t, c2, -1.5, 0.5);
        let q = t.push_action(root, 0, 0.25, c1);
        t.sum_children(q);
        let q1 = t.next_action();
        let c3 = t.push_belief(q1, 1, 1, 4);
        set(&mut t, c3, 2.0, 3.5);
        let q1 = t.push_action(root, 1, -0.5, c3);
        t.sum_children(q1);
        t
    }

    #[test]
    fn actions_sum_their_children_and_the_root_takes_the_best() {
        let mut t = small(0.0);
        let (q0, q1) = (ActionId(0), ActionId(1));
        assert_eq!((t[q0].lower, t[q0].upper, t[q0].util), (-2.25, 1.75, 1.75));
        assert_eq!((t[q1].lower, t[q1].upper), (1.5, 3.0));
        t.backup(BeliefId(1));
        let root = &t[BeliefId::ROOT];
        assert_eq!((root.lower, root.upper, root.util), (1.5, 3.0, 3.0));
        assert_eq!(t.best_upper_action(BeliefId::ROOT), q1);
        assert_eq!(t.best_lower_action(BeliefId::ROOT), Some(q1));
        assert_eq!(t.best_lower_action(BeliefId(1)), None);
        // WEU = gap − ξ·|Φ|/K·gap(root); children 1 and 2 tie (gap 2, half the scenarios
        // each) and the later one is taken, until child 2's gap shrinks.
        assert_eq!(t.weu(BeliefId(1), 0.5, 4), 2.0 - 0.5 * 0.5 * 1.5);
        assert_eq!(t.most_uncertain_child(q0, 0.5, 4), Some(BeliefId(2)));
        t[BeliefId(2)].upper = 0.0;
        assert_eq!(t.most_uncertain_child(q0, 0.5, 4), Some(BeliefId(1)));
        assert_eq!(t.depth(), 1);
        assert_eq!(t.actions_of(BeliefId(3)).count(), 0);
    }

    #[test]
    fn backups_are_monotone() {
        let mut t = small(0.0);
        t.backup(BeliefId(1));
        // A child's lower bound that falls (it never does in a search) leaves its ancestors'.
        t[BeliefId(3)].lower = -10.0;
        t.backup(BeliefId(3));
        assert_eq!(t[ActionId(1)].lower, 1.5);
        assert_eq!(t[BeliefId::ROOT].lower, 1.5);
        // A child's upper bound that falls lowers its ancestors', never below their lower.
        t[BeliefId(3)].upper = -20.0;
        t[BeliefId(3)].util = -20.0;
        t.backup(BeliefId(3));
        assert_eq!(t[ActionId(1)].upper, 1.5);
        assert_eq!(t[BeliefId::ROOT].upper, 1.75);
    }

    #[test]
    fn a_blocking_ancestor_prunes_every_sibling() {
        // λ = 1: neither child 1 (U − λ = 0 > l₀ = −1) nor the root (U − 2λ > l₀ = −3) blocks
        // at first; then the root's default is raised until the root blocks child 1.
        let mut t = small(1.0);
        t.backup(BeliefId(1));
        t.exploit_blockers(BeliefId(1));
        assert!(t[BeliefId(1)].gap() > 0.0, "nothing blocks yet");
        t[BeliefId::ROOT].default_value = t[BeliefId::ROOT].util - 2.0;
        t.exploit_blockers(BeliefId(1));
        for c in [1, 2] {
            let n = &t[BeliefId(c)];
            assert_eq!(n.gap(), 0.0, "sibling {c} pruned");
            assert_eq!(
                n.util, n.lower,
                "sibling {c}'s utility closed at its lower bound"
            );
        }
        assert!(
            t[BeliefId(3)].gap() > 0.0,
            "the other action's child is untouched"
        );
    }

    #[test]
    fn a_node_blocking_itself_closes_its_own_gap() {
        let mut t = small(1.0);
        // Child 2 with a gap of 1 and U − λ = −0.6 ≤ l₀ = −0.5: it blocks itself.
        let n = &mut t[BeliefId(2)];
        (n.default_value, n.lower, n.upper, n.util) = (-0.5, -0.5, 0.5, 0.4);
        t.exploit_blockers(BeliefId(2));
        let n = &t[BeliefId(2)];
        assert_eq!((n.lower, n.upper, n.util), (-0.5, -0.5, -0.5));
        assert!(t[BeliefId(1)].gap() > 0.0, "its sibling keeps its gap");
    }
}
