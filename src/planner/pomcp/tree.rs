//! POMCP's search tree: history nodes and action nodes in an arena, with observation
//! children found through one hash map, and re-rooting at a grandchild by compaction.

use std::hash::Hash;

use ahash::AHashMap;

pub(crate) const NONE: u32 = u32::MAX;

/// A history (belief) node: visit count and its action children (contiguous), if expanded.
#[derive(Debug, Clone)]
pub(crate) struct BeliefNode<O> {
    /// N(h).
    pub visits: u32,
    /// The first action node; `NONE` until the node is expanded.
    pub first_q: u32,
    /// The number of action nodes.
    pub n_q: u32,
    /// The next observation sibling under the same action node (`NONE` at the end).
    pub next_sibling: u32,
    /// The observation that led here (`None` at the root).
    pub obs: Option<O>,
}

/// An action node: N(h, a), Q(h, a) and the first of its observation children.
#[derive(Debug, Clone)]
pub(crate) struct ActionNode {
    pub action: u32,
    pub visits: u32,
    pub value: f64,
    pub first_child: u32,
}

/// The arena. Node 0 is the root.
#[derive(Debug, Clone)]
pub(crate) struct Tree<O> {
    pub h: Vec<BeliefNode<O>>,
    pub a: Vec<ActionNode>,
    children: AHashMap<(u32, O), u32>,
    /// The spare arena re-rooting copies into (kept for its capacity).
    spare_h: Vec<BeliefNode<O>>,
    spare_a: Vec<ActionNode>,
    stack: Vec<(u32, u32)>,
}

impl<O: Copy + Eq + Hash> Tree<O> {
    pub(super) fn new() -> Self {
        Self {
            h: Vec::new(),
            a: Vec::new(),
            children: AHashMap::new(),
            spare_h: Vec::new(),
            spare_a: Vec::new(),
            stack: Vec::new(),
        }
    }

    /// Empties the tree down to a fresh root.
    pub(super) fn clear(&mut self) {
        self.h.clear();
        self.a.clear();
        self.children.clear();
        self.h.push(leaf(None));
    }

    /// Whether the tree has a root.
    pub(super) fn is_empty(&self) -> bool {
        self.h.is_empty()
    }

    /// The action nodes of `v`.
    #[inline]
    pub(super) fn actions_of(&self, v: u32) -> std::ops::Range<usize> {
        let n = &self.h[v as usize];
        if n.first_q == NONE {
            0..0
        } else {
            n.first_q as usize..(n.first_q + n.n_q) as usize
        }
    }

    /// Gives `v` one action node per action in `actions`.
    pub(super) fn expand(&mut self, v: u32, actions: impl Iterator<Item = usize>) {
        let first = crate::cast::id32(self.a.len());
        self.a.extend(actions.map(|a| ActionNode {
            action: crate::cast::id32(a),
            visits: 0,
            value: 0.0,
            first_child: NONE,
        }));
        let n = &mut self.h[v as usize];
        n.first_q = first;
        n.n_q = crate::cast::id32(self.a.len()) - first;
    }

    /// The child of action node `q` for observation `obs`, created if new.
    #[inline]
    pub(super) fn child(&mut self, q: u32, obs: O) -> u32 {
        let next = crate::cast::id32(self.h.len());
        let id = *self.children.entry((q, obs)).or_insert(next);
        if id == next {
            let head = self.a[q as usize].first_child;
            let mut node = leaf(Some(obs));
            node.next_sibling = head;
            self.h.push(node);
            self.a[q as usize].first_child = id;
        }
        id
    }

    /// The child of action node `q` for `obs`, if it exists.
    pub(super) fn find_child(&self, q: u32, obs: O) -> Option<u32> {
        self.children.get(&(q, obs)).copied()
    }

    /// Makes `v` the root, keeping only its subtree (copied into the spare arena, which then
    /// becomes the tree). Node ids change; the new root is 0.
    pub(super) fn reroot(&mut self, v: u32) {
        self.spare_h.clear();
        self.spare_a.clear();
        self.children.clear();
        let mut root = self.h[v as usize].clone();
        root.obs = None;
        root.next_sibling = NONE;
        self.spare_h.push(root);
        self.stack.clear();
        self.stack.push((v, 0));
        // Depth first: copy each node's action nodes, then its children, relinking ids.
        while let Some((old, new)) = self.stack.pop() {
            let qs = self.actions_of(old);
            if qs.is_empty() {
                continue;
            }
            let first = crate::cast::id32(self.spare_a.len());
            for q in qs.clone() {
                let mut an = self.a[q].clone();
                an.first_child = NONE;
                self.spare_a.push(an);
            }
            self.spare_h[new as usize].first_q = first;
            self.spare_h[new as usize].n_q = crate::cast::id32(qs.len());
            for (k, q) in qs.enumerate() {
                let nq = first + crate::cast::id32(k);
                let mut c = self.a[q].first_child;
                while c != NONE {
                    let node = &self.h[c as usize];
                    let id = crate::cast::id32(self.spare_h.len());
                    let mut copy = node.clone();
                    copy.first_q = NONE;
                    copy.n_q = 0;
                    copy.next_sibling = self.spare_a[nq as usize].first_child;
                    self.spare_a[nq as usize].first_child = id;
                    if let Some(o) = copy.obs {
                        self.children.insert((nq, o), id);
                    }
                    self.spare_h.push(copy);
                    self.stack.push((c, id));
                    c = node.next_sibling;
                }
            }
        }
        std::mem::swap(&mut self.h, &mut self.spare_h);
        std::mem::swap(&mut self.a, &mut self.spare_a);
    }
}

fn leaf<O>(obs: Option<O>) -> BeliefNode<O> {
    BeliefNode {
        visits: 0,
        first_q: NONE,
        n_q: 0,
        next_sibling: NONE,
        obs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Re-rooting keeps exactly the subtree, with its statistics and observation links.
    #[test]
    fn reroot_keeps_the_subtree_and_its_statistics() {
        let mut t: Tree<u8> = Tree::new();
        t.clear();
        t.expand(0, 0..2);
        let c0 = t.child(0, 7); // root --a0--> 7
        let c1 = t.child(1, 9); // root --a1--> 9 (dropped)
        t.expand(c0, 0..2);
        let g = t.child(t.h[c0 as usize].first_q + 1, 3);
        t.a[t.h[c0 as usize].first_q as usize + 1].visits = 5;
        t.a[t.h[c0 as usize].first_q as usize + 1].value = 2.5;
        t.h[g as usize].visits = 4;
        t.expand(c1, 0..2);
        assert_eq!(t.find_child(0, 7), Some(c0));
        t.reroot(c0);
        assert_eq!(t.h.len(), 2);
        assert_eq!(t.a.len(), 2);
        let q1 = t.h[0].first_q + 1;
        assert_eq!(t.a[q1 as usize].visits, 5);
        assert_eq!(t.a[q1 as usize].value, 2.5);
        let g2 = t.find_child(q1, 3).expect("the grandchild survives");
        assert_eq!(t.h[g2 as usize].visits, 4);
        assert_eq!(t.h[0].obs, None);
        assert_eq!(t.find_child(q1, 7), None);
    }
}
