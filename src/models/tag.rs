//! Tag (Pineau, Gordon & Thrun 2003), as in the DESPOT papers' experiments.
//!
//! A robot chases an opponent on a 29-cell floor: a 10 × 2 corridor with a 3 × 3 room on top
//! of columns 5–7.
//!
//! ```text
//! y=4  ..........
//! y=3  ..........
//! y=2  #####...##
//! y=1  #####...##
//! y=0  #####...##
//! ```
//!
//! Actions: North (y + 1), East, South, West, Tag. A move costs 1 (a move into a wall leaves
//! the robot in place); Tag earns +10 and ends the episode when the robot and the opponent
//! share a cell, and costs 10 otherwise. The opponent moves *away* from the robot's current
//! cell: with probability 0.4 along x away from it (0.2 each way when in the same column),
//! 0.4 along y likewise, and stays with 0.2; a move into a wall keeps it in place. The robot
//! observes its own cell, or [`Tag::SAME`] when it shares the opponent's cell: observations
//! are noise-free. Initially both positions are uniform over the 29 × 29 pairs (the robot
//! learns its own cell with the first observation), as in the C++ example.
//!
//! The bounds of the C++ example (its defaults): [`TagBounds::lower`] is the mode-state
//! MDP-policy rollout ("MODE-MDP"), [`TagBounds::upper`] the shortest-path bound ("SP"), and
//! λ = 0.01.
// Cell, coordinate and action indices convert between integer types: the board has 29 cells
// of at most 10 × 5 coordinates, so every such cast is exact.
#![allow(
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap,
    clippy::cast_sign_loss
)]

use rand::RngExt;
use smallvec::SmallVec;

use crate::error::{Error, Result};
use crate::planner::{BoundCtx, DefaultPolicyLowerBound, ModeMdpPolicy, UpperBound};
use crate::pomdp::{
    FinitePomdp, MdpSolution, Pomdp, Step, Transition, ValuedAction, check_action, solve_mdp,
};
use crate::rng::SiteRng;

/// The floor plan, rows from y = 0 upwards.
const MAP: [&str; 5] = [
    "#####...##",
    "#####...##",
    "#####...##",
    "..........",
    "..........",
];

/// A Tag state: the robot's and the opponent's cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TagState {
    /// The robot's cell index.
    pub rob: u8,
    /// The opponent's cell index.
    pub opp: u8,
}

/// The Tag POMDP.
#[derive(Debug, Clone)]
pub struct Tag {
    cells: Vec<(i32, i32)>,
    grid: Vec<Option<u8>>,
    width: i32,
    height: i32,
    next_rob: Vec<[u8; 5]>,
    opp_moves: Vec<SmallVec<[(u8, f64); 5]>>,
    /// Per state: the opponent's cells and cumulative probabilities, for sampling.
    opp_cum: Vec<([u8; 5], [f64; 5], u8)>,
    dist: Vec<u32>,
    /// The discount γ (0.95, as in the C++ example).
    pub discount: f64,
}

impl Default for Tag {
    fn default() -> Self {
        Self::new()
    }
}

const DIRS: [(i32, i32); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];

impl Tag {
    /// Move north (y + 1).
    pub const NORTH: usize = 0;
    /// Move east.
    pub const EAST: usize = 1;
    /// Move south.
    pub const SOUTH: usize = 2;
    /// Move west.
    pub const WEST: usize = 3;
    /// Tag.
    pub const TAG: usize = 4;
    /// The observation "on the opponent's cell".
    pub const SAME: u8 = 29;
    /// The reward of a successful tag (and minus the cost of a failed one).
    pub const TAG_REWARD: f64 = 10.0;

    /// The standard 29-cell Tag.
    pub fn new() -> Self {
        let height = MAP.len() as i32;
        let width = MAP[0].len() as i32;
        let mut cells = Vec::new();
        let mut grid = vec![None; (width * height) as usize];
        for (y, row) in MAP.iter().enumerate() {
            for (x, c) in row.chars().enumerate() {
                if c != '#' {
                    grid[y * width as usize + x] = Some(cells.len() as u8);
                    cells.push((x as i32, y as i32));
                }
            }
        }
        let mut tag = Self {
            cells,
            grid,
            width,
            height,
            next_rob: Vec::new(),
            opp_moves: Vec::new(),
            opp_cum: Vec::new(),
            dist: Vec::new(),
            discount: 0.95,
        };
        let n = tag.cells.len();
        tag.next_rob = (0..n)
            .map(|c| {
                let mut out = [c as u8; 5];
                for (d, o) in out.iter_mut().take(4).enumerate() {
                    *o = tag.neighbour(c as u8, DIRS[d]).unwrap_or(c as u8);
                }
                out
            })
            .collect();
        tag.opp_moves = (0..n * n)
            .map(|i| tag.opp_distribution((i / n) as u8, (i % n) as u8))
            .collect();
        tag.opp_cum = tag
            .opp_moves
            .iter()
            .map(|m| {
                let (mut cells, mut cum, mut acc) = ([0u8; 5], [1.0f64; 5], 0.0);
                for (j, &(c, p)) in m.iter().enumerate() {
                    acc += p;
                    cells[j] = c;
                    cum[j] = acc;
                }
                (cells, cum, m.len() as u8)
            })
            .collect();
        tag.dist = (0..n).flat_map(|c| tag.bfs(c as u8)).collect();
        tag
    }

    fn cell_at(&self, x: i32, y: i32) -> Option<u8> {
        if x < 0 || y < 0 || x >= self.width || y >= self.height {
            return None;
        }
        self.grid[(y * self.width + x) as usize]
    }

    fn neighbour(&self, c: u8, d: (i32, i32)) -> Option<u8> {
        let (x, y) = self.cells[c as usize];
        self.cell_at(x + d.0, y + d.1)
    }

    fn bfs(&self, from: u8) -> Vec<u32> {
        let n = self.cells.len();
        let mut dist = vec![u32::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        dist[from as usize] = 0;
        queue.push_back(from);
        while let Some(c) = queue.pop_front() {
            for d in DIRS {
                if let Some(m) = self.neighbour(c, d)
                    && dist[m as usize] == u32::MAX
                {
                    dist[m as usize] = dist[c as usize] + 1;
                    queue.push_back(m);
                }
            }
        }
        dist
    }

    /// The opponent's next-cell distribution given the robot's and its current cells.
    fn opp_distribution(&self, rob: u8, opp: u8) -> SmallVec<[(u8, f64); 5]> {
        let (rx, ry) = self.cells[rob as usize];
        let (ox, oy) = self.cells[opp as usize];
        let mut out: SmallVec<[(u8, f64); 5]> = SmallVec::new();
        let mut add = |c: u8, p: f64| match out.iter_mut().find(|(d, _)| *d == c) {
            Some(e) => e.1 += p,
            None => out.push((c, p)),
        };
        let go = |d: (i32, i32)| self.neighbour(opp, d).unwrap_or(opp);
        if ox == rx {
            add(go((1, 0)), 0.2);
            add(go((-1, 0)), 0.2);
        } else {
            add(go((if ox > rx { 1 } else { -1 }, 0)), 0.4);
        }
        if oy == ry {
            add(go((0, 1)), 0.2);
            add(go((0, -1)), 0.2);
        } else {
            add(go((0, if oy > ry { 1 } else { -1 })), 0.4);
        }
        add(opp, 0.2);
        out
    }

    /// The number of floor cells (29).
    pub fn num_cells(&self) -> usize {
        self.cells.len()
    }

    /// The (x, y) coordinates of cell `c`.
    pub fn cell(&self, c: u8) -> (i32, i32) {
        self.cells[c as usize]
    }

    /// The shortest-path distance between two cells.
    pub fn distance(&self, a: u8, b: u8) -> u32 {
        self.dist[a as usize * self.cells.len() + b as usize]
    }

    /// The opponent's next-cell distribution (cell, probability) in state `s`.
    pub fn opponent_moves(&self, s: &TagState) -> &[(u8, f64)] {
        &self.opp_moves[s.rob as usize * self.cells.len() + s.opp as usize]
    }

    /// The observation emitted in state `s`.
    pub fn observation(&self, s: &TagState) -> u8 {
        if s.rob == s.opp { Self::SAME } else { s.rob }
    }

    fn reward(s: &TagState, a: usize) -> f64 {
        if a == Self::TAG {
            if s.rob == s.opp {
                Self::TAG_REWARD
            } else {
                -Self::TAG_REWARD
            }
        } else {
            -1.0
        }
    }

    /// The bounds of the C++ example, at the model's discount.
    ///
    /// # Errors
    /// A discount outside (0, 1).
    pub fn bounds(&self) -> Result<TagBounds> {
        let mdp = std::sync::Arc::new(solve_mdp(self, 1e-9, 100_000)?);
        Ok(TagBounds {
            lower: DefaultPolicyLowerBound::new(ModeMdpPolicy::new(mdp.clone())),
            upper: TagShortestPathBound::new(self)?,
            mdp,
        })
    }
}

impl Pomdp for Tag {
    type State = TagState;
    type Obs = u8;

    fn num_actions(&self) -> usize {
        5
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    #[inline]
    fn step(&self, s: &TagState, a: usize, rng: &mut SiteRng) -> Result<Step<TagState, u8>> {
        check_action(self, a)?;
        let reward = Self::reward(s, a);
        if a == Self::TAG && s.rob == s.opp {
            return Ok(Step {
                next: *s,
                reward,
                obs: Self::SAME,
                terminal: true,
            });
        }
        let u = rng.random::<f64>();
        // The C++ rule: the first outcome whose cumulative probability reaches u.
        let (cells, cum, n) = &self.opp_cum[s.rob as usize * self.cells.len() + s.opp as usize];
        let n = *n as usize;
        let mut j = 0;
        while j + 1 < n && cum[j] < u {
            j += 1;
        }
        let opp = cells[j];
        let next = TagState {
            rob: self.next_rob[s.rob as usize][a],
            opp,
        };
        Ok(Step {
            next,
            reward,
            obs: self.observation(&next),
            terminal: false,
        })
    }

    fn initial_belief(&self) -> Vec<(TagState, f64)> {
        let n = self.cells.len() as u8;
        let w = 1.0 / (n as f64 * n as f64);
        (0..n)
            .flat_map(|rob| (0..n).map(move |opp| (TagState { rob, opp }, w)))
            .collect()
    }

    fn max_reward(&self) -> f64 {
        Self::TAG_REWARD
    }

    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: Self::NORTH,
            value: -1.0,
        }
    }
}

impl FinitePomdp for Tag {
    fn num_states(&self) -> usize {
        self.cells.len() * self.cells.len()
    }

    fn state_index(&self, s: &TagState) -> Option<usize> {
        let n = self.cells.len();
        ((s.rob as usize) < n && (s.opp as usize) < n).then(|| s.rob as usize * n + s.opp as usize)
    }

    fn state_from_index(&self, i: usize) -> TagState {
        let n = self.cells.len();
        TagState {
            rob: (i / n) as u8,
            opp: (i % n) as u8,
        }
    }

    fn transitions(&self, s: &TagState, a: usize, out: &mut Vec<Transition<TagState>>) {
        let reward = Self::reward(s, a);
        if a == Self::TAG && s.rob == s.opp {
            out.push(Transition {
                next: *s,
                prob: 1.0,
                reward,
                terminal: true,
            });
            return;
        }
        let rob = self.next_rob[s.rob as usize][a];
        for &(opp, prob) in self.opponent_moves(s) {
            out.push(Transition {
                next: TagState { rob, opp },
                prob,
                reward,
                terminal: false,
            });
        }
    }

    fn obs_prob(&self, obs: u8, _s: &TagState, _a: usize, next: &TagState) -> f64 {
        if obs == self.observation(next) {
            1.0
        } else {
            0.0
        }
    }
}

/// The C++ example's shortest-path upper bound ("SP"): from robot–opponent distance d, d
/// moves then a successful tag, −(1 − γ^d)/(1 − γ) + 10·γ^d.
#[derive(Debug, Clone)]
pub struct TagShortestPathBound {
    discount: f64,
    values: Vec<f64>,
}

impl TagShortestPathBound {
    /// Tabulates the bound for every state at the model's discount.
    ///
    /// # Errors
    /// A discount outside (0, 1).
    pub fn new(tag: &Tag) -> Result<Self> {
        let discount = tag.discount;
        if !(discount > 0.0 && discount < 1.0) {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: format!("must lie strictly between 0 and 1, got {discount}"),
            });
        }
        let values = (0..tag.num_states())
            .map(|i| {
                let s = tag.state_from_index(i);
                let g = discount.powi(tag.distance(s.rob, s.opp) as i32);
                -(1.0 - g) / (1.0 - discount) + Tag::TAG_REWARD * g
            })
            .collect();
        Ok(Self { discount, values })
    }
}

impl UpperBound<Tag> for TagShortestPathBound {
    fn value(
        &mut self,
        model: &Tag,
        states: &[TagState],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        if (self.discount - ctx.discount).abs() > 1e-12 {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: format!(
                    "the shortest-path bound was built for γ = {} but the planner uses γ = {}",
                    self.discount, ctx.discount
                ),
            });
        }
        Ok(ctx.weight
            * states
                .iter()
                .map(|s| model.index_of(s).map(|i| self.values[i]))
                .sum::<Result<f64>>()?)
    }
}

/// The lower bound of the C++ Tag example: rollouts of the MDP policy of the mode state.
pub type TagLowerBound = DefaultPolicyLowerBound<ModeMdpPolicy, TagState, u8>;

/// The default bounds of the C++ Tag example, with the MDP solution they share.
#[derive(Debug, Clone)]
pub struct TagBounds {
    /// MODE-MDP rollouts.
    pub lower: TagLowerBound,
    /// The shortest-path bound.
    pub upper: TagShortestPathBound,
    /// The MDP solution.
    pub mdp: std::sync::Arc<MdpSolution>,
}
