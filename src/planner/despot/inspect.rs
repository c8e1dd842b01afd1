//! Reading the last search's tree: every node as a [`NodeView`], or the tree in Graphviz DOT.

use std::fmt::Write as _;

use crate::planner::bounds::{LowerBound, UpperBound};
use crate::planner::despot::Despot;
use crate::pomdp::Pomdp;

/// A read-only view of one node, for inspection and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct NodeView {
    /// `true` for a belief node, `false` for an action node.
    pub belief: bool,
    /// The depth of the node (an action node has its parent's depth).
    pub depth: usize,
    /// The action of an action node (0 for belief nodes).
    pub action: usize,
    /// The number of scenarios (belief nodes; 0 for action nodes).
    pub scenarios: usize,
    /// The lower bound, weighted and discounted to the root.
    pub lower: f64,
    /// The regularised upper bound, weighted and discounted to the root.
    pub upper: f64,
}

impl<P, L, U> Despot<P, L, U>
where
    P: Pomdp<Obs: crate::pomdp::DiscreteObs>,
    L: LowerBound<P>,
    U: UpperBound<P>,
{
    /// Every node of the last search's tree (belief nodes first, in creation order).
    pub fn nodes(&self) -> impl Iterator<Item = NodeView> + '_ {
        let tree = &self.tree;
        let v = tree.beliefs().iter().map(|n| NodeView {
            belief: true,
            depth: n.depth as usize,
            action: 0,
            scenarios: n.len as usize,
            lower: n.lower,
            upper: n.upper,
        });
        let q = tree.actions().iter().map(|q| NodeView {
            belief: false,
            depth: tree[q.parent()].depth as usize,
            action: q.action as usize,
            scenarios: 0,
            lower: q.lower,
            upper: q.upper,
        });
        v.chain(q)
    }

    /// The last tree in Graphviz DOT (belief nodes show the observation, |Φ|, l, μ and l₀;
    /// action nodes the action, l and μ). Every node is drawn, so keep such trees small.
    pub fn to_dot(&self) -> String {
        let mut out = String::from("digraph despot {\n  node [fontsize=10];\n");
        for (i, v) in self.tree.beliefs().iter().enumerate() {
            let _ = writeln!(
                out,
                "  v{i} [shape=box,label=\"{:?}\\n|Φ|={} l={:.3} μ={:.3} l0={:.3}\"];",
                v.obs, v.len, v.lower, v.upper, v.default_value
            );
        }
        for (j, q) in self.tree.actions().iter().enumerate() {
            let _ = writeln!(
                out,
                "  q{j} [shape=ellipse,label=\"a={} l={:.3} μ={:.3}\"];\n  v{} -> q{j};",
                q.action,
                q.lower,
                q.upper,
                q.parent().0
            );
            for c in q.children() {
                let _ = writeln!(out, "  q{j} -> v{};", c.0);
            }
        }
        out.push_str("}\n");
        out
    }
}
