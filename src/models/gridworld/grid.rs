//! The grid: layout, dynamics parameters and rewards.
// Coordinates convert between `usize` (map lines) and `i32` (positions, which may lie off the
// grid): a map is at most `MAX_SIDE` cells a side, so every such cast is exact.
#![allow(
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap,
    clippy::cast_sign_loss
)]

use crate::dist::Categorical;
use crate::error::{Error, Result};

/// The longest side of a map, in cells.
const MAX_SIDE: usize = 1 << 20;

use super::types::{Action, Drift, OrientationError, Pos, Shift};

/// What a move leads to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Outcome {
    /// The robot reached the goal: +100, the episode ends.
    Goal,
    /// The robot left the grid or entered an occupied cell: −50, the episode ends.
    Collision,
    /// The robot is on a free cell; the episode goes on.
    Continue,
}

/// The probabilities that drive GridWorldConfounded, as in the paper by default.
#[derive(Clone, Debug, PartialEq)]
pub struct Dynamics {
    /// P(U) over [−90°, 0°, +90°].
    pub p_u: [f64; 3],
    /// P(A | U) in the influence cell: one row per U, over [RIGHT, UP, LEFT, DOWN].
    pub reactive: [[f64; 4]; 3],
    /// P(drift) over [straight, left, right].
    pub drift: [f64; 3],
    /// The reward of every move.
    pub move_reward: f64,
    /// The extra reward for reaching the goal.
    pub goal_reward: f64,
    /// The extra reward for a collision.
    pub collision_reward: f64,
}

impl Default for Dynamics {
    fn default() -> Self {
        Dynamics {
            p_u: [0.10, 0.80, 0.10],
            reactive: [
                [0.05, 0.85, 0.05, 0.05],
                [0.45, 0.05, 0.45, 0.05],
                [0.05, 0.85, 0.05, 0.05],
            ],
            drift: [0.90, 0.05, 0.05],
            move_reward: -1.0,
            goal_reward: 100.0,
            collision_reward: -50.0,
        }
    }
}

/// A GridWorldConfounded world: the layout and its dynamics.
#[derive(Clone, Debug)]
pub struct Grid {
    width: i32,
    height: i32,
    start: Pos,
    goal: Pos,
    occupied: Vec<bool>,
    influence: Vec<bool>,
    dynamics: Dynamics,
    p_u: Categorical<OrientationError>,
    reactive: [Categorical<Action>; 3],
    uniform_action: Categorical<Action>,
    drift: Categorical<Drift>,
}

/// The paper's layout.
pub const PAPER_MAP: &str = "\
G..
IM.
...
S..";

impl Grid {
    /// The paper's world: [`PAPER_MAP`] with the default [`Dynamics`].
    pub fn paper() -> Grid {
        match Grid::from_ascii(PAPER_MAP, Dynamics::default()) {
            Ok(g) => g,
            Err(e) => unreachable!("the paper's map is valid: {e}"),
        }
    }

    /// A world from an ASCII map (top line = highest row) and dynamics.
    ///
    /// Legend: `S` start, `G` goal, `.` free, `#` occupied, `M` the magnet (occupied),
    /// `I` a free cell under the magnet's influence (where U confounds A and S′).
    ///
    /// ```
    /// use cardespot::models::gridworld::{Dynamics, Grid, Pos};
    /// let g = Grid::from_ascii("G.\nI#\nS.", Dynamics::default()).unwrap();
    /// assert_eq!(g.goal(), Pos::new(0, 2));
    /// assert!(g.is_influenced(Pos::new(0, 1)));
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a ragged or empty map, an unknown character, not exactly
    /// one `S` and one `G`, or dynamics whose rows are not probability vectors.
    pub fn from_ascii(map: &str, dynamics: Dynamics) -> Result<Grid> {
        let bad = |reason: String| Error::InvalidParameter {
            dist: "Grid",
            param: "map".into(),
            reason,
        };
        let rows: Vec<&str> = map
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        if rows.is_empty() {
            return Err(bad("the map is empty".into()));
        }
        let width = rows[0].chars().count();
        if rows.iter().any(|r| r.chars().count() != width) {
            return Err(bad("every line of the map must have the same length".into()));
        }
        let height = rows.len();
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(bad(format!(
                "the map is {width} × {height} cells; at most {MAX_SIDE} a side"
            )));
        }
        let mut occupied = vec![false; width * height];
        let mut influence = vec![false; width * height];
        let (mut start, mut goal) = (None, None);
        for (line, row) in rows.iter().enumerate() {
            let y = (height - 1 - line) as i32;
            for (x, c) in row.chars().enumerate() {
                let i = y as usize * width + x;
                let p = Pos::new(x as i32, y);
                match c {
                    '.' => {}
                    '#' | 'M' => occupied[i] = true,
                    'I' => influence[i] = true,
                    'S' if start.is_none() => start = Some(p),
                    'G' if goal.is_none() => goal = Some(p),
                    'S' | 'G' => return Err(bad(format!("more than one `{c}` in the map"))),
                    _ => {
                        return Err(bad(format!(
                            "unknown character `{c}` (use S, G, ., #, M or I)"
                        )));
                    }
                }
            }
        }
        let start = start.ok_or_else(|| bad("the map has no start `S`".into()))?;
        let goal = goal.ok_or_else(|| bad("the map has no goal `G`".into()))?;
        let p_u = Categorical::new(&dynamics.p_u)?;
        let reactive = [
            Categorical::new(&dynamics.reactive[0])?,
            Categorical::new(&dynamics.reactive[1])?,
            Categorical::new(&dynamics.reactive[2])?,
        ];
        let uniform_action = Categorical::new(&[0.25; 4])?;
        let drift = Categorical::new(&dynamics.drift)?;
        Ok(Grid {
            width: width as i32,
            height: height as i32,
            start,
            goal,
            occupied,
            influence,
            dynamics,
            p_u,
            reactive,
            uniform_action,
            drift,
        })
    }

    /// The number of columns.
    pub fn width(&self) -> i32 {
        self.width
    }

    /// The number of rows.
    pub fn height(&self) -> i32 {
        self.height
    }

    /// The start cell.
    pub fn start(&self) -> Pos {
        self.start
    }

    /// The goal cell.
    pub fn goal(&self) -> Pos {
        self.goal
    }

    /// The dynamics parameters.
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    #[inline]
    fn index(&self, p: Pos) -> Option<usize> {
        // One unsigned comparison per coordinate: a negative one wraps past any width.
        let (x, y) = (p.x.cast_unsigned(), p.y.cast_unsigned());
        let width = self.width.cast_unsigned();
        (x < width && y < self.height.cast_unsigned())
            .then(|| y as usize * width as usize + x as usize)
    }

    /// Whether `p` is on the grid.
    #[inline]
    pub fn on_grid(&self, p: Pos) -> bool {
        self.index(p).is_some()
    }

    /// Whether `p` is on the grid and occupied.
    #[inline]
    pub fn is_occupied(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.occupied[i])
    }

    /// Whether `p` is under the magnet's influence.
    #[inline]
    pub fn is_influenced(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.influence[i])
    }

    /// What arriving at `p` means.
    #[inline]
    pub fn outcome(&self, p: Pos) -> Outcome {
        if p == self.goal {
            Outcome::Goal
        } else if !self.on_grid(p) || self.is_occupied(p) {
            Outcome::Collision
        } else {
            Outcome::Continue
        }
    }

    /// The reward of a move that arrives at `p`.
    #[inline]
    pub fn reward(&self, p: Pos) -> f64 {
        let d = &self.dynamics;
        d.move_reward
            + match self.outcome(p) {
                Outcome::Goal => d.goal_reward,
                Outcome::Collision => d.collision_reward,
                Outcome::Continue => 0.0,
            }
    }

    /// Every free, non-goal cell: the states a step can start from.
    pub fn cells(&self) -> impl Iterator<Item = Pos> + '_ {
        (0..self.height).flat_map(move |y| {
            (0..self.width)
                .map(move |x| Pos::new(x, y))
                .filter(move |p| !self.is_occupied(*p) && *p != self.goal)
        })
    }

    /// P(U).
    #[inline]
    pub fn orientation_error(&self) -> &Categorical<OrientationError> {
        &self.p_u
    }

    /// The reactive policy P(A | S = s, U = u): the paper's table in the influence cell,
    /// uniform elsewhere.
    #[inline]
    pub fn reactive_policy(&self, s: Pos, u: OrientationError) -> &Categorical<Action> {
        if self.is_influenced(s) {
            &self.reactive[u as usize]
        } else {
            &self.uniform_action
        }
    }

    /// P(drift).
    #[inline]
    pub fn drift(&self) -> &Categorical<Drift> {
        &self.drift
    }

    /// ΔS = f(S, A, U, drift): the action's heading, turned by U in the influence cell, then by
    /// the drift.
    #[inline]
    pub fn shift(&self, s: Pos, a: Action, u: OrientationError, drift: Drift) -> Shift {
        let mut heading = a.quarter_turns();
        if self.is_influenced(s) {
            heading += u.quarter_turns();
        }
        Shift::from_quarter_turns(heading + drift.quarter_turns())
    }
}
