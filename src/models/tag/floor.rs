//! The floor Tag and LaserTag are played on: free cells of a grid map, the robot's moves, the
//! opponent's escape distribution and shortest-path distances.
// Cell, coordinate and action indices convert between integer types: a floor has at most
// `MAX_CELLS` (255) cells on a map of at most `MAX_SIDE` cells a side, so every such cast is
// exact.
#![allow(
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap,
    clippy::cast_sign_loss
)]

use rand::Rng;
use smallvec::SmallVec;

use crate::error::{Error, Result};
use crate::pomdp::Transition;
use crate::rng::Stream;
use crate::rng::unit_bits::{above_threshold, top_bits};

use super::TagState;

/// The tag action (after the four moves).
const TAG: usize = 4;
/// The reward of a successful tag, and minus the cost of a failed one.
const TAG_REWARD: f64 = 10.0;

/// North (y + 1), east, south, west: the robot's four moves, in action order.
pub(crate) const DIRS: [(i32, i32); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];

/// The most free cells of a floor (cell indices are `u8`; one code is left for "same cell").
pub const MAX_CELLS: usize = 255;

/// The longest side of a map.
const MAX_SIDE: usize = 64;

/// A floor: the free cells of a grid map, indexed in reading order from y = 0 upwards.
#[derive(Debug, Clone)]
pub struct Floor {
    cells: Vec<(i32, i32)>,
    grid: Vec<Option<u8>>,
    width: i32,
    height: i32,
    next_rob: Vec<[u8; 5]>,
    opp_moves: Vec<SmallVec<[(u8, f64); 5]>>,
    /// Per state: the opponent's cells and cumulative probabilities, for sampling.
    opp_cum: Vec<([u8; 5], [f64; 5], u8)>,
    /// Per state: the cumulative probabilities as thresholds on a draw's 53 top bits (see
    /// [`Floor::sample_opponent_bits`]), `u64::MAX` past the first n − 1 outcomes.
    opp_thresholds: Vec<[u64; 4]>,
    dist: Vec<u32>,
}

impl Floor {
    /// A floor from map rows, the first row being y = 0: `#` is an obstacle, any other
    /// character a free cell.
    ///
    /// ```
    /// use cardespot::models::tag::Floor;
    /// let f = Floor::from_rows(&["..#", "..."])?;
    /// assert_eq!(f.num_cells(), 5);
    /// assert_eq!(f.distance(0, 4), 3);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty or ragged map, one wider or taller than 64, or
    /// with no free cell or more than [`MAX_CELLS`].
    pub fn from_rows(rows: &[&str]) -> Result<Floor> {
        let bad = |reason: String| Error::InvalidParameter {
            dist: "Floor",
            param: "map".into(),
            reason,
        };
        let height = rows.len();
        let width = rows.first().map_or(0, |r| r.chars().count());
        if height == 0 || width == 0 {
            return Err(bad("the map is empty".into()));
        }
        if rows.iter().any(|r| r.chars().count() != width) {
            return Err(bad("every row of the map must have the same length".into()));
        }
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(bad(format!(
                "the map is {width} × {height} cells; at most {MAX_SIDE} a side"
            )));
        }
        let mut cells = Vec::new();
        let mut grid = vec![None; width * height];
        for (y, row) in rows.iter().enumerate() {
            for (x, c) in row.chars().enumerate() {
                if c != '#' {
                    if cells.len() == MAX_CELLS {
                        return Err(bad(format!("the map has more than {MAX_CELLS} free cells")));
                    }
                    grid[y * width + x] = Some(cells.len() as u8);
                    cells.push((x as i32, y as i32));
                }
            }
        }
        if cells.is_empty() {
            return Err(bad("the map has no free cell".into()));
        }
        let mut floor = Floor {
            cells,
            grid,
            width: width as i32,
            height: height as i32,
            next_rob: Vec::new(),
            opp_moves: Vec::new(),
            opp_cum: Vec::new(),
            opp_thresholds: Vec::new(),
            dist: Vec::new(),
        };
        let n = floor.cells.len();
        floor.next_rob = (0..n)
            .map(|c| {
                let mut out = [c as u8; 5];
                for (d, o) in out.iter_mut().take(4).enumerate() {
                    *o = floor.neighbour(c as u8, DIRS[d]).unwrap_or(c as u8);
                }
                out
            })
            .collect();
        floor.opp_moves = (0..n * n)
            .map(|i| floor.opp_distribution((i / n) as u8, (i % n) as u8))
            .collect();
        floor.opp_cum = floor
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
        floor.opp_thresholds = floor
            .opp_cum
            .iter()
            .map(|(_, cum, n)| {
                let mut thresholds = [u64::MAX; 4];
                let first = usize::from(*n).saturating_sub(1);
                for (t, &c) in thresholds.iter_mut().zip(cum).take(first) {
                    *t = above_threshold(c);
                }
                thresholds
            })
            .collect();
        floor.dist = (0..n).flat_map(|c| floor.bfs(c as u8)).collect();
        Ok(floor)
    }

    /// The free cell at (x, y), if any.
    #[inline]
    pub fn cell_at(&self, x: i32, y: i32) -> Option<u8> {
        if x < 0 || y < 0 || x >= self.width || y >= self.height {
            return None;
        }
        self.grid[(y * self.width + x) as usize]
    }

    /// The free cell one step from `c` along `d`, if any.
    #[inline]
    pub fn neighbour(&self, c: u8, d: (i32, i32)) -> Option<u8> {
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

    /// The opponent's next-cell distribution given the robot's and its current cells: 0.4
    /// along x away from the robot (0.2 each way in the same column), 0.4 along y likewise,
    /// 0.2 to stay; a move into a wall keeps it in place.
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

    /// The number of free cells.
    #[inline]
    pub fn num_cells(&self) -> usize {
        self.cells.len()
    }

    /// The map's width and height.
    pub fn size(&self) -> (i32, i32) {
        (self.width, self.height)
    }

    /// A fingerprint of the floor's shape (its size and free cells): two floors with the same
    /// fingerprint are, but for a hash collision, the same floor.
    pub fn fingerprint(&self) -> u64 {
        crate::rng::stable_hash(&(self.width, self.height, &self.cells))
    }

    /// The (x, y) coordinates of cell `c`.
    #[inline]
    pub fn cell(&self, c: u8) -> (i32, i32) {
        self.cells[c as usize]
    }

    /// The shortest-path distance between two cells (`u32::MAX` when no path joins them).
    #[inline]
    pub fn distance(&self, a: u8, b: u8) -> u32 {
        self.dist[a as usize * self.cells.len() + b as usize]
    }

    /// The robot's cell after action `a` from `rob` (0–3 move, a move into a wall and Tag stay).
    #[inline]
    pub fn next_robot(&self, rob: u8, a: usize) -> u8 {
        self.next_rob[rob as usize][a]
    }

    /// The opponent's next-cell distribution (cell, probability) in state `s`.
    #[inline]
    pub fn opponent_moves(&self, s: &TagState) -> &[(u8, f64)] {
        &self.opp_moves[s.rob as usize * self.cells.len() + s.opp as usize]
    }

    /// The opponent's next cell in state `s` for a uniform draw `u`: the C++ rule, the first
    /// outcome whose cumulative probability reaches `u`.
    #[inline]
    pub fn sample_opponent(&self, s: &TagState, u: f64) -> u8 {
        let (cells, cum, n) = &self.opp_cum[s.rob as usize * self.cells.len() + s.opp as usize];
        let n = *n as usize;
        // The first outcome whose cumulative probability reaches `u`, the last one at most:
        // since the sums grow, the number of them below `u` among the first n − 1. Counted
        // without a branch per outcome (`u` is uniform, so a scan's exit is a coin flip).
        let mut j = 0;
        for (k, &c) in cum[..4].iter().enumerate() {
            j += usize::from(k + 1 < n && c < u);
        }
        cells[j]
    }

    /// [`sample_opponent`](Self::sample_opponent) for the uniform that `rand` makes of the
    /// 64-bit draw `x` (`(x >> 11) · 2⁻⁵³`, what `rng.random::<f64>()` returns), the same cell
    /// for every `x`, compared as integers: `c < m · 2⁻⁵³` exactly when `⌊c · 2⁵³⌋ < m`
    /// for the integer `m = x >> 11`, so the thresholds are tabulated once and a step makes no
    /// float of its draw.
    #[inline]
    pub fn sample_opponent_bits(&self, s: &TagState, x: u64) -> u8 {
        let i = s.rob as usize * self.cells.len() + s.opp as usize;
        let m = top_bits(x);
        let mut j = 0;
        for &t in &self.opp_thresholds[i] {
            j += usize::from(t < m);
        }
        self.opp_cum[i].0[j]
    }

    /// Tag's reward for action `a` in `s`: +10 for a tag on the opponent's cell, −10 for a tag
    /// elsewhere, −1 for a move.
    #[inline]
    pub fn tag_reward(s: &TagState, a: usize) -> f64 {
        if a == TAG {
            if s.rob == s.opp {
                TAG_REWARD
            } else {
                -TAG_REWARD
            }
        } else {
            -1.0
        }
    }

    /// Tag's dynamics without the observation: the next state, the reward, and whether the
    /// step ended the episode (a tag on the opponent's cell, which leaves the state as it is
    /// and draws nothing; otherwise one uniform from `rng` moves the opponent).
    #[inline(always)]
    pub fn tag_step(&self, s: &TagState, a: usize, rng: &mut Stream) -> (TagState, f64, bool) {
        let reward = Self::tag_reward(s, a);
        if a == TAG && s.rob == s.opp {
            return (*s, reward, true);
        }
        let next = TagState {
            rob: self.next_robot(s.rob, a),
            opp: self.sample_opponent_bits(s, rng.next_u64()),
        };
        (next, reward, false)
    }

    /// Tag's transitions from `s` under `a`: the tag that ends the episode, or the robot's move
    /// and the opponent's escape.
    pub fn tag_transitions(&self, s: &TagState, a: usize, out: &mut Vec<Transition<TagState>>) {
        let reward = Self::tag_reward(s, a);
        if a == TAG && s.rob == s.opp {
            out.push(Transition {
                next: *s,
                prob: 1.0,
                reward,
                terminal: true,
            });
            return;
        }
        let rob = self.next_robot(s.rob, a);
        for &(opp, prob) in self.opponent_moves(s) {
            out.push(Transition {
                next: TagState { rob, opp },
                prob,
                reward,
                terminal: false,
            });
        }
    }

    /// The uniform belief over every (robot, opponent) pair.
    pub fn uniform_belief(&self) -> Vec<(TagState, f64)> {
        let n = self.cells.len() as u8;
        let w = 1.0 / (f64::from(n) * f64::from(n));
        (0..n)
            .flat_map(|rob| (0..n).map(move |opp| (TagState { rob, opp }, w)))
            .collect()
    }

    /// The index of `s` among the n² states, if its cells are on this floor.
    #[inline]
    pub fn state_index(&self, s: &TagState) -> Option<usize> {
        let n = self.cells.len();
        ((s.rob as usize) < n && (s.opp as usize) < n).then(|| s.rob as usize * n + s.opp as usize)
    }

    /// The state of index `i`.
    #[inline]
    pub fn state_from_index(&self, i: usize) -> TagState {
        let n = self.cells.len();
        TagState {
            rob: (i / n) as u8,
            opp: (i % n) as u8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Floor, TagState};
    use crate::models::tag::Tag;

    #[test]
    fn the_opponent_s_move_is_the_first_outcome_whose_cumulative_probability_reaches_u() {
        // The reference rule as a scan, against the count without branches, at every state of
        // Tag's floor and of a small open floor, for uniforms on a fine grid, at each
        // cumulative sum and next to it.
        let open = Floor::from_rows(&["...", "...", "..."]).unwrap();
        for floor in [Tag::new().floor().clone(), open] {
            let n = floor.num_cells() as u8;
            for rob in 0..n {
                for opp in 0..n {
                    let s = TagState { rob, opp };
                    let i = rob as usize * floor.num_cells() + opp as usize;
                    let (cells, cum, len) = &floor.opp_cum[i];
                    let scan = |u: f64| {
                        let mut j = 0;
                        while j + 1 < *len as usize && cum[j] < u {
                            j += 1;
                        }
                        cells[j]
                    };
                    let mut us: Vec<f64> = (0..=1000).map(|k| f64::from(k) / 1000.0).collect();
                    for &c in &cum[..*len as usize] {
                        us.extend([c, c.next_down(), c.next_up()]);
                    }
                    for &u in &us {
                        assert_eq!(floor.sample_opponent(&s, u), scan(u), "{s:?} at u = {u}");
                    }
                    // The integer form, at draws whose uniform is each of those (the grid's
                    // and each sum's neighbours are multiples of 2⁻⁵³ or rounded down to one)
                    // and at every low-bit pattern around them.
                    for u in us.into_iter().filter(|u| *u < 1.0) {
                        let m = (u * (1u64 << 53) as f64) as u64;
                        for x in [
                            m << 11,
                            (m << 11) | 0x7ff,
                            (m + 1) << 11,
                            m.saturating_sub(1) << 11,
                        ] {
                            let v = (x >> 11) as f64 / (1u64 << 53) as f64;
                            assert_eq!(
                                floor.sample_opponent_bits(&s, x),
                                floor.sample_opponent(&s, v),
                                "{s:?} at x = {x:#x}"
                            );
                        }
                    }
                }
            }
        }
    }
}
