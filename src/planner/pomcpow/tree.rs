//! POMCPOW's tree: belief nodes that hold weighted particles (state, reward, weight) and
//! action nodes whose observation children grow by progressive widening, in arenas whose
//! nodes are recycled from search to search (their vectors keep their capacity).

use rand::RngExt;

use crate::planner::step::draw_cumulative;
use crate::rng::Stream;

/// A belief node: the observation that led here, N(h), its action children and its weighted
/// particles (each a successor with the reward of the step that made it).
#[derive(Debug, Clone)]
pub(super) struct BeliefNode<S, O> {
    pub(super) obs: Option<O>,
    pub(super) visits: u32,
    pub(super) actions: Vec<u32>,
    pub(super) states: Vec<S>,
    pub(super) rewards: Vec<f64>,
    /// Running sums of the particles' weights.
    pub(super) cumulative: Vec<f64>,
}

/// An action node: N(h, a), Q(h, a), its distinct observation children, and one entry per
/// widening step that generated an observation (so that a uniform pick among them picks a
/// child in proportion to how often it was generated, POMCPOW's M(hao)).
#[derive(Debug, Clone)]
pub(super) struct ActionNode {
    pub(super) action: u32,
    pub(super) visits: u32,
    pub(super) value: f64,
    pub(super) children: Vec<u32>,
    pub(super) generated: Vec<u32>,
}

/// The arenas: `b[..nb]` and `a[..na]` are in use; node 0 is the root.
#[derive(Debug, Clone)]
pub(super) struct Tree<S, O> {
    pub(super) b: Vec<BeliefNode<S, O>>,
    pub(super) nb: usize,
    pub(super) a: Vec<ActionNode>,
    pub(super) na: usize,
    /// Particles held in all belief nodes.
    pub(super) particles: usize,
}

impl<S: Clone, O: Copy + PartialEq> Tree<S, O> {
    pub(super) fn new() -> Self {
        Tree {
            b: Vec::new(),
            nb: 0,
            a: Vec::new(),
            na: 0,
            particles: 0,
        }
    }

    /// Empties the tree (keeping the nodes' capacity) down to a fresh root.
    pub(super) fn reset(&mut self) {
        self.nb = 0;
        self.na = 0;
        self.particles = 0;
        self.new_belief(None);
    }

    /// A new belief node reached by `obs`.
    pub(super) fn new_belief(&mut self, obs: Option<O>) -> u32 {
        let id = crate::cast::id32(self.nb);
        if self.nb < self.b.len() {
            let n = &mut self.b[self.nb];
            n.obs = obs;
            n.visits = 0;
            n.actions.clear();
            n.states.clear();
            n.rewards.clear();
            n.cumulative.clear();
        } else {
            self.b.push(BeliefNode {
                obs,
                visits: 0,
                actions: Vec::new(),
                states: Vec::new(),
                rewards: Vec::new(),
                cumulative: Vec::new(),
            });
        }
        self.nb += 1;
        id
    }

    /// A new action node for `action` under belief node `h`.
    pub(super) fn new_action(&mut self, h: u32, action: usize) -> u32 {
        let id = crate::cast::id32(self.na);
        let action = crate::cast::id32(action);
        if self.na < self.a.len() {
            let n = &mut self.a[self.na];
            n.action = action;
            n.visits = 0;
            n.value = 0.0;
            n.children.clear();
            n.generated.clear();
        } else {
            self.a.push(ActionNode {
                action,
                visits: 0,
                value: 0.0,
                children: Vec::new(),
                generated: Vec::new(),
            });
        }
        self.na += 1;
        self.b[h as usize].actions.push(id);
        id
    }

    /// The child of action node `q` whose observation equals `obs`, if any.
    pub(super) fn find_child(&self, q: u32, obs: O) -> Option<u32> {
        self.a[q as usize]
            .children
            .iter()
            .copied()
            .find(|&c| self.b[c as usize].obs == Some(obs))
    }

    /// Adds a particle to belief node `h`.
    pub(super) fn push_particle(&mut self, h: u32, s: S, reward: f64, weight: f64) {
        let n = &mut self.b[h as usize];
        let total = n.cumulative.last().copied().unwrap_or(0.0);
        n.states.push(s);
        n.rewards.push(reward);
        n.cumulative.push(total + weight);
        self.particles += 1;
    }

    /// A particle of `h` drawn in proportion to its weight (uniformly when every weight is
    /// 0), as (state, reward). `h` holds at least one particle.
    pub(super) fn draw_particle(&self, h: u32, rng: &mut Stream) -> (S, f64) {
        let n = &self.b[h as usize];
        let total = n.cumulative.last().copied().unwrap_or(0.0);
        let i = if total > 0.0 {
            draw_cumulative(&n.cumulative, rng)
        } else {
            rng.random_range(0..n.states.len())
        };
        (n.states[i].clone(), n.rewards[i])
    }
}
