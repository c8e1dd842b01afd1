//! LaserTag (Somani, Ye, Hsu & Lee 2013): Tag on a 7 × 11 floor with 8 obstacles, where the
//! robot does not know its own cell and reads eight noisy laser ranges instead.
//!
//! The dynamics and rewards are Tag's (moves cost 1, Tag +10 on the opponent's cell and −10
//! elsewhere, the opponent escapes as in Tag). Each step the robot reads the range along the
//! eight compass directions (N, E, S, W, NE, SE, SW, NW) to the first obstacle, map edge or the
//! opponent, in cell units (√2 per diagonal step); a reading is the range minus half-normal
//! noise (σ = 2.5), floored to an integer: reading k has probability
//! 2·(Φ(min(k + 1, r) − r) − Φ(k − r)) for k < r (Φ the N(0, σ²) CDF, and Φ(k − r) read as 0
//! for k = 0). On the opponent's cell it observes [`LaserTag::SAME`] instead. Both positions
//! start uniform over all pairs of free cells. These are the C++ example's model and its
//! default bounds: the shortest-path upper bound and rollouts of the smart history-based
//! policy ([`ShrPolicy`]), λ = 0.01.

// Cell, coordinate and reading indices convert between integer types: a floor has at most 255
// cells on a map of at most 64 cells a side, so ranges are below 91 and every cast is exact.
#![allow(
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap,
    clippy::cast_sign_loss
)]

use rand::RngExt;

use super::floor::DIRS;
use super::{Floor, Tag, TagShortestPathBound, TagState};
use crate::error::{Error, Result};
use crate::planner::{DefaultPolicyLowerBound, LazyRng, RolloutPolicy};
use crate::pomdp::{
    FinitePomdp, Pomdp, Step, Transition, ValuedAction, check_action, score_by_obs_prob,
};
use crate::real::erfc;
use crate::rng::Stream;

/// The default floor: 7 rows of 11 cells with 8 obstacles (drawn once, uniformly, and fixed
/// here so that results can be compared), rows from y = 0 upwards.
pub const LASER_TAG_MAP: [&str; 7] = [
    "...........",
    "...........",
    "...........",
    "#.....#....",
    "........#..",
    ".........#.",
    "....###.#..",
];

/// The eight beams: N, E, S, W, NE, SE, SW, NW.
const BEAMS: [(i32, i32); 8] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, -1),
    (-1, 1),
];

/// Bits per reading in an observation.
const BITS: u32 = 7;

/// A cumulative mass below this counts as spent when a reading is drawn (the C++ `TINY`).
const TINY: f64 = 1e-8;

/// The LaserTag POMDP: states are Tag's, observations eight 7-bit readings packed in a `u64`.
#[derive(Debug, Clone)]
pub struct LaserTag {
    floor: Floor,
    noise_sigma: f64,
    /// Per state: each beam's range code, `d` along an axis and `RANGE_CODES / 2 + d` along a
    /// diagonal, for a range of `d` cells (the reading distribution depends on nothing else).
    beams: Vec<[u8; 8]>,
    /// Per range code: the offset of its reading distribution in `probs` and `thresholds`,
    /// and the number of readings.
    codes: Vec<(u32, u8)>,
    probs: Vec<f64>,
    /// Per reading: a 32-bit uniform draw `x` reads at most this reading when `x` is below
    /// the threshold (the cumulative probability plus [`TINY`], scaled to 2³², saturated).
    thresholds: Vec<u32>,
    /// The discount γ (0.95, as in the C++ example).
    pub discount: f64,
}

impl Default for LaserTag {
    fn default() -> Self {
        Self::new()
    }
}

impl LaserTag {
    /// The observation "on the opponent's cell": reading 101 on every beam.
    pub const SAME: u64 = {
        let mut o = 0u64;
        let mut b = 0;
        while b < 8 {
            o |= 101 << (b * BITS);
            b += 1;
        }
        o
    };

    /// LaserTag on [`LASER_TAG_MAP`] with σ = 2.5.
    pub fn new() -> Self {
        match Self::with_map(&LASER_TAG_MAP, 2.5) {
            Ok(m) => m,
            Err(e) => unreachable!("the default LaserTag map is valid: {e}"),
        }
    }

    /// LaserTag on another floor (rows from y = 0 upwards, `#` an obstacle) with laser noise
    /// `noise_sigma`.
    ///
    /// ```
    /// use cardespot::models::tag::LaserTag;
    /// let m = LaserTag::with_map(&["....", ".#..", "...."], 1.0)?;
    /// assert_eq!(m.floor().num_cells(), 11);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a map [`Floor::from_rows`] refuses, or a noise that is
    /// not positive and finite.
    pub fn with_map(rows: &[&str], noise_sigma: f64) -> Result<Self> {
        if !(noise_sigma > 0.0 && noise_sigma.is_finite()) {
            return Err(Error::InvalidParameter {
                dist: "LaserTag",
                param: "noise_sigma".into(),
                reason: format!("must be positive and finite, got {noise_sigma}"),
            });
        }
        let floor = Floor::from_rows(rows)?;
        let n = floor.num_cells();
        let beams = (0..n * n)
            .map(|i| {
                let s = floor.state_from_index(i);
                BEAMS.map(|beam| beam_code(&floor, &s, beam))
            })
            .collect();
        let mut codes = Vec::with_capacity(RANGE_CODES);
        let mut probs = Vec::new();
        let mut thresholds = Vec::new();
        for code in 0..RANGE_CODES {
            let range = code_range(code);
            let start = probs.len() as u32;
            let (mut k, mut cum) = (0u32, 0.0);
            while f64::from(k) < range {
                let lo = f64::from(k) - range;
                let hi = (f64::from(k) + 1.0).min(range) - range;
                let below = if k > 0 {
                    normal_cdf(lo, noise_sigma)
                } else {
                    0.0
                };
                let p = 2.0 * (normal_cdf(hi, noise_sigma) - below);
                probs.push(p);
                cum += p;
                // x reads at most k when (x + ½)·2⁻³² < cum + TINY: x < (cum + TINY)·2³² − ½.
                // Saturated at u32::MAX: x = u32::MAX then counts past the last reading, which
                // the draw clamps back to it. Before any mass (leading readings of probability
                // zero, where erfc underflows) the threshold is 0, so they are never drawn: the
                // C++ rule's TINY would draw them about once in 10⁸, an observation of
                // likelihood zero.
                let t = if cum > 0.0 {
                    ((cum + TINY) * 4_294_967_296.0 - 0.5).ceil().max(0.0) as u32
                } else {
                    0
                };
                thresholds.push(t);
                k += 1;
            }
            codes.push((start, k as u8));
        }
        Ok(Self {
            floor,
            noise_sigma,
            beams,
            codes,
            probs,
            thresholds,
            discount: 0.95,
        })
    }

    /// A map of `height` rows and `width` columns with `obstacles` obstacles placed uniformly
    /// at random from `seed` (as the published experiments draw their instances).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `obstacles` when they do not leave between two and
    /// [`MAX_CELLS`](super::MAX_CELLS) free cells, or `height`/`width` when a side is 0 or
    /// over 64.
    pub fn random_map(
        height: usize,
        width: usize,
        obstacles: usize,
        seed: u64,
    ) -> Result<Vec<String>> {
        let bad = |param: &str, reason: String| Error::InvalidParameter {
            dist: "LaserTag::random_map",
            param: param.into(),
            reason,
        };
        for (param, side) in [("height", height), ("width", width)] {
            if side == 0 || side > 64 {
                return Err(bad(param, format!("must lie in 1..=64, got {side}")));
            }
        }
        let cells = height * width;
        let free = cells.saturating_sub(obstacles);
        if obstacles > cells || !(2..=super::MAX_CELLS).contains(&free) {
            return Err(bad(
                "obstacles",
                format!(
                    "{obstacles} obstacles on {cells} cells leave {free} free; a floor needs 2 \
                     to {} free cells",
                    super::MAX_CELLS
                ),
            ));
        }
        let mut rng = crate::rng::stream(seed, crate::rng::keys::LASER_TAG_MAP, 0);
        let mut grid = vec![b'.'; cells];
        let mut placed = 0;
        while placed < obstacles {
            let i = rng.random_range(0..cells);
            if grid[i] == b'.' {
                grid[i] = b'#';
                placed += 1;
            }
        }
        Ok(grid
            .chunks(width)
            .map(|r| String::from_utf8_lossy(r).into_owned())
            .collect())
    }

    /// The floor.
    pub fn floor(&self) -> &Floor {
        &self.floor
    }

    /// The laser noise σ.
    pub fn noise_sigma(&self) -> f64 {
        self.noise_sigma
    }

    /// Reading `beam` (0–7: N, E, S, W, NE, SE, SW, NW) of observation `obs`; `None` for a
    /// beam past 7.
    #[inline]
    pub fn reading(obs: u64, beam: usize) -> Option<u32> {
        (beam < 8).then(|| reading_bits(obs, beam))
    }

    /// P(reading `k` on `beam` | state index `i`), zero past the range.
    #[inline]
    fn beam_prob(&self, i: usize, beam: usize, k: u32) -> f64 {
        let (start, len) = self.codes[self.beams[i][beam] as usize];
        if k < u32::from(len) {
            self.probs[start as usize + k as usize]
        } else {
            0.0
        }
    }

    /// P(reading `k` on `beam` | state `s`) (zero past the range, and on the opponent's cell).
    pub fn reading_prob(&self, s: &TagState, beam: usize, k: u32) -> f64 {
        match self.floor.state_index(s) {
            Some(i) if beam < 8 && s.rob != s.opp => self.beam_prob(i, beam, k),
            _ => 0.0,
        }
    }

    /// Draws the eight readings in state `i` (robot and opponent apart): per beam the first
    /// reading whose cumulative probability exceeds a uniform draw less [`TINY`] (the C++
    /// rule), as the count of the thresholds at or below the draw. One 64-bit draw gives two
    /// beams their 32-bit uniforms.
    #[inline]
    fn draw_readings(&self, i: usize, rng: &mut Stream) -> u64 {
        let mut obs = 0u64;
        let mut bits = 0u64;
        for (beam, &code) in self.beams[i].iter().enumerate() {
            if beam % 2 == 0 {
                bits = rng.random::<u64>();
            }
            let x = bits as u32;
            bits >>= 32;
            let (start, len) = self.codes[code as usize];
            let thr = &self.thresholds[start as usize..start as usize + len as usize];
            // The thresholds increase, so the first reading with x below its threshold is the
            // number of thresholds at or below x (a branch-free count; the last reading takes
            // the rest).
            let below = thr.iter().map(|&t| u32::from(t <= x)).sum::<u32>();
            let k = below.min(u32::from(len).saturating_sub(1));
            obs |= u64::from(k) << (beam as u32 * BITS);
        }
        obs
    }

    /// The observation likelihood P(obs | next state).
    fn likelihood(&self, obs: u64, next: &TagState) -> f64 {
        if next.rob == next.opp {
            return if obs == Self::SAME { 1.0 } else { 0.0 };
        }
        let Some(i) = self.floor.state_index(next) else {
            return 0.0;
        };
        if obs >> (8 * BITS) != 0 {
            // Bits past the eighth reading: not an observation this model emits.
            return 0.0;
        }
        (0..8)
            .map(|beam| self.beam_prob(i, beam, reading_bits(obs, beam)))
            .product()
    }

    /// The C++ example's default bounds: rollouts of [`ShrPolicy`] below, the shortest-path
    /// bound above.
    ///
    /// # Errors
    /// A discount outside (0, 1).
    pub fn bounds(&self) -> Result<LaserTagBounds> {
        Ok(LaserTagBounds {
            lower: DefaultPolicyLowerBound::new(ShrPolicy::default()),
            upper: TagShortestPathBound::for_floor(&self.floor, self.discount)?,
        })
    }
}

/// The range code of `beam` in state `s`: `d` along an axis, `RANGE_CODES / 2 + d` along a
/// diagonal, `d` the steps from the robot to the first obstacle, map edge or the opponent.
fn beam_code(floor: &Floor, s: &TagState, beam: (i32, i32)) -> u8 {
    let (rx, ry) = floor.cell(s.rob);
    let opp = floor.cell(s.opp);
    let mut d = 1;
    loop {
        let (x, y) = (rx + beam.0 * d, ry + beam.1 * d);
        if floor.cell_at(x, y).is_none() || (x, y) == opp {
            break;
        }
        d += 1;
    }
    let diagonal = beam.0 != 0 && beam.1 != 0;
    d as u8 + if diagonal { (RANGE_CODES / 2) as u8 } else { 0 }
}

/// Reading `beam` (0–7) of `obs`.
#[inline]
fn reading_bits(obs: u64, beam: usize) -> u32 {
    ((obs >> (beam as u32 * BITS)) & ((1 << BITS) - 1)) as u32
}

/// The number of range codes: ranges of up to 64 cells (a map's longest side) along an axis
/// and along a diagonal.
const RANGE_CODES: usize = 130;

/// The range of a code, in cell units.
fn code_range(code: usize) -> f64 {
    let half = RANGE_CODES / 2;
    if code >= half {
        (code - half) as f64 * std::f64::consts::SQRT_2
    } else {
        code as f64
    }
}

/// The N(0, σ²) cumulative distribution function.
fn normal_cdf(x: f64, sigma: f64) -> f64 {
    0.5 * erfc(-x / (sigma * std::f64::consts::SQRT_2))
}

impl Pomdp for LaserTag {
    type State = TagState;
    type Obs = u64;

    fn num_actions(&self) -> usize {
        5
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    #[inline]
    fn step(&self, s: &TagState, a: usize, rng: &mut Stream) -> Result<Step<TagState, u64>> {
        check_action(self, a)?;
        self.index_of(s)?;
        // A tag leaves the robot on the opponent's cell: `SAME`, with no readings drawn.
        let (next, reward, terminal) = self.floor.tag_step(s, a, rng);
        let obs = if next.rob == next.opp {
            Self::SAME
        } else {
            let i = self.index_of(&next)?;
            self.draw_readings(i, rng)
        };
        Ok(Step {
            next,
            reward,
            obs,
            terminal,
        })
    }

    fn scored_step(
        &self,
        s: &TagState,
        a: usize,
        obs: u64,
        rng: &mut Stream,
    ) -> Result<(Step<TagState, u64>, f64)> {
        score_by_obs_prob(self, s, a, obs, rng)
    }

    floor_model_items!(pomdp);
}

impl FinitePomdp for LaserTag {
    floor_model_items!(finite);

    fn obs_prob(&self, obs: u64, _s: &TagState, _a: usize, next: &TagState) -> f64 {
        self.likelihood(obs, next)
    }
}

/// The C++ example's smart history-based rollout policy ("SHR", its LaserTag default): Tag
/// after reaching the opponent's cell; otherwise a uniformly random move from the robot's
/// most likely cell among those that neither hit a wall nor double back on the last move (any
/// move off a wall when there is none, North when the robot is boxed in). With no last action
/// (the root of a search) a uniformly random move, as the C++ policy does on an empty history;
/// the C++ policy also reads the history at later searches' roots, which the bound does not
/// see. "Reached the opponent's cell" is read off the particles (the observation
/// [`LaserTag::SAME`] is emitted exactly there). The most likely cell is the first, in particle
/// order, whose count exceeds every count before it (the C++ tie rule).
#[derive(Debug, Clone, Default)]
pub struct ShrPolicy {
    counts: Vec<u32>,
    touched: Vec<usize>,
}

impl ShrPolicy {
    /// The robot's most likely cell among `states`.
    fn most_likely_robot(&mut self, cells: usize, states: &[TagState]) -> u8 {
        if self.counts.len() < cells {
            self.counts.resize(cells, 0);
        }
        self.touched.clear();
        let (mut best, mut rob) = (0u32, states.first().map_or(0, |s| s.rob));
        for s in states {
            let c = &mut self.counts[s.rob as usize];
            if *c == 0 {
                self.touched.push(s.rob as usize);
            }
            *c += 1;
            if *c > best {
                best = *c;
                rob = s.rob;
            }
        }
        for &j in &self.touched {
            self.counts[j] = 0;
        }
        rob
    }
}

impl RolloutPolicy<LaserTag> for ShrPolicy {
    fn action(
        &mut self,
        model: &LaserTag,
        states: &[TagState],
        _depth: usize,
        last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        let Some(last) = last_action else {
            return Ok(rng.get().random_range(0..4));
        };
        let Some(first) = states.first() else {
            return Ok(Tag::NORTH);
        };
        if first.rob == first.opp {
            return Ok(Tag::TAG);
        }
        let floor = &model.floor;
        let rob = self.most_likely_robot(floor.num_cells(), states);
        let inside = |d: usize| floor.neighbour(rob, DIRS[d]).is_some();
        let mut moves = [0usize; 4];
        let mut n = 0;
        for d in 0..4 {
            if inside(d) && !(last < 4 && (d + 2) % 4 == last) {
                moves[n] = d;
                n += 1;
            }
        }
        if n == 0 {
            for d in 0..4 {
                if inside(d) {
                    moves[n] = d;
                    n += 1;
                }
            }
        }
        if n == 0 {
            return Ok(Tag::NORTH);
        }
        Ok(moves[rng.get().random_range(0..n)])
    }
}

/// The lower bound of the C++ LaserTag example: rollouts of [`ShrPolicy`].
pub type LaserTagLowerBound = DefaultPolicyLowerBound<ShrPolicy, TagState, u64>;

/// The default bounds of the C++ LaserTag example.
#[derive(Debug, Clone)]
pub struct LaserTagBounds {
    /// SHR rollouts.
    pub lower: LaserTagLowerBound,
    /// The shortest-path bound.
    pub upper: TagShortestPathBound,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reading_distributions_sum_to_one_and_stay_below_the_range() {
        let m = LaserTag::new();
        let n = m.floor().num_cells();
        for i in 0..n * n {
            let s = m.floor().state_from_index(i);
            if s.rob == s.opp {
                assert_eq!(m.reading_prob(&s, 0, 0), 0.0);
                continue;
            }
            for (beam, &dir) in BEAMS.iter().enumerate() {
                let r = code_range(usize::from(beam_code(m.floor(), &s, dir)));
                let total: f64 = (0..r.ceil() as u32)
                    .map(|k| m.reading_prob(&s, beam, k))
                    .sum();
                assert!(
                    (total - 1.0).abs() < 1e-12,
                    "state {i} beam {beam}: {total}"
                );
                assert_eq!(m.reading_prob(&s, beam, r.ceil() as u32), 0.0);
            }
        }
    }

    #[test]
    fn a_corridor_reading_matches_the_half_normal_mass() {
        // One row of four cells: from x = 0 with the opponent at x = 3, east reads range 3.
        let m = LaserTag::with_map(&["...."], 2.5).unwrap();
        let s = TagState { rob: 0, opp: 3 };
        let phi = |x: f64| normal_cdf(x, 2.5);
        let want = [
            2.0 * phi(-2.0),
            2.0 * (phi(-1.0) - phi(-2.0)),
            2.0 * (phi(0.0) - phi(-1.0)),
        ];
        for (k, w) in want.iter().enumerate() {
            assert!((m.reading_prob(&s, 1, k as u32) - w).abs() < 1e-15);
        }
        // North leaves the map at once: range 1, reading 0 with certainty.
        assert_eq!(m.reading_prob(&s, 0, 0), 1.0);
        // North-east is off the map too: range √2, readings 0 and 1.
        let ne = 2.0 * (phi(1.0 - 2f64.sqrt()) - 0.0) + 2.0 * (phi(0.0) - phi(1.0 - 2f64.sqrt()));
        assert!((m.reading_prob(&s, 4, 0) + m.reading_prob(&s, 4, 1) - ne).abs() < 1e-15);
    }

    #[test]
    fn drawn_readings_follow_their_distribution() {
        let m = LaserTag::new();
        let s = TagState { rob: 30, opp: 2 };
        let i = m.floor().state_index(&s).unwrap();
        let mut rng = crate::rng::stream(5, 0, 0);
        let n = 40_000;
        let mut counts = [0usize; 16];
        for _ in 0..n {
            let obs = m.draw_readings(i, &mut rng);
            counts[LaserTag::reading(obs, 1).unwrap() as usize] += 1;
        }
        for (k, &c) in counts.iter().enumerate() {
            let p = m.reading_prob(&s, 1, k as u32);
            let se = (p * (1.0 - p) / n as f64).sqrt().max(1e-12);
            let f = c as f64 / n as f64;
            assert!((f - p).abs() <= 4.0 * se, "reading {k}: {f} vs {p}");
        }
    }

    #[test]
    fn the_likelihood_of_a_drawn_observation_is_positive_and_same_is_exact() {
        let m = LaserTag::new();
        let mut rng = crate::rng::stream(9, 0, 0);
        for i in (0..m.num_states()).step_by(37) {
            let s = m.state_from_index(i);
            let out = m.step(&s, Tag::EAST, &mut rng).unwrap();
            let p = m.obs_prob(out.obs, &s, Tag::EAST, &out.next);
            assert!(p > 0.0, "state {i}");
            if out.next.rob == out.next.opp {
                assert_eq!(out.obs, LaserTag::SAME);
                assert_eq!(p, 1.0);
            } else {
                assert_eq!(m.obs_prob(LaserTag::SAME, &s, Tag::EAST, &out.next), 0.0);
            }
        }
    }

    #[test]
    fn the_integer_thresholds_draw_as_the_cpp_rule_on_the_same_uniform() {
        // The C++ rule on u = (x + ½)·2⁻³²: the first reading whose cumulative mass exceeds
        // u − TINY; the threshold scan must give the same reading for every x.
        let m = LaserTag::new();
        let mut rng = crate::rng::stream(11, 0, 0);
        for code in [1usize, 2, 7, 11, RANGE_CODES / 2 + 1, RANGE_CODES / 2 + 9] {
            let (start, len) = m.codes[code];
            let probs = &m.probs[start as usize..start as usize + len as usize];
            let thr = &m.thresholds[start as usize..start as usize + len as usize];
            for _ in 0..20_000 {
                let x = rng.random::<u32>();
                let u = (f64::from(x) + 0.5) / 4_294_967_296.0;
                let (mut mass, mut want) = (u, len as usize - 1);
                for (j, p) in probs.iter().enumerate() {
                    mass -= p;
                    if mass < TINY {
                        want = j;
                        break;
                    }
                }
                let below = thr.iter().filter(|&&t| t <= x).count();
                assert_eq!(below.min(thr.len() - 1), want, "code {code}, x {x}");
            }
        }
    }

    #[test]
    fn readings_of_probability_zero_are_never_drawn() {
        // σ = 0.5 along a 64-cell corridor: the lowest readings of the long ranges underflow
        // to probability zero; their thresholds admit no draw.
        let row = ".".repeat(64);
        let m = LaserTag::with_map(&[row.as_str()], 0.5).unwrap();
        let mut zeros = 0;
        for &(start, len) in &m.codes {
            for k in 0..len as usize {
                let i = start as usize + k;
                if m.probs[i] == 0.0 {
                    zeros += 1;
                    let below = if k > 0 { m.thresholds[i - 1] } else { 0 };
                    assert_eq!(m.thresholds[i], below, "reading {k} of a code at {start}");
                }
            }
        }
        assert!(zeros > 0);
        // Garbage observations have likelihood zero; states off the floor are errors.
        let s = TagState { rob: 0, opp: 9 };
        assert_eq!(m.obs_prob(u64::MAX, &s, 0, &s), 0.0);
        assert_eq!(LaserTag::reading(0, 8), None);
        let off = TagState { rob: 200, opp: 0 };
        assert!(m.step(&off, 0, &mut crate::rng::stream(0, 0, 0)).is_err());
    }

    #[test]
    fn bad_settings_are_refused() {
        assert!(LaserTag::with_map(&LASER_TAG_MAP, 0.0).is_err());
        assert!(LaserTag::with_map(&LASER_TAG_MAP, f64::NAN).is_err());
        assert!(LaserTag::with_map(&["###"], 1.0).is_err());
        assert!(LaserTag::random_map(2, 2, 3, 0).is_err());
        assert!(LaserTag::random_map(64, 64, 0, 0).is_err());
        assert!(LaserTag::random_map(0, 5, 0, 0).is_err());
        let rows = LaserTag::random_map(7, 11, 8, 4).unwrap();
        assert_eq!(rows.len(), 7);
        let walls: usize = rows.iter().map(|r| r.matches('#').count()).sum();
        assert_eq!(walls, 8);
    }
}
